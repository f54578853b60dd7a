#include "commands_pvt.h"

#include <fpc/error.h>

#include <algorithm>
#include <cstdio>
#include <limits>
#include <vector>

FPC_NAMESPACE_BEGIN
namespace oiio {

namespace {

/// oiiotool's geometry: "xmin,ymin,xmax,ymax" (inclusive), "WxH+X+Y" (X, Y may be negative:
/// "WxH-X-Y"), or "WxH" (keeps the origin of `current`).
Box2i parse_geometry(const std::string& text, const Box2i& current)
{
    int v[4];
    char after = 0;
    if (std::sscanf(text.c_str(), "%d,%d,%d,%d%c", &v[0], &v[1], &v[2], &v[3], &after) == 4 &&
        v[2] >= v[0] && v[3] >= v[1])
        return {v[0], v[1], v[2], v[3]};
    int w = 0, h = 0, x = 0, y = 0;
    char sx = 0, sy = 0, tail = 0;
    const int n = std::sscanf(text.c_str(), "%dx%d%c%d%c%d%c", &w, &h, &sx, &x, &sy, &y, &tail);
    const bool sizes = w > 0 && h > 0;
    if (n == 2 && sizes)
        return {current.xmin, current.ymin, current.xmin + w - 1, current.ymin + h - 1};
    if (n == 6 && sizes && (sx == '+' || sx == '-') && (sy == '+' || sy == '-')) {
        x = sx == '-' ? -x : x;
        y = sy == '-' ? -y : y;
        return {x, y, x + w - 1, y + h - 1};
    }
    throw UsageError("--crop \"" + text +
                     "\": expected WxH+X+Y, WxH or xmin,ymin,xmax,ymax (xmax >= xmin)");
}

Box2i intersect(const Box2i& a, const Box2i& b)
{
    return {std::max(a.xmin, b.xmin), std::max(a.ymin, b.ymin), std::min(a.xmax, b.xmax),
            std::min(a.ymax, b.ymax)};
}

DeepImage crop_deep(const DeepImage& image, const Box2i& window)
{
    DeepImage out(window, image.display_window(), image.channels());
    const Box2i common = intersect(window, image.data_window());
    std::vector<uint32_t> counts(size_t(window.area()), 0);
    for (int y = common.ymin; y <= common.ymax; ++y)
        for (int x = common.xmin; x <= common.xmax; ++x)
            counts[size_t(out.pixel_index(x, y))] = image.samples_in_pixel(image.pixel_index(x, y));
    out.set_sample_counts(counts.data());
    for (int y = common.ymin; y <= common.ymax; ++y)
        for (int x = common.xmin; x <= common.xmax; ++x) {
            const uint64_t from = image.offsets()[image.pixel_index(x, y)];
            const uint64_t to = out.offsets()[out.pixel_index(x, y)];
            const uint32_t n = image.samples_in_pixel(image.pixel_index(x, y));
            for (int c = 0; c < image.channel_count(); ++c) {
                if (image.channels()[size_t(c)].type == PixelType::Uint)
                    std::copy_n(image.uints(c) + from, n, out.uints(c) + to);
                else
                    std::copy_n(image.floats(c) + from, n, out.floats(c) + to);
            }
        }
    out.set_state(image.state());
    return out;
}

/// The value of a flat pixel with nothing in it (flatten.h: depths are +inf, the rest 0).
float empty_value(const Channel& channel)
{
    const bool depth = channel.role == ChannelRole::Z || channel.role == ChannelRole::ZBack;
    return depth ? std::numeric_limits<float>::infinity() : 0.0f;
}

FlatImage crop_flat(const FlatImage& image, const Box2i& window)
{
    FlatImage out(window, image.display_window(), image.channels());
    const Box2i common = intersect(window, image.data_window());
    for (int c = 0; c < image.channel_count(); ++c) {
        const Channel& channel = image.channels()[size_t(c)];
        if (channel.type != PixelType::Uint)
            std::fill_n(out.floats(c), size_t(window.area()), empty_value(channel));
        for (int y = common.ymin; y <= common.ymax; ++y) {
            if (common.empty())
                break;
            const size_t n = size_t(common.width());
            const int64_t from = image.pixel_index(common.xmin, y);
            const int64_t to = out.pixel_index(common.xmin, y);
            if (channel.type == PixelType::Uint)
                std::copy_n(image.uints(c) + from, n, out.uints(c) + to);
            else
                std::copy_n(image.floats(c) + from, n, out.floats(c) + to);
        }
    }
    return out;
}

} // namespace

void check_geometry(const std::string& geometry)
{
    parse_geometry(geometry, Box2i{0, 0, 0, 0});
}

void crop_image(StackImage& image, const std::string& geometry, int threads)
{
    if (image.is_deep()) {
        const DeepImage& deep = image.deep_samples(threads);
        image.set_deep(crop_deep(deep, parse_geometry(geometry, deep.data_window())));
    } else {
        const FlatImage& flat = image.flat();
        image.set_flat(crop_flat(flat, parse_geometry(geometry, flat.data_window())));
    }
}

} // namespace oiio
FPC_NAMESPACE_END
