#include "fragments.h"

#include <fpc/channel.h>
#include <fpc/error.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <stdexcept>
#include <string>
#include <utility>

namespace fpc_samples {

namespace {

/// Front-to-back order of two fragments of a pixel: (Z, ZBack), as SPEC.md section 2 sorts.
bool in_front(const Fragment& f, const Fragment& g)
{
    return f.z < g.z || (f.z == g.z && f.zback < g.zback);
}

bool is_volume(const Fragment& f)
{
    return f.zback > f.z;
}

} // namespace

FragmentBuffer::FragmentBuffer(int width, int height) : m_width(width), m_height(height)
{
    // Pixel indices are 32-bit.
    if (int64_t(width) * int64_t(height) >= int64_t(1) << 31)
        throw fpc::Error(fpc::ErrorCode::InvalidArgument,
                         "an image of " + std::to_string(width) + "x" + std::to_string(height) +
                             " pixels is too large for the sample programs (at most 2^31 pixels)");
}

void FragmentBuffer::add(int x, int y, double z, double zback, const Vec3& colour, double alpha)
{
    if (x < 0 || x >= m_width || y < 0 || y >= m_height || !(alpha > 0.0 && alpha <= 1.0) ||
        !(z >= 0.0 && zback >= z))
        throw std::logic_error("fragment outside the image or with alpha or depth out of range");
    m_pixels.push_back(uint32_t(y) * uint32_t(m_width) + uint32_t(x));
    m_fragments.push_back({float(z), float(zback), float(alpha * colour.x), float(alpha * colour.y),
                           float(alpha * colour.z), float(alpha)});
}

Fragments::Fragments(FragmentBuffer buffer) : m_width(buffer.m_width), m_height(buffer.m_height)
{
    const size_t pixels = size_t(m_width) * size_t(m_height);
    m_offsets.assign(pixels + 1, 0);
    for (uint32_t p : buffer.m_pixels)
        ++m_offsets[p + 1];
    std::partial_sum(m_offsets.begin(), m_offsets.end(), m_offsets.begin());
    // Counting sort by pixel: stable, so each pixel keeps the renderer's order.
    std::vector<uint64_t> next(m_offsets.begin(), m_offsets.end() - 1);
    m_fragments.resize(buffer.m_fragments.size());
    for (size_t i = 0; i < buffer.m_fragments.size(); ++i)
        m_fragments[next[buffer.m_pixels[i]]++] = buffer.m_fragments[i];
    buffer = FragmentBuffer(0, 0);
    for (size_t p = 0; p < pixels; ++p)
        make_depths_distinct(m_offsets[p], m_offsets[p + 1]);
    m_has_volumes = std::any_of(m_fragments.begin(), m_fragments.end(), is_volume);
}

void Fragments::make_depths_distinct(uint64_t begin, uint64_t end)
{
    if (end - begin < 2)
        return;
    std::vector<uint64_t> order(end - begin);
    std::iota(order.begin(), order.end(), begin);
    std::stable_sort(order.begin(), order.end(), [&](uint64_t i, uint64_t j) {
        return in_front(m_fragments[i], m_fragments[j]);
    });
    float reach = m_fragments[order[0]].zback; // the back of the deepest volume so far
    for (size_t k = 1; k < order.size(); ++k) {
        const Fragment& prev = m_fragments[order[k - 1]];
        Fragment& cur = m_fragments[order[k]];
        if (cur.z < reach)
            throw std::logic_error("a fragment starts inside a volume fragment of its pixel");
        if (!is_volume(cur) && !is_volume(prev) && cur.z <= prev.z) {
            cur.z = std::nextafter(prev.z, std::numeric_limits<float>::infinity());
            cur.zback = cur.z;
        }
        reach = std::max(reach, cur.zback);
    }
}

uint32_t Fragments::max_depth() const
{
    uint64_t deepest = 0;
    for (size_t p = 0; p + 1 < m_offsets.size(); ++p)
        deepest = std::max(deepest, m_offsets[p + 1] - m_offsets[p]);
    return uint32_t(deepest);
}

fpc::DeepImage to_deep_image(const Fragments& fragments, SampleOrder order)
{
    std::vector<fpc::ChannelSpec> specs = {{"R", fpc::PixelType::Float},
                                           {"G", fpc::PixelType::Float},
                                           {"B", fpc::PixelType::Float},
                                           {"A", fpc::PixelType::Float},
                                           {"Z", fpc::PixelType::Float}};
    if (fragments.has_volumes())
        specs.push_back({"ZBack", fpc::PixelType::Float});
    const fpc::Box2i window{0, 0, fragments.width() - 1, fragments.height() - 1};
    fpc::DeepImage image(window, window, fpc::make_channel_table(specs));

    const std::vector<uint64_t>& offsets = fragments.offsets();
    std::vector<uint32_t> counts(offsets.size() - 1);
    for (size_t p = 0; p < counts.size(); ++p)
        counts[p] = uint32_t(offsets[p + 1] - offsets[p]);
    image.set_sample_counts(counts.data());

    float* r = image.floats(image.find_channel("R"));
    float* g = image.floats(image.find_channel("G"));
    float* b = image.floats(image.find_channel("B"));
    float* a = image.floats(image.find_channel("A"));
    float* z = image.floats(image.find_channel("Z"));
    float* zback = fragments.has_volumes() ? image.floats(image.find_channel("ZBack")) : nullptr;
    std::vector<Fragment> pixel;
    for (size_t p = 0; p < counts.size(); ++p) {
        pixel.assign(fragments.fragments().begin() + int64_t(offsets[p]),
                     fragments.fragments().begin() + int64_t(offsets[p + 1]));
        if (order == SampleOrder::FrontToBack)
            std::stable_sort(pixel.begin(), pixel.end(), in_front);
        for (size_t k = 0; k < pixel.size(); ++k) {
            const uint64_t s = offsets[p] + k;
            r[s] = pixel[k].r;
            g[s] = pixel[k].g;
            b[s] = pixel[k].b;
            a[s] = pixel[k].a;
            z[s] = pixel[k].z;
            if (zback)
                zback[s] = pixel[k].zback;
        }
    }
    image.set_state(order == SampleOrder::FrontToBack ? fpc::DeepState::Tidy
                                                      : fpc::DeepState::Messy);
    return image;
}

} // namespace fpc_samples
