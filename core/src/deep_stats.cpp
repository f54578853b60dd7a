#include <fpc/deep_stats.h>

#include <tbb/blocked_range.h>
#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_reduce.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <iomanip>
#include <limits>
#include <ostream>
#include <sstream>
#include <string>
#include <vector>

FPC_NAMESPACE_BEGIN

namespace {

/// Histogram bin of a sample count: 0 for 0, else the bit width (1, 2-3, 4-7, ...).
int bin_of(uint32_t count)
{
    int bin = 0;
    while (count) {
        ++bin;
        count >>= 1;
    }
    return bin;
}

constexpr int k_bins = 33; // bin_of(UINT32_MAX) + 1

/// A sample's place in depth; back = max(Z, ZBack), so a point sample has back == front.
struct Span {
    float front;
    float back;
};

bool before(const Span& a, const Span& b)
{
    return a.front < b.front || (a.front == b.front && a.back < b.back);
}

/// Order facts of one pixel.
struct PixelOrder {
    bool unsorted = false;
    bool overlapping = false;
    bool coincident = false;
};

/// Scans spans in sorted order: a sample overlaps when it starts strictly inside an earlier
/// volume sample (Z_i < Z < ZBack_i), or when two volume samples start at the same Z with
/// different ZBack; it is coincident with its predecessor when both Z and ZBack are equal.
/// Point samples that touch the front or back of a volume do not overlap it (SPEC.md section 3).
void scan_sorted(const Span* spans, size_t n, PixelOrder& order)
{
    constexpr float k_low = -std::numeric_limits<float>::infinity();
    float earlier_back = k_low; // furthest ZBack of the volumes in earlier Z groups
    float group_back = k_low;   // furthest ZBack of the volumes at the current Z
    for (size_t i = 0; i < n; ++i) {
        const Span& s = spans[i];
        if (i == 0 || s.front != spans[i - 1].front) {
            earlier_back = std::max(earlier_back, group_back);
            group_back = k_low;
        } else if (s.back == spans[i - 1].back) {
            order.coincident = true;
        } else if (s.back > s.front && group_back > s.front) {
            order.overlapping = true;
        }
        if (s.front < earlier_back)
            order.overlapping = true;
        if (s.back > s.front)
            group_back = std::max(group_back, s.back);
    }
}

/// Partial statistics of a range of rows; joined in any order with the same result.
struct Partial {
    int64_t empty_pixels = 0;
    uint64_t total_samples = 0;
    uint32_t max_samples = 0;
    int64_t max_pixel = std::numeric_limits<int64_t>::max(); ///< linear index in the band
    std::array<int64_t, k_bins> histogram{};
    int64_t unsorted_pixels = 0;
    uint64_t volume_samples = 0;
    int64_t overlapping_pixels = 0;
    int64_t coincident_pixels = 0;

    void join(const Partial& o)
    {
        empty_pixels += o.empty_pixels;
        total_samples += o.total_samples;
        if (o.max_samples > max_samples ||
            (o.max_samples == max_samples && o.max_pixel < max_pixel)) {
            max_samples = o.max_samples;
            max_pixel = o.max_pixel;
        }
        for (int k = 0; k < k_bins; ++k)
            histogram[k] += o.histogram[k];
        unsorted_pixels += o.unsorted_pixels;
        volume_samples += o.volume_samples;
        overlapping_pixels += o.overlapping_pixels;
        coincident_pixels += o.coincident_pixels;
    }
};

/// Statistics of the rows [y0, y1) of a band (y relative to the band's data window).
class RowScanner {
public:
    RowScanner(const DeepImage& band, tbb::enumerable_thread_specific<std::vector<Span>>& scratch)
        : m_band(band), m_scratch(scratch)
    {
        const int zc = band.find_channel("Z");
        const int zbc = band.find_channel("ZBack");
        m_z = zc >= 0 && band.channels()[zc].type != PixelType::Uint ? band.floats(zc) : nullptr;
        m_zback = m_z && zbc >= 0 && band.channels()[zbc].type != PixelType::Uint ? band.floats(zbc)
                                                                                  : nullptr;
    }

    bool has_z() const { return m_z != nullptr; }

    void scan(int y0, int y1, Partial& out) const
    {
        const int64_t width = m_band.data_window().width();
        const uint64_t* offsets = m_band.offsets();
        std::vector<Span>& spans = m_scratch.local();
        for (int64_t p = y0 * width; p < y1 * width; ++p) {
            const uint32_t n = uint32_t(offsets[p + 1] - offsets[p]);
            out.total_samples += n;
            ++out.histogram[bin_of(n)];
            if (n == 0)
                ++out.empty_pixels;
            if (n > out.max_samples || (n == out.max_samples && p < out.max_pixel)) {
                out.max_samples = n;
                out.max_pixel = p;
            }
            if (!m_z)
                continue;
            if (m_zback)
                out.volume_samples += count_volumes(offsets[p], offsets[p + 1]);
            if (n < 2)
                continue;
            const PixelOrder order = pixel_order(offsets[p], n, spans);
            out.unsorted_pixels += order.unsorted;
            out.overlapping_pixels += order.overlapping;
            out.coincident_pixels += order.coincident;
        }
    }

private:
    Span span(uint64_t s) const
    {
        const float z = m_z[s];
        return {z, m_zback ? std::max(z, m_zback[s]) : z};
    }

