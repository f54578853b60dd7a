// Resample geometry: windows, kernel choice and per-axis tap tables (resample.h's rules).
#include "resample_plan_pvt.h"

#include <fpc/error.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

FPC_NAMESPACE_BEGIN
namespace {

std::string describe(const Box2i& b)
{
    return std::to_string(b.xmin) + "," + std::to_string(b.ymin) + " - " + std::to_string(b.xmax) +
           "," + std::to_string(b.ymax);
}

/// Where an input coordinate reads, along one axis: itself inside the data window; else the
/// nearest display-window coordinate when that is inside the data window; else nothing (-1).
/// The result is an index from the data window's start.
int resolve(int s, int data_begin, int data_end, int display_begin, int display_end)
{
    if (s < data_begin || s > data_end)
        s = std::clamp(s, display_begin, display_end);
    return s >= data_begin && s <= data_end ? s - data_begin : -1;
}

struct AxisWindows {
    int data_begin, data_end;       ///< input data window
    int display_begin, display_end; ///< input display window
    int out_begin, out_count;       ///< output data window
    int out_display_begin, out_display_size;
};

detail::AxisPlan plan_axis(const Filter& filter, bool is_x, const AxisWindows& w)
{
    detail::AxisPlan axis;
    const float src_origin = float(w.display_begin);
    const float src_size = float(w.display_end - w.display_begin + 1);
    const float dst_origin = float(w.out_display_begin);
    const float dst_pixel = 1.0f / float(w.out_display_size);
    axis.ratio = float(w.out_display_size) / src_size;
    // OpenImageIO 2.4 sizes the tap window of both axes from the kernel's width; so does fpc,
    // so that results agree (a kernel taller than wide on an axis that enlarges more than the
    // other can lose its outer taps there).
    const float support = filter.width() / 2.0f;
    axis.radius = int(std::ceil(support / axis.ratio));
    axis.outputs = w.out_count;
    const int taps = axis.taps();
    axis.base.resize(size_t(w.out_count));
    axis.frac.resize(size_t(w.out_count));
    axis.source.resize(size_t(w.out_count) * size_t(taps));
    if (filter.separable())
        axis.weight.resize(axis.source.size());
    for (int o = 0; o < w.out_count; ++o) {
        const float s = (float(w.out_begin + o) - dst_origin + 0.5f) * dst_pixel;
        const float position = src_origin + s * src_size;
        const int base = int(std::floor(position));
        axis.base[size_t(o)] = base;
        axis.frac[size_t(o)] = position - float(base);
        int* source = axis.source.data() + size_t(o) * size_t(taps);
        for (int t = 0; t < taps; ++t)
            source[t] = resolve(base - axis.radius + t, w.data_begin, w.data_end, w.display_begin,
                                w.display_end);
        if (!filter.separable())
            continue;
        float* weight = axis.weight.data() + size_t(o) * size_t(taps);
        float total = 0.0f;
        for (int t = 0; t < taps; ++t) {
            const float x = axis.offset(o, t);
            weight[t] = is_x ? filter.evaluate_x(x) : filter.evaluate_y(x);
            total += weight[t];
        }
        for (int t = 0; t < taps; ++t)
            weight[t] = total != 0.0f ? weight[t] / total : 0.0f;
    }
    return axis;
}

} // namespace

