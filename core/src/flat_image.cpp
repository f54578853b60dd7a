#include <fpc/flat_image.h>

FPC_NAMESPACE_BEGIN

FlatImage::FlatImage(Box2i data_window, Box2i display_window, std::vector<Channel> channels)
    : m_data_window(data_window), m_display_window(display_window), m_channels(std::move(channels)),
      m_floats(m_channels.size()), m_uints(m_channels.size())
{
    const size_t n = size_t(data_window.area());
    for (size_t c = 0; c < m_channels.size(); ++c) {
        if (m_channels[c].type == PixelType::Uint)
            m_uints[c].assign(n, 0u);
        else
            m_floats[c].assign(n, 0.0f);
    }
}

FPC_NAMESPACE_END
