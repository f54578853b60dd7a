// fpc::DeepImage: per-pixel lists of samples as 64-bit offsets plus planar channel arrays.
//
// Conventions, stated once for every operation (SPEC.md sections 1 and 2):
// - Colour and auxiliary channels are premultiplied by their associated alpha (Channel::alpha).
// - "Z" and "ZBack" place a sample in depth. No ZBack means ZBack = Z. Z >= ZBack is a point
//   sample at Z; Z < ZBack is a volume sample over the half-open interval [Z, ZBack).
// - Pixels are stored row by row over the data window; pixel p = (y - ymin) * width + (x - xmin).
//   Its samples are [offsets[p], offsets[p+1]) in every channel array.
// - Sample order inside a pixel is whatever the file had, unless state() says more.
#pragma once

#include <fpc/box.h>
#include <fpc/channel.h>
#include <fpc/config.h>

#include <cstdint>
#include <vector>

FPC_NAMESPACE_BEGIN

/// OpenEXR's deepImageState: what is known about sample order (values equal Imf::DeepImageState).
enum class DeepState : uint8_t { Messy = 0, Sorted = 1, NonOverlapping = 2, Tidy = 3 };
const char* to_string(DeepState state) noexcept;

/// A deep image or a band of one. Owns its data; move-only.
/// Half channels are held as float; UINT channels as uint32.
class DeepImage {
public:
    DeepImage() = default;
    /// An image with the given windows and channels and no samples yet (call set_sample_counts).
    DeepImage(Box2i data_window, Box2i display_window, std::vector<Channel> channels);

    DeepImage(DeepImage&&) noexcept = default;
    DeepImage& operator=(DeepImage&&) noexcept = default;
    DeepImage(const DeepImage&) = delete;
    DeepImage& operator=(const DeepImage&) = delete;

    const Box2i& data_window() const { return m_data_window; }
    const Box2i& display_window() const { return m_display_window; }
    const std::vector<Channel>& channels() const { return m_channels; }
    int channel_count() const { return int(m_channels.size()); }
    /// Index of the named channel, or -1.
    int find_channel(std::string_view name) const { return fpc::find_channel(m_channels, name); }

    DeepState state() const { return m_state; }
    void set_state(DeepState state) { m_state = state; }

    int64_t pixel_count() const { return m_data_window.area(); }
    /// Total samples over all pixels.
    uint64_t sample_count() const { return m_offsets.empty() ? 0 : m_offsets.back(); }
    /// pixel_count() + 1 prefix sums; offsets()[0] == 0.
    const uint64_t* offsets() const { return m_offsets.data(); }
    uint32_t samples_in_pixel(int64_t p) const { return uint32_t(m_offsets[p + 1] - m_offsets[p]); }
    /// Linear pixel index of (x, y), which must lie in the data window.
    int64_t pixel_index(int x, int y) const
    {
        return int64_t(y - m_data_window.ymin) * m_data_window.width() + (x - m_data_window.xmin);
    }

    /// Makes this an image with the given windows and channels and no samples, keeping the
    /// memory of its arrays for the next set_sample_counts(): streaming bands through one image
    /// then allocates (and page-faults) only when a band is larger than any before it.
    void reset(Box2i data_window, Box2i display_window, std::vector<Channel> channels);

    /// Sets every pixel's sample count (pixel_count() values) and sizes the channel arrays.
    /// A new image's samples are zero; memory kept by reset() is reused as it is, holding stale
    /// values for the caller to overwrite. Throws Error(OutOfMemory) when the total cannot be
    /// allocated.
    void set_sample_counts(const uint32_t* counts);

    /// Planar sample data of a half or float channel (nullptr for a UINT channel).
    float* floats(int channel) { return m_floats[channel].data(); }
    const float* floats(int channel) const { return m_floats[channel].data(); }
    /// Planar sample data of a UINT channel (nullptr for a half or float channel).
    uint32_t* uints(int channel) { return m_uints[channel].data(); }
    const uint32_t* uints(int channel) const { return m_uints[channel].data(); }

private:
    Box2i m_data_window;
    Box2i m_display_window;
    std::vector<Channel> m_channels;
    DeepState m_state = DeepState::Messy;
    std::vector<uint64_t> m_offsets;
    std::vector<std::vector<float>> m_floats;
    std::vector<std::vector<uint32_t>> m_uints;
};

FPC_NAMESPACE_END
