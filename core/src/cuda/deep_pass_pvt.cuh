// The one pass over deep chunks: a warp per pixel checks the pixel's order while it composites it,
// in one read, and finishes it. A pixel found out of order it sorts first when it fits: one step
// in registers, up to kDeepPassSortMax samples in shared memory and walked again. The pixels it
// leaves (out of order past that, volumes, coincident depths, too long) it classifies itself, so
// that the usual passes take them from there. It stands in for the statistics pass, the tile map,
// classify_kernel and the PPC pass of a chunk that the policy would give a warp per pixel
// (GpuSchedulePolicy::deep_pass). Included by flatten_cuda.cu.
#pragma once

#include "cuda/band_pvt.cuh"
#include "cuda/composite_pvt.cuh"
#include "cuda/flatten_cuda_pvt.h"
#include "cuda/shallow_pvt.cuh"

#include <climits>
#include <cstdint>

FPC_NAMESPACE_BEGIN
namespace cuda {
namespace detail {

constexpr int kDeepPassThreads = 256;
constexpr uint32_t kDeepPassStep = kWalkItems * 32u;
static_assert(kDeepPassStepSortMax == kDeepPassStep, "the deep pass sorts a step in registers");
static_assert((kDeepPassSortMax & (kDeepPassSortMax - 1)) == 0 && kDeepPassSortMax > kDeepPassStep,
              "the deep pass sorts pixels past one step in whole bitonic networks");

/// The shared memory of a deep_pass_kernel block that sorts pixels of up to kDeepPassSortMax.
constexpr size_t kDeepPassSortBytes = kDeepPassThreads / 32 * kDeepPassSortMax * sizeof(uint64_t);

/// (z, position) a is before b.
__device__ __forceinline__ bool depth_before(float za, uint32_t pa, float zb, uint32_t pb)
{
    return za < zb || (za == zb && pa < pb);
}

/// Phase kK of a bitonic network over a step's (depth, position) pairs, element
/// lane * kWalkItems + j in lane's register j: it merges each run of kK elements, ascending where
/// the element's bit kK is clear, descending where it is set; partners within a lane are swapped
/// in registers and across lanes by shuffles.
template <uint32_t kK>
__device__ __forceinline__ void bitonic_phase(uint32_t lane, float (&z)[kWalkItems],
                                              uint32_t (&pos)[kWalkItems])
{
#pragma unroll
    for (uint32_t d = kK >> 1; d > 0; d >>= 1) {
        if (d >= uint32_t(kWalkItems)) { // partner in lane ^ (d / kWalkItems), register j
#pragma unroll
            for (int j = 0; j < kWalkItems; ++j) {
                const uint32_t e = lane * kWalkItems + uint32_t(j);
                const float oz = __shfl_xor_sync(0xffffffffu, z[j], int(d / kWalkItems));
                const uint32_t op = __shfl_xor_sync(0xffffffffu, pos[j], int(d / kWalkItems));
                const bool lower = (e & d) == 0, ascending = (e & kK) == 0;
                if (depth_before(oz, op, z[j], pos[j]) == (lower == ascending)) {
                    z[j] = oz;
                    pos[j] = op;
                }
            }
        } else { // partner in register j ^ d of this lane
#pragma unroll
            for (int j = 0; j < kWalkItems; ++j) {
                const int jj = j | int(d);
                if (jj == j)
                    continue;
                const bool ascending = ((lane * kWalkItems + uint32_t(j)) & kK) == 0;
                if (depth_before(z[jj], pos[jj], z[j], pos[j]) == ascending) {
                    const float tz = z[j];
                    const uint32_t tp = pos[j];
                    z[j] = z[jj], pos[j] = pos[jj];
                    z[jj] = tz, pos[jj] = tp;
                }
            }
        }
    }
}

/// Sorts the step's first kSize elements by depth, stably, across the warp: the bitonic network's
/// phases 2 to kSize (bitonic_phase).
template <uint32_t kSize>
__device__ __forceinline__ void sort_step_network(uint32_t lane, float (&z)[kWalkItems],
                                                  uint32_t (&pos)[kWalkItems])
{
    if constexpr (kSize >= 2) {
        sort_step_network<kSize / 2>(lane, z, pos);
        bitonic_phase<kSize>(lane, z, pos);
    }
}

/// Sorts one step's first n samples by depth, stably, across the warp (sort_step_network).
/// Padding has depth +Inf and positions past the pixel's, so it ends up last, and the network
/// need only span a power of two at or above n: a pixel of at most 64 samples takes 21 of the
/// 28 stages that 128 take, 10 of their 15 through shuffles. A network of 32 as well made the
/// kernels spill more at 1, 2 and 4 colours (docs/PERFORMANCE.md, "Sixteenth run").
__device__ __forceinline__ void sort_step_by_depth(uint32_t lane, float (&z)[kWalkItems],
                                                   uint32_t (&pos)[kWalkItems], uint32_t n)
{
    static_assert(kWalkItems * 32u == 128u, "a step of 128 samples");
    if (n <= 64) // the same on every lane
        sort_step_network<64>(lane, z, pos);
    else
        sort_step_network<128>(lane, z, pos);
}

/// Whether the depths z of the warp's step, in order, rise strictly among its first n samples
/// (lane * kWalkItems + j); `before` is the depth in front of the step's first.
__device__ __forceinline__ bool rises_strictly(uint32_t lane, const float (&z)[kWalkItems],
                                               uint32_t n, float before, bool first_of_pixel)
{
    float prev = __shfl_up_sync(0xffffffffu, z[kWalkItems - 1], 1);
    if (lane == 0)
        prev = before;
    bool rising = true;
#pragma unroll
    for (int j = 0; j < kWalkItems; ++j) {
        const uint32_t e = lane * kWalkItems + uint32_t(j);
        if (e >= n)
            break;
        rising = rising && ((e == 0 && first_of_pixel) || prev < z[j]); // NaN never rises
        prev = z[j];
    }
    return __all_sync(0xffffffffu, rising);
}

/// Sorts pixel [s, s + n), n <= kDeepPassSortMax, by depth, stably, across the warp: a bitonic
/// network over the warp's keys in shared memory, (order_key(z), position) so that every key is
/// distinct, padded to a power of two (at least 32) with the largest key. Afterwards the low
/// half of keys[r] is the position in the pixel of its r-th sample in depth order.
__device__ __forceinline__ void sort_pixel_by_depth(const BandView& b, uint32_t lane, uint32_t s,
                                                    uint32_t n, uint64_t* keys)
{
    uint32_t size = 32;
    while (size < n)
        size <<= 1;
    __syncwarp(); // every lane is done reading the pixel before's order
    for (uint32_t r = lane; r < size; r += 32)
        keys[r] = r < n ? (uint64_t(order_key(b.z[s + r])) << 32) | r : ~uint64_t(0);
    __syncwarp();
    for (uint32_t k = 2; k <= size; k <<= 1) {
        for (uint32_t d = k >> 1; d > 0; d >>= 1) {
            for (uint32_t t = lane; t < size / 2; t += 32) { // pair t: lo, and lo + d
                const uint32_t lo = ((t & ~(d - 1)) << 1) | (t & (d - 1)), hi = lo | d;
                const uint64_t a = keys[lo], c = keys[hi];
                if ((a > c) == ((lo & k) == 0)) {
                    keys[lo] = c;
                    keys[hi] = a;
                }
            }
            __syncwarp();
        }
    }
}

/// The stored indices (UINT_MAX past the first n), alpha and colours of a step's samples at
/// positions pos in the pixel that begins at s: a step sorted in registers (sort_step_by_depth),
/// read in its new order.
template <int NC>
__device__ __forceinline__ void load_step_at(const PassView& pass, uint32_t s, uint32_t n,
                                             const uint32_t (&pos)[kWalkItems],
                                             uint32_t (&idx)[kWalkItems], float (&a)[kWalkItems],
                                             float (&col)[NC > 0 ? NC : 1][kWalkItems])
{
#pragma unroll
    for (int j = 0; j < kWalkItems; ++j) {
        idx[j] = pos[j] < n ? s + pos[j] : UINT_MAX;
        a[j] = idx[j] != UINT_MAX ? pass.alpha[idx[j]] : 0.0f;
#pragma unroll
        for (int k = 0; k < NC; ++k)
            col[k][j] = idx[j] != UINT_MAX ? pass.col[k][idx[j]] : 0.0f;
    }
}

/// One step of the warp's walk (fold_walk_step) behind sum, on every lane: its first sample of
/// non-zero alpha when sum has none yet.
template <int NC>
__device__ __forceinline__ void fold_step_into(uint32_t lane, const float (&a)[kWalkItems],
                                               const float (&col)[NC > 0 ? NC : 1][kWalkItems],
                                               const uint32_t (&idx)[kWalkItems],
                                               FrontToBack<NC>& sum)
{
    constexpr int kC = NC > 0 ? NC : 1;
    double rt, rc[kC];
    uint32_t first;
    fold_walk_step<NC, true>(lane, a, col, idx, sum.found == UINT_MAX, rt, rc, first);
    if (sum.found == UINT_MAX)
        sum.found = first;
    over_behind<NC>(sum.t, sum.c, rt, rc);
}

/// How a warp's walk of a pixel ended.
enum class DeepWalk { Composited, NotPoints, OutOfOrder, Tied };

/// The warp walks pixel [s, e) kDeepPassStep samples a step, in stored order or (kSorted) in the
/// order of sort_pixel_by_depth's keys, and composites it in sum, the same on every lane
/// (fold_walk_step, the PPC walk's arithmetic), while it checks that the samples are points
/// (ZBack not beyond Z; a NaN depth is not) at strictly rising depths. It loads each sample's
/// alpha and colours with its depth; past opacity it reads the depths only. A pixel of one step
/// found out of order in stored order is sorted by depth in registers (sort_step_by_depth;
/// was_unsorted says so) and its samples read again in that order, from the cache lines just
/// read (unless !kSortsStep: a part of a pixel); a longer one is OutOfOrder. Depths that do not
/// rise once sorted are Tied.
template <int NC, bool kSorted, bool kSortsStep = true>
__device__ __forceinline__ DeepWalk walk_deep(const BandView& b, const PassView& pass,
                                              uint32_t lane, uint32_t s, uint32_t e,
                                              const uint64_t* sorted, FrontToBack<NC>& sum,
                                              bool& was_unsorted)
{
    constexpr int kC = NC > 0 ? NC : 1;
    float step_last = 0.0f; // the depth of the step before's last sample
    for (uint32_t i0 = s; i0 < e; i0 += kDeepPassStep) {
        const bool colours = sum.t != 0.0; // the same on every lane
        const uint32_t n = min(e - i0, kDeepPassStep);
        float z[kWalkItems], a[kWalkItems], col[kC][kWalkItems];
        uint32_t idx[kWalkItems];
        bool points = true;
#pragma unroll
        for (int j = 0; j < kWalkItems; ++j) {
            const uint32_t i = i0 + lane * kWalkItems + uint32_t(j); // the place in the walk
            if constexpr (kSorted)
                idx[j] = i < e ? s + uint32_t(sorted[i - s]) : UINT_MAX;
            else
                idx[j] = i < e ? i : UINT_MAX;
            const bool load = idx[j] != UINT_MAX;
            const uint32_t at = kSorted ? idx[j] : i; // the sample's
            z[j] = load ? b.z[at] : INFINITY;
            if (load) // a volume, or NaN, is not taken
                points = points && (b.zback ? b.zback[at] : z[j]) <= z[j];
            a[j] = load && colours ? pass.alpha[at] : 0.0f;
#pragma unroll
            for (int k = 0; k < NC; ++k)
                col[k][j] = load && colours ? pass.col[k][at] : 0.0f;
        }
        if (!__all_sync(0xffffffffu, points))
            return DeepWalk::NotPoints;
        if (!rises_strictly(lane, z, n, step_last, i0 == s)) {
            if constexpr (kSorted) {
                return DeepWalk::Tied;
            } else if constexpr (!kSortsStep) {
                return DeepWalk::OutOfOrder;
            } else {
                if (e - s > kDeepPassStep)
                    return DeepWalk::OutOfOrder;
                uint32_t pos[kWalkItems];
#pragma unroll
                for (int j = 0; j < kWalkItems; ++j)
                    pos[j] = lane * kWalkItems + uint32_t(j);
                sort_step_by_depth(lane, z, pos, n);
                if (!rises_strictly(lane, z, n, 0.0f, true))
                    return DeepWalk::Tied;
                was_unsorted = true;
                load_step_at<NC>(pass, s, n, pos, idx, a, col);
            }
        }
        // Read by the next step only, which follows a full one.
        step_last = __shfl_sync(0xffffffffu, z[kWalkItems - 1], 31);
        if (colours)
            fold_step_into<NC>(lane, a, col, idx, sum);
    }
    return DeepWalk::Composited;
}

/// Whether pixel [s, e) holds point samples at distinct depths, none NaN, either in order or,
/// out of order, of one step or (kSortLong) of at most kDeepPassSortMax samples, and if so its
/// composite in sum (was_unsorted: it was sorted here). A pixel past one step found out of order
/// is sorted in the warp's keys and walked again in that order.
template <int NC, bool kSortLong>
__device__ __forceinline__ bool
composite_deep(const BandView& b, const PassView& pass, uint32_t lane, uint32_t s, uint32_t e,
               uint64_t* keys, FrontToBack<NC>& sum, bool& was_unsorted)
{
    DeepWalk walk = walk_deep<NC, false>(b, pass, lane, s, e, nullptr, sum, was_unsorted);
    if constexpr (kSortLong) {
        if (walk == DeepWalk::OutOfOrder && e - s <= kDeepPassSortMax) {
            sort_pixel_by_depth(b, lane, s, e - s, keys);
            sum = FrontToBack<NC>();
            was_unsorted = true;
            walk = walk_deep<NC, true>(b, pass, lane, s, e, keys, sum, was_unsorted);
        }
    }
    return walk == DeepWalk::Composited;
}

/// Lists pixel p of samples [s, e), past the deep pass's length bound (list_long_pixel): for
/// deep_long_kernel to walk when its first step is in order, else unwalked. Returns the end of the
/// samples that classify it: 0 when listed to walk (deep_long_kernel counts it), the end of the
/// first step when listed unwalked, e when the list is full; the same on every lane. One warp
/// walking such a pixel alone cost Auto most of a 1M run (one pixel of 20,000 samples: 0.37 of
/// FPC; a block of 8 warps, 0.8).
__device__ __forceinline__ uint32_t list_long(const BandView& b, DevStats* st,
                                              const BinLists& lists, uint32_t lane, uint32_t p,
                                              uint32_t s, uint32_t e)
{
    const uint32_t step_end = min(s + kDeepPassStep, e);
    const bool walk = (part_bits_by_warp(b, lane, s, step_end, e) & kUnsorted) == 0;
    const bool listed = lane == 0 && list_long_pixel(st, lists.deep_long, p, e - s, walk);
    return __shfl_sync(0xffffffffu, int(listed), 0) == 0 ? e : walk ? 0u : step_end;
}

/// The one pass over a deep chunk under the default options with one compositing pass (the
/// fused PPC's conditions): warps grid-stride over the pixels, one pixel each. A pixel of at most
/// max_len samples that composite_deep takes gets its outputs, front Z and ids (finish_kernel's
/// work) and kDone; a longer one is listed (list_long): for deep_long_kernel when in order in
/// its first step, else unwalked, with the class bits of that step, for the band sorts (unsorted
/// input would cost a launch of deep_long_kernel and a wait on the host to find the same); any
/// other gets the class bits and statistics stats_kernel<true> gives it, its sort class among
/// them. Every pixel's count but the ones listed for deep_long_kernel goes into the chunk's
/// statistics.
///
/// kSortLong (GpuSchedulePolicy::deep_sort_max_mean) gives each warp kDeepPassSortMax keys of
/// the block's shared memory (kDeepPassSortBytes) to sort pixels past one step in. It is a
/// separate kernel because the second walk costs the first registers: at 3 colours the kernel
/// without it spills nothing, with it 8 bytes (at 4 colours 32 and 76), and on 64M sorted chunks
/// of mean 1024 (pixels too long for it) it ran 5 % slower (H100: 123.3 G/s against 130.4).
///
/// Four blocks a multiprocessor: left to itself the kernel takes up to 78 registers and 3
/// blocks, which cost 64M sorted chunks 10 % (H100, mean 1024: 116.8 G/s against 130.8, with the
/// sort in registers); held to 64 they keep it.
template <int NC, bool kSortLong>
__global__ void __launch_bounds__(kDeepPassThreads, 4)
    deep_pass_kernel(BandView b, PassView pass, FinishView fv, DevStats* st, BinLists lists,
                     uint32_t max_len)
{
    extern __shared__ uint64_t s_keys[]; // kDeepPassSortBytes with kSortLong, else none
    uint64_t* keys = s_keys + threadIdx.x / 32u * kDeepPassSortMax;
    Tally tally;
    const uint32_t lane = threadIdx.x & 31u;
    const uint32_t warps = gridDim.x * (blockDim.x / 32u);
    for (uint32_t p = global_thread() / 32u; p < uint32_t(b.npix); p += warps) {
        const uint32_t s = b.off[p], e = b.off[p + 1], n = e - s;
        const uint32_t classify_end = n > max_len ? list_long(b, st, lists, lane, p, s, e) : e;
        if (classify_end == 0)
            continue; // deep_long_kernel counts it
        FrontToBack<NC> sum;
        bool was_unsorted = false;
        const bool finished = n <= max_len && composite_deep<NC, kSortLong>(
                                                  b, pass, lane, s, e, keys, sum, was_unsorted);
        const uint32_t f =
            finished ? kDone : stored_order_flags(part_bits_by_warp(b, lane, s, classify_end, e));
        if (lane != 0)
            continue;
        tally.pixel(n);
        b.flags[p] = f;
        if (finished) {
            tally.done(n, was_unsorted);
            sum.store(b, pass, fv, p);
        } else {
            tally.classified(st, lists, p, n, f, 0);
        }
    }
    tally.flush<kDeepPassThreads>(st);
}

} // namespace detail
} // namespace cuda
FPC_NAMESPACE_END
