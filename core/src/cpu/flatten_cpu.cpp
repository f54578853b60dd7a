// Pixel-parallel (PPC) and fragment-parallel (FPC) flatten on oneTBB.
#include "cpu/colour_matrix_pvt.h"
#include "cpu/flatten_cpu_pvt.h"
#include "cpu/pixel_composite_pvt.h"

#include <fpc/detail/sample_math.h>

#include <tbb/blocked_range.h>
#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <vector>

FPC_NAMESPACE_BEGIN
namespace cpu {
namespace {

using Scratch = tbb::enumerable_thread_specific<PixelScratch>;

/// PPC: one task walks whole pixels. TBB's work stealing balances uneven pixels; a single very
/// deep pixel still runs on one thread, which is what FPC is for.
void flatten_pixel_parallel(const BandAccess& band)
{
    Scratch scratch;
    tbb::parallel_for(tbb::blocked_range<int64_t>(0, band.pixel_count, 256),
                      [&](const tbb::blocked_range<int64_t>& r) {
                          PixelScratch& s = scratch.local();
                          for (int64_t p = r.begin(); p < r.end(); ++p)
                              flatten_pixel(band, p, s);
                      });
}

constexpr uint64_t k_chunk = uint64_t(1) << 14; // samples per FPC chunk

/// Samples [first, last) of one chunk of the band's sample array.
struct Chunk {
    uint64_t first;
    uint64_t last;
};

std::vector<Chunk> make_chunks(uint64_t samples)
{
    std::vector<Chunk> chunks;
    for (uint64_t first = 0; first < samples; first += k_chunk)
        chunks.push_back({first, std::min(samples, first + k_chunk)});
    return chunks;
}

/// Per-sample state of the fragment-parallel schedule over the simple pixels of a band.
struct FragmentState {
    std::vector<uint8_t> head;   ///< 1 at the first sample of each pixel
    std::vector<uint8_t> simple; ///< per pixel
    std::vector<double> t;       ///< exclusive transmittance, one group at a time
};

/// Transmittance factor of one sample: 1 - a, exactly 0 for an opaque sample.
inline double transmit(float a)
{
    return detail::is_opaque(a) ? 0.0 : 1.0 - double(a);
}

/// Exclusive segmented product scan of (1 - a) over all samples, split by samples, not pixels:
/// local scans per chunk, a serial pass over the chunk carries, then the carries applied.
void transmittance_scan(const std::vector<Chunk>& chunks, const float* alpha, FragmentState& st)
{
    std::vector<double> tail(chunks.size());
    std::vector<uint8_t> has_head(chunks.size());
    tbb::parallel_for(size_t(0), chunks.size(), [&](size_t c) {
        double run = 1.0;
        bool seen = false;
        for (uint64_t i = chunks[c].first; i < chunks[c].last; ++i) {
            if (st.head[i]) {
                run = 1.0;
                seen = true;
            }
            st.t[i] = run;
            run *= transmit(alpha[i]);
        }
        tail[c] = run;
        has_head[c] = seen;
    });
    std::vector<double> carry(chunks.size(), 1.0);
    for (size_t c = 1; c < chunks.size(); ++c)
        carry[c] = has_head[c - 1] ? tail[c - 1] : carry[c - 1] * tail[c - 1];
    tbb::parallel_for(size_t(1), chunks.size(), [&](size_t c) {
        for (uint64_t i = chunks[c].first; i < chunks[c].last && !st.head[i]; ++i)
            st.t[i] *= carry[c];
    });
}

/// Pixel holding sample i (offsets is non-decreasing).
int64_t pixel_of_sample(const BandAccess& band, uint64_t i)
{
    const uint64_t* end = band.offsets + band.pixel_count + 1;
    return int64_t(std::upper_bound(band.offsets, end, i) - band.offsets) - 1;
}

/// Segmented sums of t[i] * colour[i] per simple pixel for the colours of one alpha group,
/// split by samples. Each pixel's sums are written by the chunk holding its first sample; parts
/// in later chunks are added afterwards in chunk order, so the result does not depend on the
/// thread count. sums is [colour][pixel].
void weighted_sums(const BandAccess& band, const std::vector<Chunk>& chunks,
                   const FragmentState& st, const std::vector<int>& colours,
                   std::vector<std::vector<double>>& sums)
{
    const size_t nc = colours.size();
    struct Partial {
        int64_t pixel = -1;
        std::vector<double> sum;
    };
    std::vector<Partial> partial(chunks.size());
    tbb::parallel_for(size_t(0), chunks.size(), [&](size_t c) {
        std::vector<double> sum(nc, 0.0);
        int64_t p = pixel_of_sample(band, chunks[c].first);
        bool leading = !st.head[chunks[c].first];
        const auto flush = [&] {
            if (leading)
                partial[c] = {p, sum};
            else
                for (size_t k = 0; k < nc; ++k)
                    sums[k][size_t(p)] = sum[k];
            leading = false;
            std::fill(sum.begin(), sum.end(), 0.0);
        };
        for (uint64_t i = chunks[c].first; i < chunks[c].last; ++i) {
            if (st.head[i] && i != chunks[c].first) {
                flush();
                p = pixel_of_sample(band, i);
            }
            if (st.t[i] != 0.0)
                for (size_t k = 0; k < nc; ++k)
                    sum[k] += st.t[i] * band.colour[size_t(colours[k])][i];
        }
        flush();
    });
    for (const Partial& part : partial)
        if (part.pixel >= 0)
            for (size_t k = 0; k < nc; ++k)
                sums[k][size_t(part.pixel)] += part.sum[k];
}

void flatten_general_pixels(const BandAccess& band, const FragmentState& st)
{
    Scratch scratch;
    tbb::parallel_for(tbb::blocked_range<int64_t>(0, band.pixel_count, 256),
                      [&](const tbb::blocked_range<int64_t>& r) {
                          PixelScratch& s = scratch.local();
                          for (int64_t p = r.begin(); p < r.end(); ++p) {
                              if (band.samples(p) == 0)
                                  write_empty_pixel(band, p);
                              else if (!st.simple[size_t(p)])
                                  flatten_general_pixel(band, p, s);
                          }
                      });
}

/// FPC: the paper's schedule. Simple pixels (nearly all of a real file) go through a
/// segmented transmittance scan and segmented sums over the band's whole sample array; pixels
/// that need the continuous formulation (volumes, coincident or unsorted samples) are
/// flattened per pixel.
void flatten_fragment_parallel(const BandAccess& band)
{
    const uint64_t samples = band.offsets[band.pixel_count];
    FragmentState st;
    st.simple.resize(size_t(band.pixel_count));
    st.head.assign(samples, 0);
    tbb::parallel_for(int64_t(0), band.pixel_count, [&](int64_t p) {
        st.simple[size_t(p)] = is_simple_pixel(band, p);
        if (band.samples(p) > 0)
            st.head[band.offsets[p]] = 1;
    });
    flatten_general_pixels(band, st);
    if (samples == 0)
        return;

    const std::vector<Chunk> chunks = make_chunks(samples);
    st.t.resize(samples);
    const auto simple_nonempty = [&](int64_t p) {
        return st.simple[size_t(p)] && band.samples(p) > 0;
    };
    for (int g = 0; g < band.groups(); ++g) {
        transmittance_scan(chunks, band.alpha[g], st);
        const std::vector<int>& colours = band.group_colours[size_t(g)];
        std::vector<std::vector<double>> sums(colours.size(),
                                              std::vector<double>(size_t(band.pixel_count)));
        weighted_sums(band, chunks, st, colours, sums);
        tbb::parallel_for(int64_t(0), band.pixel_count, [&](int64_t p) {
            if (!simple_nonempty(p))
                return;
            const int64_t d = band.dst_index(p);
            const uint64_t last = band.offsets[p + 1] - 1;
            write_group_alpha(band, g, p, 1.0 - st.t[last] * transmit(band.alpha[g][last]));
            for (size_t k = 0; k < colours.size(); ++k)
                band.colour_out[size_t(colours[k])][d] = float(sums[k][size_t(p)]);
        });
    }
    tbb::parallel_for(int64_t(0), band.pixel_count, [&](int64_t p) {
        if (!simple_nonempty(p))
            return;
        const int64_t front = front_sample(band, p, true);
        if (front < 0)
            write_empty_pixel(band, p); // all alphas 0: an empty pixel (SPEC.md section 4)
        else
            write_front_values(band, p, front);
    });
}

} // namespace

void flatten(FlatImage& dst, const DeepImage& src, const detail::FlattenLayout& layout,
             Schedule schedule)
{
    // Filtered z mode: simple pixels (points at distinct depths, each its own tidy sample)
    // composite Z * alpha like a colour; general pixels compute their tidy midpoints in the
    // sweep (pixel_composite.cpp).
    std::vector<float> depths;
    std::vector<float> coverage_alpha;
    if (layout.z_mode == ZMode::Filtered && layout.z_out >= 0) {
        const float* z = layout.z >= 0 ? src.floats(layout.z) : nullptr;
        const float* alpha = src.floats(layout.groups[size_t(layout.coverage_group)].alpha_in);
        depths.resize(src.sample_count());
        tbb::parallel_for(uint64_t(0), src.sample_count(), [&](uint64_t i) {
            depths[i] = float(double(z ? z[i] : 0.0f) * double(alpha[i]));
        });
    }
    const BandAccess band = make_band_access(src, dst, layout, depths, coverage_alpha);
    if (schedule == Schedule::Fragment)
        flatten_fragment_parallel(band);
    else
        flatten_pixel_parallel(band);
    if (band.coverage_alpha)
        tbb::parallel_for(int64_t(0), band.pixel_count,
                          [&](int64_t p) { finish_filtered_depth(band, p); });
    if (layout.matrix_out[0] >= 0)
        apply_colour_matrix(dst, src.data_window(), layout.matrix_out, layout.matrix);
}

} // namespace cpu
FPC_NAMESPACE_END
