// The pixels the deep one pass and its block form list past their length bound (DeepLongList):
// a block for every kDeepLongPart samples of each, so that one pixel of 20,000 samples is read by
// 20 multiprocessors. A block of 8 warps walking it alone was bound by one multiprocessor's
// loads (H100: 21 us with 32 warps, 35 us with 8, where the rest of the 1M chunk took 24 us).
// Each block composites its part as the block form composites a pixel and leaves the part's
// transmittance and colours; the one that finishes last joins them front to back and finishes
// or classifies the pixel. Included by flatten_cuda.cu.
#pragma once

#include "cuda/deep_pass_pvt.cuh"

FPC_NAMESPACE_BEGIN
namespace cuda {
namespace detail {

static_assert(kDeepLongPart == kDeepPassThreads / 32 * kDeepPassStep,
              "a listed pixel's part is one step of each of a block's warps");

/// Joins parts [from, to) of DeepLongList in order behind sum (lane 0's), 32 at a time: a part a
/// lane, folded across the warp with each lane's in front of the higher lanes'. Returns the or of
/// their states, on every lane.
template <int NC>
__device__ __forceinline__ uint32_t join_long_parts(const DeepLongList& l, uint32_t lane,
                                                    uint32_t from, uint32_t to,
                                                    FrontToBack<NC>& sum)
{
    constexpr int kC = NC > 0 ? NC : 1;
    uint32_t state = 0;
    for (uint32_t j0 = from; j0 < to; j0 += 32) {
        const uint32_t j = j0 + lane;
        double t = 1.0, c[kC] = {};
        uint32_t found = UINT_MAX, st = 0;
        if (j < to) { // written by other blocks: read past the (incoherent) L1
            t = __ldcg(&l.t[j]);
#pragma unroll
            for (int k = 0; k < NC; ++k)
                c[k] = __ldcg(&l.c[size_t(j) * kPassColours + k]);
            found = __ldcg(&l.found[j]);
            st = __ldcg(&l.state[j]);
        }
#pragma unroll
        for (uint32_t m = 1; m < 32u; m <<= 1) { // lane's parts in front of lane + m's
            const double ot = __shfl_down_sync(0xffffffffu, t, int(m));
            double oc[kC];
#pragma unroll
            for (int k = 0; k < kC; ++k)
                oc[k] = __shfl_down_sync(0xffffffffu, c[k], int(m));
            const uint32_t ofound = __shfl_down_sync(0xffffffffu, found, int(m));
            if (lane + m < 32u) {
                if (found == UINT_MAX)
                    found = ofound;
                over_behind<NC>(t, c, ot, oc);
            }
        }
        state |= __reduce_or_sync(0xffffffffu, st);
        if (lane == 0) {
            if (sum.found == UINT_MAX)
                sum.found = found;
            over_behind<NC>(sum.t, sum.c, t, c);
        }
    }
    return state;
}

/// Block k of the listed pixels' parts (DeepLongList::owner) composites part k of its pixel:
/// warp w walks samples w * kDeepPassStep on of it in stored order (walk_deep, no sort) and
/// checks that its first lies behind the sample before, in this part or the one before; thread 0
/// joins the warps front to back into the part's transmittance and colours. A part that fails
/// also gets the class bits of its samples and of the sample before it (whose block may have
/// found nothing wrong: the order breaks across the edge). The last block of a pixel to finish
/// joins the parts and finishes the pixel, or classifies it by the parts' bits, and counts it
/// in the chunk's statistics.
template <int NC>
__global__ void __launch_bounds__(kDeepPassThreads)
    deep_long_kernel(BandView b, PassView pass, FinishView fv, DevStats* st, BinLists lists)
{
    constexpr int kC = NC > 0 ? NC : 1;
    constexpr uint32_t kWarps = kDeepPassThreads / 32;
    __shared__ double s_t[kWarps], s_c[kWarps][kC];
    __shared__ uint32_t s_found[kWarps], s_bits[kWarps];
    __shared__ bool s_last;
    const DeepLongList& l = lists.deep_long;
    const uint32_t lane = threadIdx.x & 31u, warp = threadIdx.x / 32u, part = blockIdx.x;
    const uint32_t place = l.owner[part], first = l.first[place], p = l.pixel[place];
    const uint32_t s = b.off[p], e = b.off[p + 1], n = e - s;
    const uint32_t bs = s + (part - first) * kDeepLongPart, be = min(bs + kDeepLongPart, e);
    const uint32_t ps = min(bs + warp * kDeepPassStep, be), pe = min(ps + kDeepPassStep, be);
    FrontToBack<NC> sum;
    bool ok = true, sorted_here = false;
    if (ps < pe) {
        ok = walk_deep<NC, false, false>(b, pass, lane, ps, pe, nullptr, sum, sorted_here) ==
             DeepWalk::Composited;
        ok = ok && (ps == s || b.z[ps - 1] < b.z[ps]); // NaN never rises
    }
    if (lane == 0) {
        s_t[warp] = sum.t;
#pragma unroll
        for (int k = 0; k < NC; ++k)
            s_c[warp][k] = sum.c[k];
        s_found[warp] = sum.found;
    }
    const bool clean = __syncthreads_and(ok);
    if (!clean) {
        const uint32_t from = warp == 0 && bs > s ? bs - 1 : ps;
        const uint32_t bits = part_bits_by_warp(b, lane, from, pe, e);
        if (lane == 0)
            s_bits[warp] = bits;
        __syncthreads();
    }
    if (threadIdx.x == 0) {
        FrontToBack<NC> all;
        uint32_t bits = 0;
        for (uint32_t w = 0; w < kWarps; ++w) {
            if (all.found == UINT_MAX)
                all.found = s_found[w];
            over_behind<NC>(all.t, all.c, s_t[w], s_c[w]);
            bits |= clean ? 0u : s_bits[w];
        }
        l.t[part] = all.t;
#pragma unroll
        for (int k = 0; k < NC; ++k)
            l.c[size_t(part) * kPassColours + k] = all.c[k];
        l.found[part] = all.found;
        l.state[part] = clean ? 0u : kPartLeft | bits;
        __threadfence(); // the part's results before its count
        const uint32_t parts = (n + kDeepLongPart - 1) / kDeepLongPart;
        s_last = atomicAdd(&l.joined[place], 1u) == parts - 1;
    }
    __syncthreads();
    if (!s_last)
        return;
    __threadfence(); // the other parts' results after their counts
    Tally tally;
    if (warp == 0) {
        FrontToBack<NC> all;
        const uint32_t parts = (n + kDeepLongPart - 1) / kDeepLongPart;
        const uint32_t state = join_long_parts<NC>(l, lane, first, first + parts, all);
        if (lane == 0) {
            tally.pixel(n);
            if (state == 0) {
                b.flags[p] = kDone;
                tally.done(n, false);
                all.store(b, pass, fv, p);
            } else {
                const uint32_t f = stored_order_flags(state & ~kPartLeft);
                b.flags[p] = f;
                tally.classified(st, lists, p, n, f, 0);
            }
        }
    }
    tally.flush<kDeepPassThreads>(st);
}

} // namespace detail
} // namespace cuda
FPC_NAMESPACE_END
