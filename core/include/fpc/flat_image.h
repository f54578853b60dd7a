// fpc::FlatImage: planar channels over a data window, the result of a flatten.
#pragma once

#include <fpc/box.h>
#include <fpc/channel.h>
#include <fpc/config.h>

#include <cstdint>
#include <vector>

FPC_NAMESPACE_BEGIN

/// A flat image: one value per pixel and channel, planar, rows over the data window.
/// Channel::type is the type the image should be written with; in memory half and float
/// channels are float and UINT channels are uint32. Move-only.
class FlatImage {
public:
    FlatImage() = default;
    /// Allocates zero-filled channels.
    FlatImage(Box2i data_window, Box2i display_window, std::vector<Channel> channels);

    FlatImage(FlatImage&&) noexcept = default;
    FlatImage& operator=(FlatImage&&) noexcept = default;
    FlatImage(const FlatImage&) = delete;
    FlatImage& operator=(const FlatImage&) = delete;

    const Box2i& data_window() const { return m_data_window; }
    const Box2i& display_window() const { return m_display_window; }
    const std::vector<Channel>& channels() const { return m_channels; }
    int channel_count() const { return int(m_channels.size()); }
    int find_channel(std::string_view name) const { return fpc::find_channel(m_channels, name); }
    int64_t pixel_count() const { return m_data_window.area(); }
    int64_t pixel_index(int x, int y) const
    {
        return int64_t(y - m_data_window.ymin) * m_data_window.width() + (x - m_data_window.xmin);
    }

    float* floats(int channel) { return m_floats[channel].data(); }
    const float* floats(int channel) const { return m_floats[channel].data(); }
    uint32_t* uints(int channel) { return m_uints[channel].data(); }
    const uint32_t* uints(int channel) const { return m_uints[channel].data(); }

private:
    Box2i m_data_window;
    Box2i m_display_window;
    std::vector<Channel> m_channels;
    std::vector<std::vector<float>> m_floats;
    std::vector<std::vector<uint32_t>> m_uints;
};

FPC_NAMESPACE_END
