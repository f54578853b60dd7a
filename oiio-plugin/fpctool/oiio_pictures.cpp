#include "oiio_pictures_pvt.h"

#include <fpc/atomic_file.h>
#include <fpc/error.h>

#include <OpenImageIO/imagebuf.h>
#include <OpenImageIO/imagebufalgo.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numeric>
#include <vector>

FPC_NAMESPACE_BEGIN
namespace oiio {

namespace {

namespace IBA = OIIO::ImageBufAlgo;

/// DejaVu Sans (Debian's fonts-dejavu-core), which OpenImageIO finds by name in
/// /usr/share/fonts; its own default font is not installed on Debian.
constexpr const char* k_font = "DejaVuSans";
constexpr const char* k_colour_map = "viridis";

const float k_background[3] = {0.12f, 0.12f, 0.12f};
const float k_ink[3] = {0.92f, 0.92f, 0.92f};
const float k_paper[3] = {1.0f, 1.0f, 1.0f};
const float k_pen[3] = {0.1f, 0.1f, 0.1f};
const float k_bars[3] = {0.23f, 0.32f, 0.55f};
const float k_empty_bar[3] = {0.6f, 0.6f, 0.6f};

/// A picture being drawn: an RGB float canvas.
OIIO::ImageBuf canvas(int width, int height, const float* colour)
{
    OIIO::ImageBuf image(OIIO::ImageSpec(width, height, 3, OIIO::TypeDesc::FLOAT));
    IBA::fill(image, {colour, 3});
    return image;
}

void check(bool ok, const OIIO::ImageBuf& image, const std::string& path, const char* what)
{
    if (ok && !image.has_error())
        return;
    std::string message = image.geterror();
    std::replace(message.begin(), message.end(), '\n', ' ');
    throw Error(ErrorCode::Io, "cannot draw \"" + path + "\" (" + what + "): " + message);
}

/// OpenImageIO's colour maps are linear values; the picture holds display values (8-bit PNG),
/// so mapped images are encoded with a 2.2 gamma before they are pasted (the canvas, text and
/// lines are given in display values already).
OIIO::ImageBuf mapped(const OIIO::ImageBuf& values, const std::string& path, const char* what)
{
    OIIO::ImageBuf linear = IBA::color_map(values, 0, k_colour_map);
    check(linear.initialized(), linear, path, what);
    const float encode[3] = {1 / 2.2f, 1 / 2.2f, 1 / 2.2f};
    OIIO::ImageBuf display = IBA::pow(linear, {encode, 3});
    check(display.initialized(), display, path, what);
    return display;
}

void text(OIIO::ImageBuf& image, const std::string& path, int x, int y, const std::string& words,
          int size, const float* colour, IBA::TextAlignX align_x = IBA::TextAlignX::Left,
          IBA::TextAlignY align_y = IBA::TextAlignY::Baseline)
{
    const bool ok =
        IBA::render_text(image, x, y, words, size, k_font, {colour, 3}, align_x, align_y);
    if (!ok)
        throw Error(ErrorCode::Io, "cannot draw \"" + path + "\": OpenImageIO found no font \"" +
                                       std::string(k_font) +
                                       "\" (Debian: apt-get install fonts-dejavu-core)");
}

/// Writes `image` to `path` through a temporary file.
void save(const OIIO::ImageBuf& image, const std::string& path)
{
    AtomicFile temp(path);
    if (!image.write(temp.temp_path(), OIIO::TypeDesc::UINT8)) {
        std::string message = image.geterror();
        std::replace(message.begin(), message.end(), '\n', ' ');
        throw Error(ErrorCode::Io, "cannot write \"" + path + "\": " + message);
    }
    temp.commit();
}

std::string number(double value)
{
    char text[32];
    if (value >= 1e6)
        std::snprintf(text, sizeof text, "%.3g", value);
    else
        std::snprintf(text, sizeof text, "%.0f", value);
    return text;
}

uint32_t max_count(const SampleCounts& counts)
{
    return counts.counts.empty() ? 0
                                 : *std::max_element(counts.counts.begin(), counts.counts.end());
}

// ---------------------------------------------------------------------------------------------
// Heatmap.

/// Where `samples` falls on the heatmap's scale: log2(1 + n) / log2(1 + max), so that the long
/// tails of deep images do not leave most pixels at the bottom of the map.
float scale_position(double samples, double scale_max)
{
    return float(std::clamp(std::log2(1 + samples) / std::log2(1 + scale_max), 0.0, 1.0));
}

/// The samples of every display-window pixel on the map's scale, and a mask of the non-empty
/// ones (pixels outside the data window are empty).
void scale_counts(const SampleCounts& counts, double scale_max, OIIO::ImageBuf& position,
                  OIIO::ImageBuf& mask)
{
    const Box2i& display = counts.display_window;
    const Box2i& data = counts.data_window;
    const OIIO::ImageSpec spec(display.width(), display.height(), 1, OIIO::TypeDesc::FLOAT);
    position.reset(spec);
    mask.reset(spec);
    IBA::zero(position);
    IBA::zero(mask);
    std::vector<float> row_position(size_t(display.width()));
    std::vector<float> row_mask(size_t(display.width()));
    for (int y = std::max(display.ymin, data.ymin); y <= std::min(display.ymax, data.ymax); ++y) {
        std::fill(row_position.begin(), row_position.end(), 0.0f);
        std::fill(row_mask.begin(), row_mask.end(), 0.0f);
        for (int x = std::max(display.xmin, data.xmin); x <= std::min(display.xmax, data.xmax);
             ++x) {
            const uint32_t n =
                counts.counts[size_t(y - data.ymin) * size_t(data.width()) + size_t(x - data.xmin)];
            row_position[size_t(x - display.xmin)] = scale_position(n, scale_max);
            row_mask[size_t(x - display.xmin)] = n > 0 ? 1.0f : 0.0f;
        }
        const int row = y - display.ymin;
        const OIIO::ROI roi(0, display.width(), row, row + 1, 0, 1, 0, 1);
        position.set_pixels(roi, OIIO::TypeDesc::FLOAT, row_position.data());
        mask.set_pixels(roi, OIIO::TypeDesc::FLOAT, row_mask.data());
    }
}

/// The scale's ticks: 1, 2, 4, ... up to the maximum, and the maximum.
std::vector<double> heatmap_ticks(double scale_max)
{
    std::vector<double> ticks;
    for (double t = 1; t < scale_max; t *= 2)
        ticks.push_back(t);
    if (ticks.size() > 10) { // keep every other power of two on deep scales
        std::vector<double> fewer;
        for (size_t i = 0; i < ticks.size(); i += 2)
            fewer.push_back(ticks[i]);
        ticks = fewer;
    }
    ticks.push_back(scale_max);
    return ticks;
}

/// The colour bar: the map from 0 (bottom) to 1 (top), `width` x `height`.
OIIO::ImageBuf colour_bar(int width, int height, const std::string& path)
{
    OIIO::ImageBuf ramp(OIIO::ImageSpec(width, height, 1, OIIO::TypeDesc::FLOAT));
    const float top = 1.0f, bottom = 0.0f;
    IBA::fill(ramp, {&top, 1}, {&bottom, 1});
    return mapped(ramp, path, "colour bar");
}

} // namespace

void write_heatmap_picture(const std::string& path, const SampleCounts& counts, uint32_t scale_max)
{
    const Box2i& display = counts.display_window;
    if (display.empty())
        throw Error(ErrorCode::InvalidArgument,
                    "cannot draw \"" + path + "\": the display window is empty");
    const uint32_t image_max = max_count(counts);
    const double top = std::max<double>(1, scale_max > 0 ? scale_max : image_max);

    OIIO::ImageBuf position, mask;
    scale_counts(counts, top, position, mask);
    OIIO::ImageBuf map = mapped(position, path, "colour map");
    OIIO::ImageBuf mask3 = IBA::channels(mask, 3, {0, 0, 0});
    check(IBA::mul(map, map, mask3), map, path, "empty pixels");

    // Small images are enlarged by whole factors (pixels stay square and sharp).
    const int longest = std::max(display.width(), display.height());
    const int zoom = std::max(1, 512 / longest);
    const int map_width = display.width() * zoom;
    const int map_height = display.height() * zoom;
    if (zoom > 1) {
        map = IBA::resample(map, false, OIIO::ROI(0, map_width, 0, map_height, 0, 1, 0, 3));
        check(map.initialized(), map, path, "zoom");
    }

    const int margin = 16, title_height = 56, legend_width = 170;
    const int bar_width = 24, bar_height = std::max(200, std::min(map_height, 480));
    OIIO::ImageBuf picture =
        canvas(margin + map_width + legend_width,
               title_height + std::max(map_height, bar_height + 40) + margin, k_background);
    check(IBA::paste(picture, margin, title_height, 0, 0, map), picture, path, "map");
    text(picture, path, margin, 26, "samples per pixel: " + counts.name, 18, k_ink);
    text(picture, path, margin, 46,
         "max " + number(image_max) + ", log scale" +
             (zoom > 1 ? ", shown " + std::to_string(zoom) + "x" : std::string()),
         13, k_ink);

    const int bar_x = margin + map_width + 24;
    const int bar_y = title_height;
    check(IBA::paste(picture, bar_x, bar_y, 0, 0, colour_bar(bar_width, bar_height, path)), picture,
          path, "legend");
    for (double tick : heatmap_ticks(top)) {
        const int y =
            bar_y + int(std::lround((1.0 - scale_position(tick, top)) * double(bar_height - 1)));
        check(IBA::render_line(picture, bar_x + bar_width, y, bar_x + bar_width + 5, y, {k_ink, 3}),
              picture, path, "tick");
        const bool clipped = tick == top && image_max > top; // the top colour also means "more"
        text(picture, path, bar_x + bar_width + 9, y, number(tick) + (clipped ? "+" : ""), 13,
             k_ink, IBA::TextAlignX::Left, IBA::TextAlignY::Center);
    }
    const int swatch_y = bar_y + bar_height + 12;
    const float black[3] = {0, 0, 0};
    check(IBA::render_box(picture, bar_x, swatch_y, bar_x + bar_width - 1, swatch_y + 13,
                          {black, 3}, true),
          picture, path, "legend");
    check(IBA::render_box(picture, bar_x, swatch_y, bar_x + bar_width - 1, swatch_y + 13,
                          {k_ink, 3}, false),
          picture, path, "legend");
    text(picture, path, bar_x + bar_width + 9, swatch_y + 7, "0 (empty)", 13, k_ink,
         IBA::TextAlignX::Left, IBA::TextAlignY::Center);
    save(picture, path);
}

// ---------------------------------------------------------------------------------------------
// Histogram.

namespace {

/// A round step for about `target` ticks over [0, span].
double nice_step(double span, int target)
{
    const double raw = std::max(1.0, span / target);
    const double decade = std::pow(10, std::floor(std::log10(raw)));
    for (double m : {1.0, 2.0, 5.0, 10.0})
        if (m * decade >= raw)
            return m * decade;
    return 10 * decade;
}

std::string power_of_ten(int exponent)
{
    return exponent <= 5 ? number(std::pow(10.0, exponent)) : "1e" + std::to_string(exponent);
}

} // namespace

void write_histogram_picture(const std::string& path, const SampleCounts& counts)
{
    const uint32_t most = max_count(counts);
    // Bins of whole sample counts: one per count up to 256 bins, wider ones beyond.
    const uint32_t bin_width = std::max<uint32_t>(1, (most + 256) / 256);
    const size_t bins = size_t(most / bin_width) + 1;
    std::vector<int64_t> pixels(bins, 0);
    for (uint32_t n : counts.counts)
        ++pixels[n / bin_width];
    const int64_t tallest = *std::max_element(pixels.begin(), pixels.end());
    // The y axis runs from 10^-0.3 (so a bin of one pixel shows) to the next power of ten.
    const double y_bottom = -0.3;
    const double y_top =
        std::max(1.0, std::ceil(std::log10(double(std::max<int64_t>(1, tallest)))));

    const int left = 90, right = 30, top = 84, bottom = 64;
    const int plot_width = 800, plot_height = 400;
    OIIO::ImageBuf picture = canvas(left + plot_width + right, top + plot_height + bottom, k_paper);
    // Bin b covers [b, b + 1) bin widths of the x axis; its bar leaves a gap when there is room.
    const auto x_of = [&](double samples) {
        return left + int(std::lround(samples / double(bins * bin_width) * plot_width));
    };
    const int gap = plot_width / int(bins) >= 6 ? 1 : 0;
    const auto y_of = [&](double log_pixels) {
        return top + plot_height -
               int(std::lround((log_pixels - y_bottom) / (y_top - y_bottom) * plot_height));
    };
    for (size_t b = 0; b < bins; ++b) {
        if (pixels[b] == 0)
            continue;
        const int x0 = x_of(double(b * bin_width)) + gap;
        const int x1 = std::max(x0, x_of(double((b + 1) * bin_width)) - 1 - gap);
        const int y = y_of(std::log10(double(pixels[b])));
        check(IBA::render_box(picture, x0, y, x1, top + plot_height - 1,
                              {b == 0 ? k_empty_bar : k_bars, 3}, true),
              picture, path, "bar");
    }
    // Axes, ticks and labels.
    check(IBA::render_line(picture, left, top, left, top + plot_height, {k_pen, 3}), picture, path,
          "axis");
    check(IBA::render_line(picture, left, top + plot_height, left + plot_width, top + plot_height,
                           {k_pen, 3}),
          picture, path, "axis");
    for (int e = 0; e <= int(y_top); ++e) {
        const int y = y_of(e);
        check(IBA::render_line(picture, left - 6, y, left, y, {k_pen, 3}), picture, path, "tick");
        text(picture, path, left - 10, y, power_of_ten(e), 13, k_pen, IBA::TextAlignX::Right,
             IBA::TextAlignY::Center);
    }
    // Ticks label sample counts at the middle of their bins.
    const double step = nice_step(double(most), 8);
    for (double s = 0; s <= double(most); s += step) {
        const int x = x_of(s + 0.5 * bin_width);
        check(IBA::render_line(picture, x, top + plot_height, x, top + plot_height + 6, {k_pen, 3}),
              picture, path, "tick");
        text(picture, path, x, top + plot_height + 10, number(s), 13, k_pen,
             IBA::TextAlignX::Center, IBA::TextAlignY::Top);
    }
    const uint64_t total = std::accumulate(counts.counts.begin(), counts.counts.end(), uint64_t(0));
    text(picture, path, left, 26, "samples per pixel: " + counts.name, 18, k_pen);
    text(picture, path, left, 48,
         number(double(counts.counts.size())) + " pixels, " + number(double(total)) +
             " samples, max " + number(most) +
             (bin_width > 1 ? ", bins of " + std::to_string(bin_width) : std::string()) +
             "; grey: empty pixels",
         13, k_pen);
    text(picture, path, left + plot_width / 2, top + plot_height + 48, "samples per pixel", 14,
         k_pen, IBA::TextAlignX::Center, IBA::TextAlignY::Baseline);
    text(picture, path, left - 10, top - 12, "pixels (log)", 13, k_pen, IBA::TextAlignX::Center,
         IBA::TextAlignY::Baseline);
    save(picture, path);
}

} // namespace oiio
FPC_NAMESPACE_END