    uint64_t count_volumes(uint64_t begin, uint64_t end) const
    {
        uint64_t count = 0;
        for (uint64_t s = begin; s < end; ++s)
            count += m_zback[s] > m_z[s];
        return count;
    }

    PixelOrder pixel_order(uint64_t first, uint32_t n, std::vector<Span>& spans) const
    {
        PixelOrder order;
        spans.resize(n);
        for (uint32_t i = 0; i < n; ++i) {
            spans[i] = span(first + i);
            if (i > 0 && before(spans[i], spans[i - 1]))
                order.unsorted = true;
        }
        if (order.unsorted)
            std::stable_sort(spans.begin(), spans.end(), before);
        scan_sorted(spans.data(), n, order);
        return order;
    }

    const DeepImage& m_band;
    tbb::enumerable_thread_specific<std::vector<Span>>& m_scratch;
    const float* m_z = nullptr;
    const float* m_zback = nullptr;
};

} // namespace

void DeepStats::add(const DeepImage& band)
{
    const Box2i& window = band.data_window();
    if (window.empty())
        return;
    tbb::enumerable_thread_specific<std::vector<Span>> scratch;
    const RowScanner scanner(band, scratch);
    const Partial part = tbb::parallel_reduce(
        tbb::blocked_range<int>(0, window.height()), Partial{},
        [&](const tbb::blocked_range<int>& rows, Partial acc) {
            scanner.scan(rows.begin(), rows.end(), acc);
            return acc;
        },
        [](Partial a, const Partial& b) {
            a.join(b);
            return a;
        });

    const int width = window.width();
    const int x = window.xmin + int(part.max_pixel % width);
    const int y = window.ymin + int(part.max_pixel / width);
    if (pixels == 0 || part.max_samples > max_samples ||
        (part.max_samples == max_samples && (y < max_y || (y == max_y && x < max_x)))) {
        max_samples = part.max_samples;
        max_x = x;
        max_y = y;
    }
    pixels += band.pixel_count();
    empty_pixels += part.empty_pixels;
    total_samples += part.total_samples;
    int used = k_bins;
    while (used > 0 && part.histogram[used - 1] == 0)
        --used;
    if (histogram.size() < size_t(used))
        histogram.resize(size_t(used), 0);
    for (int k = 0; k < used; ++k)
        histogram[k] += part.histogram[k];
    unsorted_pixels += part.unsorted_pixels;
    volume_samples += part.volume_samples;
    overlapping_pixels += part.overlapping_pixels;
    coincident_pixels += part.coincident_pixels;
    has_z = has_z || scanner.has_z();
}

namespace {

/// "0", "1", "2-3", "4-7", ...
std::string bin_label(size_t bin)
{
    if (bin <= 1)
        return std::to_string(bin);
    const uint64_t lo = uint64_t(1) << (bin - 1);
    return std::to_string(lo) + "-" + std::to_string(2 * lo - 1);
}

std::string percent(int64_t part, int64_t whole)
{
    std::ostringstream os;
    os << std::fixed << std::setprecision(1) << (whole ? 100.0 * double(part) / double(whole) : 0.0)
       << "%";
    return os.str();
}

} // namespace

std::ostream& operator<<(std::ostream& os, const DeepStats& s)
{
    const auto line = [&os](const char* name) -> std::ostream& {
        return os << "  " << std::left << std::setw(20) << name << std::right;
    };
    const int64_t nonempty = s.pixels - s.empty_pixels;
    std::ostringstream mean;
    mean << std::fixed << std::setprecision(3) << s.mean_samples() << " per pixel, "
         << (nonempty ? double(s.total_samples) / double(nonempty) : 0.0) << " per non-empty pixel";
    line("pixels:") << s.pixels << "\n";
    line("samples:") << s.total_samples << "\n";
    line("mean samples:") << mean.str() << "\n";
    line("max samples:") << s.max_samples << " at pixel (" << s.max_x << ", " << s.max_y << ")\n";
    line("empty pixels:") << s.empty_pixels << " (" << percent(s.empty_pixels, s.pixels) << ")\n";
    if (!s.has_z) {
        line("depth order:") << "not known (no Z channel)\n";
    } else {
        line("sorted:") << (s.unsorted_pixels ? "no, " : "yes, ") << s.unsorted_pixels
                        << " unsorted pixels\n";
        line("volume samples:") << (s.volume_samples ? "yes, " : "no, ") << s.volume_samples
                                << " samples with ZBack > Z\n";
        line("overlaps:") << (s.overlapping_pixels ? "yes, " : "no, ") << s.overlapping_pixels
                          << " pixels\n";
        line("coincident samples:")
            << (s.coincident_pixels ? "yes, " : "no, ") << s.coincident_pixels << " pixels\n";
    }
    os << "  histogram (samples per pixel: pixels):\n";
    for (size_t k = 0; k < s.histogram.size(); ++k) {
        if (s.histogram[k] == 0)
            continue;
        os << "    " << std::left << std::setw(18) << (bin_label(k) + ":") << std::right
           << std::setw(10) << s.histogram[k] << "  (" << percent(s.histogram[k], s.pixels)
           << ")\n";
    }
    return os;
}

FPC_NAMESPACE_END
