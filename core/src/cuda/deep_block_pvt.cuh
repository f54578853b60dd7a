// The deep one pass over chunks of few, very deep pixels (GpuSchedulePolicy::deep_block): a block
// per pixel, its warps walking one part each as the deep pass's warps walk a pixel, the parts'
// composites joined in depth order. A warp per pixel would leave the device mostly idle there
// (1M fragments of mean 4096 are 256 pixels) and FPC pays its passes over the chunk. Pixels it
// leaves (out of order, volumes, coincident depths, too long) it classifies as the deep pass
// does; it sorts none. Included by flatten_cuda.cu.
#pragma once

#include "cuda/deep_pass_pvt.cuh"

FPC_NAMESPACE_BEGIN
namespace cuda {
namespace detail {

constexpr uint32_t kDeepBlockWarps = kDeepPassThreads / 32;

/// Whether the warp composites samples [ps, pe) of a pixel that begins at s into sum as the deep
/// pass walks a pixel (stored order, no sort), and the first of them lies behind the sample
/// before it: a part of the pixel, whose parts are joined front to back.
template <int NC>
__device__ __forceinline__ bool walk_part(const BandView& b, const PassView& pass, uint32_t lane,
                                          uint32_t s, uint32_t ps, uint32_t pe,
                                          FrontToBack<NC>& sum)
{
    bool sorted_here = false;
    return walk_deep<NC, false, false>(b, pass, lane, ps, pe, nullptr, sum, sorted_here) ==
               DeepWalk::Composited &&
           (ps == s || b.z[ps - 1] < b.z[ps]); // NaN never rises
}

/// Warp w's composite of its part into the block's shared arrays (lane 0), for thread 0 to join.
template <int NC, uint32_t kWarps>
__device__ __forceinline__ void
share_part(uint32_t lane, uint32_t w, const FrontToBack<NC>& sum, double (&s_t)[kWarps],
           double (&s_c)[kWarps][NC > 0 ? NC : 1], uint32_t (&s_found)[kWarps])
{
    if (lane != 0)
        return;
    s_t[w] = sum.t;
#pragma unroll
    for (int k = 0; k < NC; ++k)
        s_c[w][k] = sum.c[k];
    s_found[w] = sum.found;
}

/// The warps' composites in the block's shared arrays (share_part), joined front to back, the
/// ones behind opacity skipped (their colours may be anything: 0 * Inf). Thread 0 calls it.
template <int NC, uint32_t kWarps>
__device__ __forceinline__ FrontToBack<NC>
join_shared_parts(const double (&s_t)[kWarps], const double (&s_c)[kWarps][NC > 0 ? NC : 1],
                  const uint32_t (&s_found)[kWarps])
{
    FrontToBack<NC> all;
    for (uint32_t w = 0; w < kWarps && all.t != 0.0; ++w) {
        if (all.found == UINT_MAX)
            all.found = s_found[w];
        over_behind<NC>(all.t, all.c, s_t[w], s_c[w]);
    }
    return all;
}

/// Blocks grid-stride over the pixels, one pixel each, under the deep pass's conditions. Warp w
/// walks part w of kDeepBlockWarps equal parts of the pixel (walk_deep in stored order, no sort)
/// and checks that the part's first sample lies behind the part before's last; thread 0 joins
/// the parts front to back (join_shared_parts) and finishes the pixel: in double, as the warp form,
/// but joined in another order, so its last bits may differ from a warp's serial fold. When a part
/// failed, each warp classifies its part instead and thread 0 the pixel. A pixel longer than
/// max_len is listed for deep_long_kernel, or classified when the list is full. Every pixel's count
/// but the listed ones' goes into the chunk's statistics.
template <int NC>
__global__ void __launch_bounds__(kDeepPassThreads)
    deep_block_kernel(BandView b, PassView pass, FinishView fv, DevStats* st, BinLists lists,
                      uint32_t max_len)
{
    constexpr int kC = NC > 0 ? NC : 1;
    __shared__ double s_t[kDeepBlockWarps], s_c[kDeepBlockWarps][kC];
    __shared__ uint32_t s_found[kDeepBlockWarps], s_bits[kDeepBlockWarps];
    Tally tally;
    const uint32_t lane = threadIdx.x & 31u, warp = threadIdx.x / 32u;
    for (uint32_t p = blockIdx.x; p < uint32_t(b.npix); p += gridDim.x) {
        const uint32_t s = b.off[p], e = b.off[p + 1], n = e - s;
        if (n > max_len &&
            __syncthreads_or(threadIdx.x == 0 && list_long_pixel(st, lists.deep_long, p, n, true)))
            continue; // deep_long_kernel counts it
        const uint32_t part = (n + kDeepBlockWarps - 1) / kDeepBlockWarps;
        const uint32_t ps = min(s + warp * part, e), pe = min(ps + part, e);
        FrontToBack<NC> sum;
        const bool ok = n <= max_len && (ps == pe || walk_part<NC>(b, pass, lane, s, ps, pe, sum));
        share_part<NC, kDeepBlockWarps>(lane, warp, sum, s_t, s_c, s_found);
        const bool finished = __syncthreads_and(ok);
        if (!finished) { // each warp classifies its part
            const uint32_t bits = part_bits_by_warp(b, lane, ps, pe, e);
            if (lane == 0)
                s_bits[warp] = bits;
            __syncthreads();
        }
        if (threadIdx.x == 0) {
            tally.pixel(n);
            if (finished) {
                FrontToBack<NC> all = join_shared_parts<NC, kDeepBlockWarps>(s_t, s_c, s_found);
                b.flags[p] = kDone;
                tally.done(n, false);
                all.store(b, pass, fv, p);
            } else {
                uint32_t bits = 0;
                for (uint32_t w = 0; w < kDeepBlockWarps; ++w)
                    bits |= s_bits[w];
                const uint32_t f = stored_order_flags(bits);
                b.flags[p] = f;
                tally.classified(st, lists, p, n, f, 0);
            }
        }
        __syncthreads(); // the parts' shared results are read before the next pixel's
    }
    tally.flush<kDeepPassThreads>(st);
}

} // namespace detail
} // namespace cuda
FPC_NAMESPACE_END
