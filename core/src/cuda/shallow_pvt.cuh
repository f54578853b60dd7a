// The one-pass flatten of shallow bands: each thread composites and finishes its pixels in one
// read of them (the unsorted ones, found on that walk, are read again when the warp sorts them
// together). The few it cannot take (volumes, coincident depths, long pixels) are left to the
// usual passes, after a second pass over the band (run only when there are such pixels) marks
// which pixels the first one finished and classifies the others. Included by flatten_cuda.cu.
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

/// Pixels of up to kShallowMax samples are taken.
constexpr uint32_t kShallowMax = 32;
constexpr int kShallowThreads = 256;
static_assert(kShallowThreads % 32 == 0, "the warps sort together: whole warps only");

/// What a thread's walk of its pixel in stored order found.
enum class Walk { Finished, Unsorted, Left };

/// Walks pixel [s, e) in stored order, front to back: Finished (and, COMPOSITE, its composite in
/// sum) when its depths rise, Unsorted when they do not, Left for anything the one pass leaves to
/// the usual passes (more than kShallowMax samples, a volume, a NaN depth). The decision depends
/// on depths alone, so the mark pass (COMPOSITE false) reads nothing else. Like the PPC kernel,
/// it composites until the pixel is opaque but reads every depth (to check the order). A
/// sample's alpha and colours are loaded with its depth, before the depth says whether they are
/// used: one memory latency per sample where loads that waited for the depth took two (the
/// band's shallow pixels take few samples each, so a thread has little else to wait on).
template <int NC, bool COMPOSITE>
__device__ __forceinline__ Walk walk_stored_order(const BandView& b, const PassView& pass,
                                                  uint32_t s, uint32_t e, FrontToBack<NC>& sum)
{
    if (e - s > kShallowMax)
        return Walk::Left;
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
            return Walk::Left; // a volume, or NaN
        in_order = in_order && (i == s || z > last);
        last = z;
        if (COMPOSITE && in_order && !sum.done)
            sum.add(i, alpha, [&](int k) { return colour[k]; });
    }
    return in_order ? Walk::Finished : Walk::Unsorted;
}

/// Samples the warp sorts together per round (pixels are not split between rounds).
constexpr uint32_t kWarpSortSlots = 128;
static_assert(kWarpSortSlots >= kShallowMax, "a round takes any pixel the one pass takes");

/// A warp's shared memory for sorting its unsorted pixels together: per slot a depth (then, in
/// depth order, an alpha), the sample index in depth order, and colours.
template <int NC> struct WarpSortSpace {
    float value[kWarpSortSlots];
    uint32_t at[kWarpSortSlots];
    float col[NC > 0 ? NC : 1][kWarpSortSlots];
    uint32_t tied; ///< lanes whose pixel holds two samples at one depth
};

__device__ __forceinline__ uint32_t warp_exclusive_sum(uint32_t v, uint32_t lane)
{
    uint32_t x = v;
#pragma unroll
    for (uint32_t d = 1; d < 32; d <<= 1) {
        const uint32_t y = __shfl_up_sync(0xffffffffu, x, d);
        if (lane >= d)
            x += y;
    }
    return x - v;
}

/// The lane whose pixel holds slot t of the round: the last lane whose first slot is at most
/// t (first rises with the lane; lanes outside the round own no slot before the round's end).
__device__ __forceinline__ uint32_t slot_owner(uint32_t first, uint32_t t)
{
    uint32_t owner = 0;
#pragma unroll
    for (uint32_t step = 16; step > 0; step >>= 1)
        if (__shfl_sync(0xffffffffu, first, owner + step) <= t)
            owner += step;
    return owner;
}

/// One round of the warp's sort: the pixels of the lanes taken, each lane's `count` samples
/// from s in slots [first, first + count) (count 0 for the lanes not taken). Each slot ranks its
/// depth among its pixel's (the sample-parallel count of rank_sort_kernel, from shared memory) and
/// places its sample index at its rank; a pixel with two samples at one depth sets its lane in
/// w.tied. COMPOSITE: then every slot loads the alpha and colours of the sample at its place
/// (coalesced where the pixels are), for the owners to composite from shared memory. Every lane of
/// the warp takes part.
template <int NC, bool COMPOSITE>
__device__ void sort_round(const BandView& b, const PassView& pass, WarpSortSpace<NC>& w,
                           uint32_t lane, uint32_t first, uint32_t count, uint32_t s,
                           uint32_t total)
{
    if (lane == 0)
        w.tied = 0;
    for (uint32_t base = 0; base < total; base += 32) {
        const uint32_t t = base + lane;
        const uint32_t owner = slot_owner(first, t);
        const uint32_t from = __shfl_sync(0xffffffffu, s - first, owner);
        if (t < total)
            w.value[t] = b.z[from + t];
    }
    __syncwarp();
    // Each slot's owner is found again (five shuffles) rather than held through the barrier for
    // up to four slots a lane: registers here count against the whole kernel's occupancy.
    for (uint32_t base = 0; base < total; base += 32) {
        const uint32_t t = base + lane;
        const uint32_t owner = slot_owner(first, t);
        const uint32_t from = __shfl_sync(0xffffffffu, s - first, owner);
        const uint32_t begin = __shfl_sync(0xffffffffu, first, owner);
        const uint32_t end = begin + __shfl_sync(0xffffffffu, count, owner);
        if (t < total) {
            const float z = w.value[t];
            uint32_t below = 0;
            bool tie = false;
            for (uint32_t j = begin; j < end; ++j) { // ties ranked apart: every slot placed
                const float other = w.value[j];
                below += other < z || (other == z && j < t);
                tie = tie || (other == z && j != t);
            }
            w.at[begin + below] = from + t;
            if (tie)
                atomicOr(&w.tied, 1u << owner);
        }
    }
    __syncwarp();
    if (COMPOSITE) {
        for (uint32_t t = lane; t < total; t += 32) {
            const uint32_t i = w.at[t];
            w.value[t] = pass.alpha[i];
#pragma unroll
            for (int k = 0; k < NC; ++k)
                w.col[k][t] = pass.col[k][i];
        }
        __syncwarp();
    }
}

