// The one-pass flatten of shallow bands: each thread sorts, composites and finishes its pixels in
// one read of them. The few it cannot take (volumes, coincident depths, long pixels) are left
// to the usual passes, after a second pass over the band (run only when there are such pixels)
// marks which pixels the first one finished and classifies the others. Included by
// flatten_cuda.cu.
#pragma once

#include "cuda/band_pvt.cuh"
#include "cuda/composite_pvt.cuh"
#include "cuda/finish_pvt.cuh"

#include <climits>
#include <cstdint>

FPC_NAMESPACE_BEGIN
namespace cuda {
namespace detail {

/// One pixel's simple composite, front to back: T *= (1 - a), C += T_before * c, in double,
/// stopping at T = 0 (nothing behind an opaque sample contributes: no 0 * Inf); it also keeps
/// the first sample with non-zero alpha, for the pixel's finish (write_front).
template <int NC> struct FrontToBack {
    double t = 1.0;
    double c[NC > 0 ? NC : 1] = {};
    uint32_t found = UINT_MAX;
    bool done = false;

    template <class Colour>
    __device__ __forceinline__ void add(uint32_t idx, float a, Colour colour)
    {
        if (found == UINT_MAX && a > 0.0f)
            found = idx;
#pragma unroll
        for (int k = 0; k < NC; ++k)
            c[k] += t * double(colour(k));
        t *= 1.0 - double(a);
        done = t == 0.0;
    }

    /// The pass's outputs of pixel p, front Z and front ids, and the outputs of an empty or
    /// all-zero-alpha pixel (which flattens as empty).
    __device__ __forceinline__ void store(const BandView& b, const PassView& pass,
                                          const FinishView& fv, uint32_t p)
    {
        write_front(b, fv, p, found);
        if (found == UINT_MAX) {
            t = 1.0;
#pragma unroll
            for (int k = 0; k < NC; ++k)
                c[k] = 0.0;
        }
        if (pass.alpha_out)
            pass.alpha_out[p] = float(1.0 - t);
#pragma unroll
        for (int k = 0; k < NC; ++k)
            pass.col_out[k][p] = float(c[k]);
    }
};

/// Pixels of up to kShallowMax samples are taken; unsorted ones are composited in depth order by
/// selection (each step scans the pixel for the next depth: n^2 reads, mostly from L1).
constexpr uint32_t kShallowMax = 32;
constexpr int kShallowThreads = 256;

/// Composites unsorted pixel [s, e) in depth order, each step taking the nearest depth beyond
/// the last one; false for two samples at one depth (the general path's). All steps run, also
/// behind an opaque sample, so that every tie is seen.
template <int NC, bool COMPOSITE>
__device__ bool composite_by_selection(const BandView& b, const PassView& pass, uint32_t s,
                                       uint32_t e, FrontToBack<NC>& sum)
{
    float last = 0.0f;
    for (uint32_t step = s; step < e; ++step) {
        float best = 0.0f;
        uint32_t at = e;
        bool twice = false;
        for (uint32_t i = s; i < e; ++i) {
            const float z = b.z[i];
            if (step != s && !(z > last))
                continue;
            if (at == e || z < best) {
                best = z;
                at = i;
                twice = false;
            } else if (z == best) {
                twice = true;
            }
        }
        if (twice)
            return false;
        if (COMPOSITE && !sum.done)
            sum.add(at, pass.alpha[at], [&](int k) { return pass.col[k][at]; });
        last = best;
    }
    return true;
}

/// Unsorted pixels of up to kRankedMax samples are ranked in registers, longer ones by selection.
constexpr uint32_t kRankedMax = 4;

/// Adds the n samples of the pixel from s in the order of their ranks (8 bits each in ranks).
template <int NC>
__device__ __forceinline__ void composite_in_rank_order(const PassView& pass, uint32_t s,
                                                        uint32_t n, uint32_t ranks,
                                                        FrontToBack<NC>& sum)
{
#pragma unroll
    for (uint32_t r = 0; r < kRankedMax; ++r) {
        uint32_t at = s;
#pragma unroll
        for (uint32_t i = 0; i < kRankedMax; ++i)
            at = ((ranks >> (8 * i)) & 255u) == r ? s + i : at;
        if (r < n && !sum.done)
            sum.add(at, pass.alpha[at], [&](int k) { return pass.col[k][at]; });
    }
}

/// Composites unsorted pixel [s, e) of at most kRankedMax samples in depth order: its depths
/// held in registers, each sample's rank (depths below it) says when it comes; false for two
/// samples at one depth.
template <int NC, bool COMPOSITE>
__device__ __forceinline__ bool composite_ranked(const BandView& b, const PassView& pass,
                                                 uint32_t s, uint32_t e, FrontToBack<NC>& sum)
{
    const uint32_t n = e - s;
    float z[kRankedMax];
#pragma unroll
    for (uint32_t j = 0; j < kRankedMax; ++j)
        z[j] = j < n ? b.z[s + j] : 0.0f;
    uint32_t ranks = 0; // 8 bits per sample
#pragma unroll
    for (uint32_t i = 0; i < kRankedMax; ++i) {
        uint32_t below = i < n ? 0u : 255u; // none of the pixel's ranks
#pragma unroll
        for (uint32_t j = 0; j < kRankedMax; ++j) {
            if (i < n && j < n && i != j) {
                if (z[j] == z[i])
                    return false;
                below += z[j] < z[i];
            }
        }
        ranks |= below << (8 * i);
    }
    if (COMPOSITE)
        composite_in_rank_order(pass, s, n, ranks, sum);
    return true;
}

/// Whether the one pass finishes pixel [s, e), and if so (COMPOSITE) its composite in sum: at
/// most kShallowMax point samples (ZBack not beyond Z) at distinct depths, none NaN; anything
/// else is left to the usual passes. The decision depends on depths alone, so the mark pass
/// (COMPOSITE false) reads nothing else. Like the PPC kernel, a thread walks its pixel front to
/// back, compositing until it is opaque and reading every depth (to check the order); a pixel
/// found out of order starts again in depth order. A sample's alpha and colours are loaded with
/// its depth, before the depth says whether they are used: one memory latency per sample where
/// loads that waited for the depth took two (the band's shallow pixels take few samples each,
/// so a thread has little else to wait on).
template <int NC, bool COMPOSITE>
__device__ __forceinline__ bool composite_shallow(const BandView& b, const PassView& pass,
                                                  uint32_t s, uint32_t e, FrontToBack<NC>& sum,
                                                  bool& was_unsorted)
{
    if (e - s > kShallowMax)
        return false;
    bool in_order = true;
    float last = 0.0f;
    for (uint32_t i = s; i < e; ++i) {
        const float z = b.z[i];
        const float zback = b.zback ? b.zback[i] : z;
        float alpha = 0.0f;
        float colour[NC > 0 ? NC : 1] = {};
        if (COMPOSITE) {
            alpha = pass.alpha[i];
#pragma unroll
            for (int k = 0; k < NC; ++k)
                colour[k] = pass.col[k][i];
        }
        if (!(zback <= z))
            return false; // a volume, or NaN
        in_order = in_order && (i == s || z > last);
        last = z;
        if (COMPOSITE && in_order && !sum.done)
            sum.add(i, alpha, [&](int k) { return colour[k]; });
    }
    if (in_order)
        return true;
    was_unsorted = true;
    sum = FrontToBack<NC>{};
    return e - s <= kRankedMax ? composite_ranked<NC, COMPOSITE>(b, pass, s, e, sum)
                               : composite_by_selection<NC, COMPOSITE>(b, pass, s, e, sum);
}

/// The one pass over a shallow band under the default options, with one compositing pass (the
/// fused PPC's conditions), grid-stride over the pixels. Every pixel it can finish gets its
/// outputs; the band's statistics get every pixel's count and the finished ones. It writes no
/// flags: most bands are finished whole, and nothing reads them then.
///
/// MARK, the second pass, run only when the first left pixels: the same decisions again, writing
/// kDone into the flags of the finished pixels and the class bits and statistics
/// stats_kernel<true> gives the others (sort classes among them), for the passes that follow. No
/// outputs.
template <int NC, bool MARK>
__global__ void __launch_bounds__(kShallowThreads)
    shallow_kernel(BandView b, PassView pass, FinishView fv, DevStats* st, BinLists lists)
{
    Tally tally;
    const uint32_t stride = gridDim.x * blockDim.x;
    // The next pixel's offsets are loaded before this one is composited: their latency overlaps
    // the samples' instead of adding to it.
    uint32_t p = global_thread();
    uint32_t next_s = p < uint32_t(b.npix) ? b.off[p] : 0u;
    uint32_t next_e = p < uint32_t(b.npix) ? b.off[p + 1] : 0u;
    for (; p < uint32_t(b.npix); p += stride) {
        const uint32_t s = next_s, e = next_e;
        if (p + stride < uint32_t(b.npix)) {
            next_s = b.off[p + stride];
            next_e = b.off[p + stride + 1];
        }
        tally.pixel(e - s);
        FrontToBack<NC> sum;
        bool was_unsorted = false;
        const bool finished = composite_shallow<NC, !MARK>(b, pass, s, e, sum, was_unsorted);
        if (finished)
            tally.done(e - s, was_unsorted);
        if (!MARK) {
            if (finished)
                sum.store(b, pass, fv, p);
        } else if (finished) {
            b.flags[p] = kDone;
        } else {
            const uint32_t f = stored_order_flags(pixel_bits(b, s, e));
            b.flags[p] = f;
            tally.classified(st, lists, p, e - s, f, 0);
        }
    }
    tally.flush<kShallowThreads>(st);
}

} // namespace detail
} // namespace cuda
FPC_NAMESPACE_END
