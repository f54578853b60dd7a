// The pixels the deep one pass and its block form list past their length bound (DeepLongList):
// a block for every kDeepLongPart samples of each, so that one pixel of 20,000 samples is read by
// 20 multiprocessors. A block of 8 warps walking it alone was bound by one multiprocessor's
// loads (H100: 21 us with 32 warps, 35 us with 8, where the rest of the 1M chunk took 24 us).
// Each block composites its part as the block form composites a pixel and leaves the part's
// transmittance and colours; the one that finishes last joins them front to back and finishes
// or classifies the pixel. Included by flatten_cuda.cu.
#pragma once

#include "cuda/deep_block_pvt.cuh"

FPC_NAMESPACE_BEGIN
namespace cuda {
namespace detail {

static_assert(kDeepLongPart == kDeepBlockWarps * kDeepPassStep,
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

/// Where block `part` of the listed pixels' parts (DeepLongList::owner) lies: its pixel p of
/// samples [s, e) in `parts` parts, the part's samples [bs, be) and warp's [ps, pe) of them, one
/// step.
struct LongPart {
    uint32_t place, first, p, s, e, parts, bs, be, ps, pe;

    __device__ __forceinline__ LongPart(const BandView& b, const DeepLongList& l, uint32_t part,
                                        uint32_t warp)
        : place(l.owner[part]), first(l.first[place]), p(l.pixel[place]), s(b.off[p]),
          e(b.off[p + 1]), parts((e - s + kDeepLongPart - 1) / kDeepLongPart),
          bs(s + (part - first) * kDeepLongPart), be(min(bs + kDeepLongPart, e)),
          ps(min(bs + warp * kDeepPassStep, be)), pe(min(ps + kDeepPassStep, be))
    {
    }
};

/// Thread 0: the warps' composites (s_t, s_c, s_found, front to back) joined into the part's,
/// written to the list with its state; whether the part is the last of its pixel to finish, the
/// pixel's parts counting to `of` (DeepLongList::joined counts the parts of both kernels).
template <int NC, uint32_t kWarps>
__device__ __forceinline__ bool publish_part(const DeepLongList& l, uint32_t part, uint32_t place,
                                             uint32_t of, const double (&s_t)[kWarps],
                                             const double (&s_c)[kWarps][NC > 0 ? NC : 1],
                                             const uint32_t (&s_found)[kWarps], uint32_t state)
{
    const FrontToBack<NC> all = join_shared_parts<NC, kWarps>(s_t, s_c, s_found);
    l.t[part] = all.t;
#pragma unroll
    for (int k = 0; k < NC; ++k)
        l.c[size_t(part) * kPassColours + k] = all.c[k];
    l.found[part] = all.found;
    l.state[part] = state;
    __threadfence(); // the part's results before its count
    return atomicAdd(&l.joined[place], 1u) == of - 1;
}

/// Block k of the listed pixels' parts composites part k of its pixel: warp w walks samples
/// w * kDeepPassStep on of it in stored order (walk_deep, no sort) and checks that its first
/// lies behind the sample before, in this part or the one before; thread 0 joins the warps front
/// to back into the part's transmittance and colours. A part that fails also gets the class
/// bits of its samples and of the sample before it (whose block may have found nothing wrong:
/// the order breaks across the edge). The last block of a pixel to finish joins the parts and
/// finishes the pixel, or classifies it by the parts' bits (DevStats::deep_long_left counts
/// those), and counts it in the chunk's statistics. The blocks of a pixel listed unwalked (all
/// its parts joined already) return at once.
template <int NC>
__global__ void __launch_bounds__(kDeepPassThreads)
    deep_long_kernel(BandView b, PassView pass, FinishView fv, DevStats* st, BinLists lists)
{
    constexpr int kC = NC > 0 ? NC : 1;
    __shared__ double s_t[kDeepBlockWarps], s_c[kDeepBlockWarps][kC];
    __shared__ uint32_t s_found[kDeepBlockWarps], s_bits[kDeepBlockWarps];
    __shared__ bool s_last;
    const DeepLongList& l = lists.deep_long;
    const uint32_t lane = threadIdx.x & 31u, warp = threadIdx.x / 32u;
    const LongPart lp(b, l, blockIdx.x, warp);
    // A walked pixel's count reaches its parts only with its last block's, after this read.
    if (l.joined[lp.place] == lp.parts)
        return;
    FrontToBack<NC> sum;
    const bool ok = lp.ps == lp.pe || walk_part<NC>(b, pass, lane, lp.s, lp.ps, lp.pe, sum);
    share_part<NC, kDeepBlockWarps>(lane, warp, sum, s_t, s_c, s_found);
    const bool clean = __syncthreads_and(ok);
    if (!clean) {
        const uint32_t from = warp == 0 && lp.bs > lp.s ? lp.bs - 1 : lp.ps;
        const uint32_t bits = part_bits_by_warp(b, lane, from, lp.pe, lp.e);
        if (lane == 0)
            s_bits[warp] = bits;
        __syncthreads();
    }
    if (threadIdx.x == 0) {
        uint32_t bits = 0;
        for (uint32_t w = 0; w < kDeepBlockWarps && !clean; ++w)
            bits |= s_bits[w];
        s_last = publish_part<NC, kDeepBlockWarps>(l, blockIdx.x, lp.place, lp.parts, s_t, s_c,
                                                   s_found, clean ? 0u : kPartLeft | bits);
    }
    __syncthreads();
    if (!s_last)
        return;
    __threadfence(); // the other parts' results after their counts
    Tally tally;
    if (warp == 0) {
        FrontToBack<NC> all;
        const uint32_t state = join_long_parts<NC>(l, lane, lp.first, lp.first + lp.parts, all);
        if (lane == 0) {
            const uint32_t n = lp.e - lp.s;
            tally.pixel(n);
            if (state == 0) {
                b.flags[lp.p] = kDone;
                tally.done(n, false);
                all.store(b, pass, fv, lp.p);
            } else {
                const uint32_t f = stored_order_flags(state & ~kPartLeft);
                b.flags[lp.p] = f;
                tally.classified(st, lists, lp.p, n, f, 0);
                atomicAdd(&st->deep_long_left, 1ull);
            }
        }
    }
    tally.flush<kDeepPassThreads>(st);
}

/// After the band sorts, the listed pixels deep_long_kernel left that are simple (sorted now, or
/// with a NaN depth) composited in parts as deep_long_kernel composites them, each warp's step
/// by PPC's warp walk (walk_pixel, through the band's order, no checks), and finished; the general
/// ones are the general path's. Under the policy's conditions these are all the chunk's pixels
/// left: one pixel of 20,000 samples would otherwise send the whole chunk to FPC.
template <int NC>
__global__ void __launch_bounds__(kDeepPassThreads)
    deep_long_sorted_kernel(BandView b, PassView pass, FinishView fv, BinLists lists)
{
    constexpr int kC = NC > 0 ? NC : 1;
    __shared__ double s_t[kDeepBlockWarps], s_c[kDeepBlockWarps][kC];
    __shared__ uint32_t s_found[kDeepBlockWarps];
    __shared__ bool s_last;
    const DeepLongList& l = lists.deep_long;
    const uint32_t lane = threadIdx.x & 31u, warp = threadIdx.x / 32u;
    const LongPart lp(b, l, blockIdx.x, warp);
    const uint32_t f = b.flags[lp.p];
    if (!is_simple_pending(f))
        return; // finished, or the general path's: the same for every block of the pixel
    FrontToBack<NC> sum;
    if (lp.ps < lp.pe)
        walk_pixel<NC, true, 32>(b, pass, lane, f, lp.ps, lp.pe, sum.t, sum.c, sum.found);
    share_part<NC, kDeepBlockWarps>(lane, warp, sum, s_t, s_c, s_found);
    __syncthreads();
    if (threadIdx.x == 0) // its parts were counted once already (deep_long_kernel, or listed)
        s_last = publish_part<NC, kDeepBlockWarps>(l, blockIdx.x, lp.place, 2 * lp.parts, s_t, s_c,
                                                   s_found, 0u);
    __syncthreads();
    if (!s_last)
        return;
    __threadfence();
    if (warp == 0) {
        FrontToBack<NC> all;
        join_long_parts<NC>(l, lane, lp.first, lp.first + lp.parts, all);
        if (lane == 0)
            all.store(b, pass, fv, lp.p);
    }
}

} // namespace detail
} // namespace cuda
FPC_NAMESPACE_END