/// The warp's unsorted pixels (the lanes where `mine`, pixel [s, s + n) each) sorted together,
/// sample-parallel, in rounds of at most kWarpSortSlots samples, where one thread's sort of its
/// own pixel left the warp's other lanes idle for n^2 steps. True when this lane's pixel is
/// finished (COMPOSITE: its composite in sum, a fresh one, front to back as the walk's); false for
/// two samples at one depth, the general path's, and for the lanes not `mine`. Every lane of the
/// warp calls it (the kernel's blocks are whole warps).
template <int NC, bool COMPOSITE>
__device__ bool sort_in_warp(const BandView& b, const PassView& pass, WarpSortSpace<NC>& w,
                             uint32_t lane, bool mine, uint32_t s, uint32_t n, FrontToBack<NC>& sum)
{
    bool finished = false;
    for (unsigned waiting = __ballot_sync(0xffffffffu, mine); waiting != 0;) {
        const bool waits = (waiting >> lane) & 1u;
        const uint32_t count = waits ? n : 0u;
        const uint32_t first = warp_exclusive_sum(count, lane);
        const bool taken = waits && first + count <= kWarpSortSlots;
        const uint32_t mine_now = taken ? count : 0u;
        const unsigned round = __ballot_sync(0xffffffffu, taken);
        waiting &= ~round;
        const uint32_t total = __shfl_sync(0xffffffffu, first + count, 31 - __clz(int(round)));
        sort_round<NC, COMPOSITE>(b, pass, w, lane, first, mine_now, s, total);
        if (taken && !((w.tied >> lane) & 1u)) {
            finished = true;
            if (COMPOSITE) {
                for (uint32_t t = first; t < first + count && !sum.done; ++t)
                    sum.add(w.at[t], w.value[t], [&](int k) { return w.col[k][t]; });
            }
        }
        __syncwarp();
    }
    return finished;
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
    __shared__ WarpSortSpace<NC> sort_space[kShallowThreads / 32];
    WarpSortSpace<NC>& space = sort_space[threadIdx.x / 32];
    Tally tally;
    const uint32_t npix = uint32_t(b.npix), stride = gridDim.x * blockDim.x;
    const uint32_t lane = threadIdx.x & 31u;
    // A warp's lanes run the loop together (its first pixel decides), so that they can sort
    // their unsorted pixels together; lanes past the band take an empty pixel and count nothing.
    // The next pixel's offsets are loaded before this one is composited: their latency overlaps
    // the samples' instead of adding to it.
    uint32_t p = global_thread();
    uint32_t next_s = p < npix ? b.off[p] : 0u;
    uint32_t next_e = p < npix ? b.off[p + 1] : 0u;
    for (; p - lane < npix; p += stride) {
        const bool live = p < npix;
        const uint32_t s = next_s, e = next_e;
        next_s = next_e = 0;
        if (p + stride < npix) {
            next_s = b.off[p + stride];
            next_e = b.off[p + stride + 1];
        }
        FrontToBack<NC> walked;
        const Walk walk = walk_stored_order<NC, !MARK>(b, pass, s, e, walked);
        // MARK: the class bits of the pixels left unread, a long one's read by the whole warp
        // (one thread's read of a pixel of 40,000 samples took most of a 1M chunk's time).
        const bool left = live && walk == Walk::Left;
        const uint32_t left_bits = MARK ? warp_pixel_bits(b, left ? s : 0u, left ? e : 0u) : 0u;
        // A pixel's outputs (or, MARK, its flags) and statistics, once it is decided.
        auto settle = [&](bool finished, bool was_unsorted, FrontToBack<NC>& sum) {
            if (finished)
                tally.done(e - s, was_unsorted);
            if (!MARK) {
                if (finished)
                    sum.store(b, pass, fv, p);
            } else if (finished) {
                b.flags[p] = kDone;
            } else {
                const uint32_t f = stored_order_flags(left ? left_bits : pixel_bits(b, s, e));
                b.flags[p] = f;
                tally.classified(st, lists, p, e - s, f, 0);
            }
        };
        // The pixels in order, and those left, are settled before the warp sorts the others, so
        // that their composites need no registers through the sort.
        if (live) {
            tally.pixel(e - s);
            if (walk != Walk::Unsorted)
                settle(walk == Walk::Finished, false, walked);
        }
        const bool unsorted = live && walk == Walk::Unsorted;
        if (__any_sync(0xffffffffu, unsorted)) {
            FrontToBack<NC> sorted;
            const bool finished =
                sort_in_warp<NC, !MARK>(b, pass, space, lane, unsorted, s, e - s, sorted);
            if (unsorted)
                settle(finished, true, sorted);
        }
    }
    tally.flush<kShallowThreads>(st);
}

} // namespace detail
} // namespace cuda
FPC_NAMESPACE_END