Box2i parse_resolution(std::string_view text, const Box2i& input_display)
{
    const std::string s(text);
    const auto fail = [&](const std::string& why) -> Box2i {
        throw Error(ErrorCode::InvalidArgument,
                    "resolution \"" + s + "\": " + why + " (expected WxH, S% or SX%xSY%)");
    };
    const int w = input_display.width(), h = input_display.height();
    int out_w = 0, out_h = 0;
    float sx = 0.0f, sy = 0.0f;
    char c1 = 0, c2 = 0, c3 = 0, extra = 0;
    if (std::sscanf(s.c_str(), "%f%c%c%f%c%c", &sx, &c1, &c2, &sy, &c3, &extra) == 5 && c1 == '%' &&
        c2 == 'x' && c3 == '%') {
        out_w = int(float(w) * std::max(0.0f, sx * 0.01f) + 0.5f);
        out_h = int(float(h) * std::max(0.0f, sy * 0.01f) + 0.5f);
    } else if (std::sscanf(s.c_str(), "%f%c%c", &sx, &c1, &extra) == 2 && c1 == '%') {
        const float scale = std::max(0.0f, sx * 0.01f);
        out_w = int(float(w) * scale + 0.5f);
        out_h = int(float(h) * scale + 0.5f);
    } else if (std::sscanf(s.c_str(), "%d%c%d%c", &out_w, &c1, &out_h, &extra) == 3 && c1 == 'x' &&
               s.find_first_not_of("0123456789x") == std::string::npos) {
        // A 0 keeps the input's aspect, rounded as oiiotool rounds it.
        if (out_w == 0 && h != 0)
            out_w = int(float(out_h) * float(w) / float(h) + 0.5f);
        if (out_h == 0 && w != 0)
            out_h = int(float(out_w) * float(h) / float(w) + 0.5f);
    } else {
        return fail("not a resolution");
    }
    if (out_w <= 0 || out_h <= 0)
        return fail("gives an empty image");
    return {input_display.xmin, input_display.ymin, input_display.xmin + out_w - 1,
            input_display.ymin + out_h - 1};
}

Box2i resampled_data_window(const Box2i& input_data, const Box2i& input_display,
                            const Box2i& output_display)
{
    if (input_data.empty())
        return {};
    const float rx = float(output_display.width()) / float(input_display.width());
    const float ry = float(output_display.height()) / float(input_display.height());
    const int x0 =
        output_display.xmin + int(std::floor(float(input_data.xmin - input_display.xmin) * rx));
    const int y0 =
        output_display.ymin + int(std::floor(float(input_data.ymin - input_display.ymin) * ry));
    const int w = int(std::ceil(float(input_data.width()) * rx));
    const int h = int(std::ceil(float(input_data.height()) * ry));
    return {x0, y0, x0 + w - 1, y0 + h - 1};
}

namespace {

/// Whether `output` has the size that one scale s of `input` gives on both axes, each rounded
/// as parse_resolution (oiiotool) rounds it: int(n * s + 0.5) == g holds for
/// (g - 0.5) / n <= s < (g + 0.5) / n, so the two axes' ranges of s must overlap.
bool is_uniform_scale(const Box2i& input, const Box2i& output)
{
    const auto lowest = [](int in, int out) { return (double(out) - 0.5) / double(in); };
    const auto beyond = [](int in, int out) { return (double(out) + 0.5) / double(in); };
    return std::max(lowest(input.width(), output.width()),
                    lowest(input.height(), output.height())) <
           std::min(beyond(input.width(), output.width()), beyond(input.height(), output.height()));
}

} // namespace

float resampled_pixel_aspect(float input_aspect, const Box2i& input_display,
                             const Box2i& output_display)
{
    if (input_display.empty() || output_display.empty() ||
        is_uniform_scale(input_display, output_display))
        return input_aspect;
    const double sx = double(input_display.width()) / double(output_display.width());
    const double sy = double(input_display.height()) / double(output_display.height());
    return float(double(input_aspect) * sx / sy);
}

Filter resample_filter(const ResampleOptions& options, const Box2i& input_display,
                       const Box2i& output_display)
{
    const float rx = float(output_display.width()) / float(input_display.width());
    const float ry = float(output_display.height()) / float(input_display.height());
    const Filter filter = options.filter           ? *options.filter
                          : rx > 1.0f || ry > 1.0f ? make_filter("blackman-harris")
                                                   : make_filter("lanczos3");
    if (filter.explicit_size())
        return filter;
    return filter.with_size(filter.width() * std::max(1.0f, rx),
                            filter.height() * std::max(1.0f, ry));
}

