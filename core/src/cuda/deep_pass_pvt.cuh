// The one pass over deep chunks: a warp per pixel checks the pixel's order while it composites it,
// in one read, and finishes it; the pixels it leaves (out of order, volumes, coincident depths,
// too long) it classifies itself, so that the usual passes take them from there. It stands in
// for the statistics pass, the tile map, classify_kernel and the PPC pass of a sorted chunk that
// the policy would give a warp per pixel (GpuSchedulePolicy::deep_pass). Included by
// flatten_cuda.cu.
#pragma once

#include "cuda/band_pvt.cuh"
#include "cuda/composite_pvt.cuh"
#include "cuda/shallow_pvt.cuh"

#include <climits>
#include <cstdint>

FPC_NAMESPACE_BEGIN
namespace cuda {
namespace detail {

constexpr int kDeepPassThreads = 256;

/// Whether pixel [s, e) holds point samples (ZBack not beyond Z) at strictly increasing depths,
/// none NaN, and if so its composite in sum, the same on every lane. The warp walks it
/// kWalkItems * 32 samples a step (fold_walk_step, the PPC walk's arithmetic), loading each
/// sample's alpha and colours with its depth; past opacity it reads the depths only.
template <int NC>
__device__ __forceinline__ bool composite_deep(const BandView& b, const PassView& pass,
                                               uint32_t lane, uint32_t s, uint32_t e,
                                               FrontToBack<NC>& sum)
{
    constexpr int kC = NC > 0 ? NC : 1;
    float step_last = 0.0f; // the depth of the step before's last sample
    for (uint32_t i0 = s; i0 < e; i0 += kWalkItems * 32u) {
        const bool colours = sum.t != 0.0; // the same on every lane
        float z[kWalkItems], a[kWalkItems], col[kC][kWalkItems];
        uint32_t idx[kWalkItems];
        bool points = true;
#pragma unroll
        for (int j = 0; j < kWalkItems; ++j) {
            const uint32_t i = i0 + lane * kWalkItems + uint32_t(j);
            idx[j] = i < e ? i : UINT_MAX;
            const bool load = idx[j] != UINT_MAX;
            z[j] = load ? b.z[i] : 0.0f;
            if (load) // a volume, or NaN, is not taken
                points = points && (b.zback ? b.zback[i] : z[j]) <= z[j];
            a[j] = load && colours ? pass.alpha[i] : 0.0f;
#pragma unroll
            for (int k = 0; k < NC; ++k)
                col[k][j] = load && colours ? pass.col[k][i] : 0.0f;
        }
        // The lane before holds the samples just before this lane's when this lane has any.
        float before = __shfl_up_sync(0xffffffffu, z[kWalkItems - 1], 1);
        if (lane == 0)
            before = step_last;
        bool in_order = points;
#pragma unroll
        for (int j = 0; j < kWalkItems; ++j) {
            if (idx[j] == UINT_MAX)
                break;
            in_order = in_order && (idx[j] == s || before < z[j]); // NaN is never in order
            before = z[j];
        }
        if (!__all_sync(0xffffffffu, in_order))
            return false;
        // Read by the next step only, which follows a full one.
        step_last = __shfl_sync(0xffffffffu, z[kWalkItems - 1], 31);
        if (colours) {
            double rt, rc[kC];
            uint32_t first;
            fold_walk_step<NC, true>(lane, a, col, idx, sum.found == UINT_MAX, rt, rc, first);
            if (sum.found == UINT_MAX)
                sum.found = first;
            over_behind<NC>(sum.t, sum.c, rt, rc);
        }
    }
    return true;
}

/// The one pass over a deep chunk under the default options with one compositing pass (the
/// fused PPC's conditions): warps grid-stride over the pixels, one pixel each. A pixel of at most
/// max_len samples that composite_deep takes gets its outputs, front Z and ids (finish_kernel's
/// work) and kDone; any other gets the class bits and statistics stats_kernel<true> gives it,
/// its sort class among them. Every pixel's count goes into the chunk's statistics.
template <int NC>
__global__ void __launch_bounds__(kDeepPassThreads)
    deep_pass_kernel(BandView b, PassView pass, FinishView fv, DevStats* st, BinLists lists,
                     uint32_t max_len)
{
    Tally tally;
    const uint32_t lane = threadIdx.x & 31u;
    const uint32_t warps = gridDim.x * (blockDim.x / 32u);
    for (uint32_t p = global_thread() / 32u; p < uint32_t(b.npix); p += warps) {
        const uint32_t s = b.off[p], e = b.off[p + 1], n = e - s;
        FrontToBack<NC> sum;
        const bool finished = n <= max_len && composite_deep<NC>(b, pass, lane, s, e, sum);
        const uint32_t f = finished ? kDone : stored_order_flags(pixel_bits_by_warp(b, lane, s, e));
        if (lane != 0)
            continue;
        tally.pixel(n);
        b.flags[p] = f;
        if (finished) {
            tally.done(n, false);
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
