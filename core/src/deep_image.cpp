#include <fpc/deep_image.h>
#include <fpc/error.h>

#include <new>
#include <string>

FPC_NAMESPACE_BEGIN
namespace {

/// Sizes an array for `n` samples without touching memory it already has: values it held stay
/// (the caller overwrites them), growth leaves a quarter of slack so that a stream of bands of
/// slightly different sizes settles on one allocation instead of faulting in fresh pages.
template <class T> void resize_reusing(std::vector<T>& v, uint64_t n)
{
    if (n > v.capacity())
        v.reserve(n + n / 4);
    v.resize(n);
}

} // namespace

const char* to_string(DeepState state) noexcept
{
    switch (state) {
    case DeepState::Messy: return "messy";
    case DeepState::Sorted: return "sorted";
    case DeepState::NonOverlapping: return "non-overlapping";
    case DeepState::Tidy: return "tidy";
    }
    return "?";
}

DeepImage::DeepImage(Box2i data_window, Box2i display_window, std::vector<Channel> channels)
    : m_data_window(data_window), m_display_window(display_window), m_channels(std::move(channels)),
      m_offsets(size_t(data_window.area()) + 1, 0), m_floats(m_channels.size()),
      m_uints(m_channels.size())
{
}

void DeepImage::reset(Box2i data_window, Box2i display_window, std::vector<Channel> channels)
{
    m_data_window = data_window;
    m_display_window = display_window;
    m_channels = std::move(channels);
    m_state = DeepState::Messy;
    m_offsets.assign(size_t(data_window.area()) + 1, 0);
    m_floats.resize(m_channels.size());
    m_uints.resize(m_channels.size());
}

void DeepImage::set_sample_counts(const uint32_t* counts)
{
    const int64_t n = pixel_count();
    m_offsets.assign(size_t(n) + 1, 0);
    for (int64_t p = 0; p < n; ++p)
        m_offsets[p + 1] = m_offsets[p] + counts[p];
    const uint64_t total = m_offsets[n];
    try {
        for (size_t c = 0; c < m_channels.size(); ++c) {
            if (m_channels[c].type == PixelType::Uint) {
                resize_reusing(m_uints[c], total);
                m_floats[c].clear();
            } else {
                resize_reusing(m_floats[c], total);
                m_uints[c].clear();
            }
        }
    } catch (const std::bad_alloc&) {
        throw Error(ErrorCode::OutOfMemory, std::to_string(total) + " samples in " +
                                                std::to_string(m_channels.size()) +
                                                " channels do not fit in memory");
    } catch (const std::length_error&) {
        throw Error(ErrorCode::OutOfMemory,
                    std::to_string(total) + " samples do not fit in memory");
    }
}

FPC_NAMESPACE_END