namespace detail {

ResamplePlan make_resample_plan(const Box2i& input_data, const Box2i& input_display,
                                const ResampleOptions& options)
{
    if (input_display.empty())
        throw Error(ErrorCode::InvalidArgument, "cannot resample an image whose display window (" +
                                                    describe(input_display) + ") is empty");
    ResamplePlan plan;
    plan.display_window = options.display_window.empty() ? input_display : options.display_window;
    plan.data_window = options.data_window.empty()
                           ? resampled_data_window(input_data, input_display, plan.display_window)
                           : options.data_window;
    plan.filter = resample_filter(options, input_display, plan.display_window);
    const Box2i& in = input_data;
    const Box2i& out = plan.data_window;
    plan.x = plan_axis(plan.filter, true,
                       {in.xmin, in.xmax, input_display.xmin, input_display.xmax, out.xmin,
                        out.width(), plan.display_window.xmin, plan.display_window.width()});
    plan.y = plan_axis(plan.filter, false,
                       {in.ymin, in.ymax, input_display.ymin, input_display.ymax, out.ymin,
                        out.height(), plan.display_window.ymin, plan.display_window.height()});
    return plan;
}

ResampleChannels resample_channels(const std::vector<Channel>& channels)
{
    ResampleChannels k;
    for (int c = 0; c < int(channels.size()); ++c) {
        const Channel& ch = channels[size_t(c)];
        if (ch.type == PixelType::Uint)
            k.ids.push_back(c);
        else if (ch.role == ChannelRole::Z)
            k.z = c;
        else if (ch.role == ChannelRole::ZBack)
            k.zback = c;
        else
            k.linear.push_back(c);
    }
    return k;
}

std::pair<int, int> rows_read(const AxisPlan& y)
{
    int first = std::numeric_limits<int>::max(), last = -1;
    for (size_t k = 0; k < y.source.size(); ++k)
        if (y.source[k] >= 0 && y.weight[k] != 0.0f) {
            first = std::min(first, y.source[k]);
            last = std::max(last, y.source[k]);
        }
    return {first, last};
}

bool footprints_are_disjoint(const AxisPlan& axis, int input_count)
{
    std::vector<int> owner(size_t(std::max(input_count, 0)), -1);
    const int taps = axis.taps();
    for (int o = 0; o < axis.outputs; ++o)
        for (int t = 0; t < taps; ++t) {
            const size_t k = size_t(o) * size_t(taps) + size_t(t);
            const int s = axis.source[k];
            if (s < 0 || axis.weight[k] == 0.0f)
                continue;
            if (owner[size_t(s)] >= 0 && owner[size_t(s)] != o)
                return false;
            owner[size_t(s)] = o;
        }
    return true;
}

std::vector<std::pair<int, int>> footprints(const AxisPlan& axis)
{
    std::vector<std::pair<int, int>> spans(size_t(axis.outputs),
                                           {std::numeric_limits<int>::max(), -1});
    const int taps = axis.taps();
    for (int o = 0; o < axis.outputs; ++o)
        for (int t = 0; t < taps; ++t) {
            const size_t k = size_t(o) * size_t(taps) + size_t(t);
            if (axis.source[k] < 0 || axis.weight[k] == 0.0f)
                continue;
            auto& [first, last] = spans[size_t(o)];
            first = std::min(first, axis.source[k]);
            last = std::max(last, axis.source[k]);
        }
    return spans;
}

bool merges_by_rows(const ResamplePlan& plan, const Box2i& input_data)
{
    if (input_data.empty() || !plan.filter.separable() ||
        !footprints_are_disjoint(plan.x, input_data.width()) ||
        !footprints_are_disjoint(plan.y, input_data.height()))
        return false;
    int previous_last = -1;
    for (const auto& [first, last] : footprints(plan.y)) {
        if (first > last)
            continue;
        if (first <= previous_last)
            return false;
        previous_last = last;
    }
    return true;
}

bool is_identity(const AxisPlan& axis)
{
    const int taps = axis.taps();
    for (int o = 0; o < axis.outputs; ++o)
        for (int t = 0; t < taps; ++t) {
            const size_t k = size_t(o) * size_t(taps) + size_t(t);
            const bool own = axis.source[k] == o;
            if (axis.weight[k] != (own && t == axis.radius ? 1.0f : 0.0f))
                return false;
        }
    return true;
}

} // namespace detail
FPC_NAMESPACE_END
