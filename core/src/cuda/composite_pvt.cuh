// Kernels of the simple path (sorted point samples at distinct depths) and of classification,
// for the CUDA flatten (the per-pixel finish is finish_pvt.cuh). Included by flatten_cuda.cu.
#pragma once

#include "cuda/band_pvt.cuh"
#include "cuda/finish_pvt.cuh"

#include <cub/block/block_scan.cuh>

#include <climits>
#include <cmath>
#include <cstddef>

FPC_NAMESPACE_BEGIN
namespace cuda {
namespace detail {

/// Samples per block of the tiled (sample-parallel) kernels.
constexpr int kTileThreads = 256;
constexpr int kTileItems = 8;
static_assert(kTileThreads * kTileItems == int(kTile), "a block takes one tile of the tile map");

/// Per-tile partial composites of pixels cut by tile boundaries (fragment-parallel schedule).
struct FpcPartials {
    double* head_t = nullptr; ///< [tile]: pixel that began in an earlier tile
    double* tail_t = nullptr; ///< [tile]: pixel that begins here and continues
    double* head_c = nullptr; ///< [tile * kPassColours + c]
    double* tail_c = nullptr;
};

__device__ __forceinline__ uint32_t global_thread()
{
    return blockIdx.x * blockDim.x + threadIdx.x;
}

/// BandView::tile_first and tile_last, written by the pixels that hold those samples (find_pixel's
/// answers): one pass over the offsets, where each tiled kernel's block would otherwise search
/// the whole band twice, a chain of ~log2(npix) dependent loads before its first useful one.
__global__ void tile_map_kernel(BandView b)
{
    const uint32_t p = global_thread();
    if (p >= uint32_t(b.npix))
        return;
    const uint32_t s = b.off[p], e = b.off[p + 1];
    if (s == e)
        return;
    for (uint32_t t = (s + kTile - 1) / kTile; t * kTile < e; ++t)
        b.tile_first[t] = int(p);
    // Tile t ends at min(nsamp, (t + 1) * kTile) - 1; the tiles ending in [s, e) are p's.
    const uint32_t last_tile = (b.nsamp - 1) / kTile;
    for (uint32_t t = s / kTile; t <= last_tile && min(b.nsamp, (t + 1) * kTile) - 1 < e; ++t)
        b.tile_last[t] = int(p);
}

/// Pixels of the block's tile: the ones that hold its first and last samples.
__device__ __forceinline__ void tile_pixels(const BandView& b, int* pf, int* pl)
{
    *pf = b.tile_first[blockIdx.x];
    *pl = b.tile_last[blockIdx.x];
}

/// Pixel holding sample i, knowing that pixel p holds a sample before i and pl one at or after.
__device__ __forceinline__ int next_pixel(const uint32_t* off, int p, int pl, uint32_t i)
{
    if (off[p + 1] > i)
        return p;
    if (off[p + 2] > i)
        return p + 1;
    return find_pixel(off, p + 1, pl, i);
}

__global__ void offsets_kernel(const uint64_t* src, uint32_t* dst, int count)
{
    const uint32_t i = global_thread();
    if (i < uint32_t(count))
        dst[i] = uint32_t(src[i] - src[0]);
}

__device__ __forceinline__ void mark(const BandView& b, int p, uint32_t bits)
{
    if (bits && (b.flags[p] & bits) != bits)
        atomicOr(&b.flags[p], bits);
}

/// The class bits sample i of a pixel ending at pend sets, from it and the next sample. mode 0:
/// stored order; kUnsorted, kVolume and kTie. mode 1: after sorting; kVolume, and kTie in sorted
/// order (the deep pass leaves long pixels found out of order in their first step with the
/// volume bits of that step alone).
__device__ __forceinline__ uint32_t sample_bits(const BandView& b, uint32_t i, uint32_t pend,
                                                int mode)
{
    const uint32_t idx = mode == 1 ? b.order[i] : i;
    const float z = b.z[idx];
    const float zb = zback_of(b, idx, z);
    uint32_t bits = zb > z ? kVolume : 0u;
    if (i + 1 < pend) {
        const uint32_t next = mode == 1 ? b.order[i + 1] : i + 1;
        const float z2 = b.z[next];
        if (z == z2) {
            bits |= kTie;
            if (mode == 0 && zb > zback_of(b, next, z2))
                bits |= kUnsorted;
        } else if (mode == 0 && z > z2) {
            bits |= kUnsorted;
        }
    }
    return bits;
}

/// sample_bits over tiles of samples, or'ed into the pixels' flags (kTie of unsorted pixels is
/// cleared by stats_kernel). mode 1 visits kUnsorted pixels only.
__global__ void __launch_bounds__(kTileThreads) classify_kernel(BandView b, int mode)
{
    const uint32_t s0 = blockIdx.x * kTile;
    const uint32_t s1 = min(b.nsamp, s0 + kTile);
    int pf, pl;
    tile_pixels(b, &pf, &pl);
    const uint32_t i0 = s0 + threadIdx.x * kTileItems;
    if (i0 >= s1)
        return;
    int p = find_pixel(b.off, pf, pl, i0);
    uint32_t pend = b.off[p + 1];
    uint32_t flags = b.flags[p];
    uint32_t bits = 0;
    for (int k = 0; k < kTileItems; ++k) {
        const uint32_t i = i0 + k;
        if (i >= s1)
            break;
        if (i >= pend) {
            mark(b, p, bits);
            bits = 0;
            p = next_pixel(b.off, p, pl, i);
            pend = b.off[p + 1];
            flags = b.flags[p];
        }
        if (mode == 0 || (flags & kUnsorted))
            bits |= sample_bits(b, i, pend, mode);
    }
    mark(b, p, bits);
}

/// The pixels past the deep one pass's length bound (or its block form's) that it leaves to
/// deep_long_kernel, which composites each kDeepLongPart samples of them in a block of its own
/// and joins the parts in the block that finishes last. Parts are numbered in the order the
/// pixels were listed; `owner` maps a part back to its pixel's place in the list.
struct DeepLongList {
    uint32_t* pixel = nullptr;  ///< [kDeepLongMax] the listed pixels
    uint32_t* first = nullptr;  ///< [kDeepLongMax] each one's first part
    uint32_t* joined = nullptr; ///< [kDeepLongMax] its parts composited so far (all, unwalked)
    uint32_t* owner = nullptr;  ///< [deep_long_parts_max] each part's place in the list
    double* t = nullptr;        ///< [parts] each part's transmittance,
    double* c = nullptr;        ///< [parts * kPassColours] colours,
    uint32_t* found = nullptr;  ///< [parts] first sample of non-zero alpha (FrontToBack::found)
    uint32_t* state = nullptr;  ///< [parts] 0, or kPartLeft | the class bits of its samples
};

/// A part's state: it did not composite as the deep pass would (out of order, volumes, ties).
constexpr uint32_t kPartLeft = 1u << 31;

struct BinLists {
    uint32_t* list[kSortBins] = {};
    DeepLongList deep_long;
};

/// Lists pixel p of n samples, past the deep pass's length bound, with its parts; false when the
/// list is full. One thread calls it. With `walk`, deep_long_kernel walks the pixel; without
/// (found out of order in its first step, its caller classifies it), the pixel is listed as one
/// that deep_long_kernel left, all its parts joined, for deep_long_sorted_kernel after the band
/// sorts: deep_long_kernel would only find it out of order, behind a wait on the host.
__device__ __forceinline__ bool list_long_pixel(DevStats* st, const DeepLongList& l, uint32_t p,
                                                uint32_t n, bool walk)
{
    const unsigned long long place = atomicAdd(&st->deep_long, 1ull);
    if (place >= kDeepLongMax)
        return false;
    const uint32_t parts = (n + kDeepLongPart - 1) / kDeepLongPart;
    const uint32_t first = uint32_t(atomicAdd(&st->deep_long_parts, (unsigned long long)parts));
    l.pixel[place] = p;
    l.first[place] = first;
    l.joined[place] = walk ? 0 : parts;
    for (uint32_t k = 0; k < parts; ++k)
        l.owner[first + k] = uint32_t(place);
    atomicAdd(walk ? &st->deep_long_walked : &st->deep_long_left, 1ull);
    return true;
}

__device__ __forceinline__ unsigned long long warp_sum(unsigned long long v)
{
#pragma unroll
    for (int d = 16; d > 0; d /= 2)
        v += __shfl_down_sync(0xffffffffu, v, d);
    return v;
}

__device__ __forceinline__ unsigned long long warp_max(unsigned long long v)
{
#pragma unroll
    for (int d = 16; d > 0; d /= 2) {
        const unsigned long long o = __shfl_down_sync(0xffffffffu, v, d);
        v = o > v ? o : v;
    }
    return v;
}

/// The class bits of the pixel with samples [s, e) in stored order (classify_kernel's mode 0).
__device__ __forceinline__ uint32_t pixel_bits(const BandView& b, uint32_t s, uint32_t e)
{
    uint32_t bits = 0;
    for (uint32_t i = s; i < e; ++i)
        bits |= sample_bits(b, i, e, 0);
    return bits;
}

/// A thread's share of a band's DevStats over the pixels it visits, summed per block and added
/// to the band's with one set of atomics per block (same-address atomics per warp would
/// serialise: 2M of them for 64M pixels). Every thread of the block calls flush().
struct Tally {
    /// Indices of v (named apart from the class bits: `f & kUnsorted` below means the bit).
    enum Field {
        kNonemptyPixels,
        kMaxDepth,
        kUnsortedPixels,
        kUnsortedSamples,
        kRankUnsorted,
        kGeneralPixels,
        kGeneralSamples,
        kDonePixels,
        kDoneSamples,
        kDoneUnsorted,
        kFields
    };
    /// 32 bits: a chunk holds at most 2^27 samples and pixels (Flattener::kMaxSamples).
    uint32_t v[kFields] = {};

    __device__ __forceinline__ void pixel(uint32_t n)
    {
        v[kNonemptyPixels] += n > 0;
        v[kMaxDepth] = v[kMaxDepth] > n ? v[kMaxDepth] : n;
    }

    /// A place in the list of `bin` counted by *count: one atomic per warp and bin (at a mean
    /// depth of 32 a band lists a million pixels in the first bin, which same-address atomics
    /// would serialise). Not inlined: inlined, it took the statistics kernel from 32 registers
    /// to 46 for a path that few pixels take; called, 40.
    __device__ __noinline__ static unsigned long long list_slot(unsigned long long* count, int bin)
    {
        const unsigned same = __match_any_sync(__activemask(), bin);
        const int lane = int(threadIdx.x & 31u);
        const int leader = __ffs(int(same)) - 1;
        unsigned long long first = 0;
        if (lane == leader)
            first = atomicAdd(count, (unsigned long long)__popc(int(same)));
        first = __shfl_sync(same, first, leader);
        return first + unsigned(__popc(int(same & ((1u << lane) - 1u))));
    }

    /// Pixel p of n samples with class bits f, still to composite. mode 0: unsorted pixels go to
    /// their sort classes (the larger ones to the bin lists), the others count as general when
    /// they are; mode 1 (after sorting): general counts only.
    __device__ __forceinline__ void classified(DevStats* st, const BinLists& lists, uint32_t p,
                                               uint32_t n, uint32_t f, int mode)
    {
        if (mode == 0 && (f & kUnsorted)) {
            v[kUnsortedPixels] += 1;
            v[kUnsortedSamples] += n;
            if (n <= kRankSort) {
                v[kRankUnsorted] += 1;
            } else {
                const int bin = sort_bin(n);
                lists.list[bin][list_slot(&st->bin_count[bin], bin)] = p;
                if (bin == kSortBins - 1)
                    atomicAdd(&st->big_samples, (unsigned long long)n);
            }
            return;
        }
        if (n > 0 && is_general(f)) {
            v[kGeneralPixels] += 1;
            v[kGeneralSamples] += n;
        }
    }

    /// A pixel of n samples composited and finished in place (kDone).
    __device__ __forceinline__ void done(uint32_t n, bool was_unsorted)
    {
        v[kDonePixels] += n > 0;
        v[kDoneSamples] += n;
        v[kDoneUnsorted] += was_unsorted;
    }

    template <int THREADS> __device__ void flush(DevStats* st)
    {
        __shared__ unsigned long long s_v[THREADS / 32][kFields];
#pragma unroll
        for (int k = 0; k < kFields; ++k) {
            const unsigned long long w = k == kMaxDepth ? warp_max(v[k]) : warp_sum(v[k]);
            if ((threadIdx.x & 31) == 0)
                s_v[threadIdx.x / 32][k] = w;
        }
        __syncthreads();
        if (threadIdx.x >= kFields)
            return;
        const int k = threadIdx.x;
        unsigned long long t = 0;
        for (int w = 0; w < THREADS / 32; ++w)
            t = k == kMaxDepth ? (t > s_v[w][k] ? t : s_v[w][k]) : t + s_v[w][k];
        if (!t)
            return;
        unsigned long long* field = &st->nonempty + k; // DevStats begins with the fields, in order
        if (k == kMaxDepth)
            atomicMax(field, t);
        else
            atomicAdd(field, t);
    }
};
/// Where Tally's field f lands in DevStats (flush adds it at &nonempty + f).
constexpr size_t tally_offset(Tally::Field f)
{
    return size_t(f) * sizeof(unsigned long long);
}
static_assert(offsetof(DevStats, nonempty) == tally_offset(Tally::kNonemptyPixels) &&
                  offsetof(DevStats, max_depth) == tally_offset(Tally::kMaxDepth) &&
                  offsetof(DevStats, unsorted_pixels) == tally_offset(Tally::kUnsortedPixels) &&
                  offsetof(DevStats, unsorted_samples) == tally_offset(Tally::kUnsortedSamples) &&
                  offsetof(DevStats, rank_unsorted) == tally_offset(Tally::kRankUnsorted) &&
                  offsetof(DevStats, general_pixels) == tally_offset(Tally::kGeneralPixels) &&
                  offsetof(DevStats, general_samples) == tally_offset(Tally::kGeneralSamples) &&
                  offsetof(DevStats, done_pixels) == tally_offset(Tally::kDonePixels) &&
                  offsetof(DevStats, done_samples) == tally_offset(Tally::kDoneSamples) &&
                  offsetof(DevStats, done_unsorted) == tally_offset(Tally::kDoneUnsorted),
              "DevStats begins with Tally's fields, in Tally's order");

/// Band statistics, bin lists of unsorted pixels (mode 0), general counts (both modes) and
/// finished ones (mode 1, after the sorts that composite), over a grid-stride loop of pixels. mode
/// 0 also clears kTie of unsorted pixels (their stored order says nothing about ties). CLASSIFY
/// (mode 0, shallow bands): each thread classifies its pixels itself and writes their flags, in
/// place of the flags' clearing, the tile map and classify_kernel: one read of the offsets and Z
/// instead of three passes.
constexpr int kStatsThreads = 256;

/// The flags of a pixel found to have class bits f in stored order (mode 0): the ties of an
/// unsorted pixel are found after sorting.
__device__ __forceinline__ uint32_t stored_order_flags(uint32_t f)
{
    return (f & kUnsorted) ? f & ~kTie : f;
}

/// Pixels longer than this are classified by their warp together in the statistics pass, one
/// after another, 32 samples a step; shorter ones by their own thread. A chunk of a few samples
/// per pixel may hold one of 100,000: its thread alone took 10.2 ms of the band, its warp 4.3
/// (64M fragments at depth 2, H200; the tiled classify 3.3).
constexpr uint32_t kThreadClassifyMax = 64;

/// The class bits samples [from, to) of a pixel ending at e set, the same on every lane of the
/// warp, which reads them together, 32 samples a step.
__device__ __forceinline__ uint32_t part_bits_by_warp(const BandView& b, uint32_t lane,
                                                      uint32_t from, uint32_t to, uint32_t e)
{
    uint32_t bits = 0;
    for (uint32_t i = from + lane; i < to; i += 32)
        bits |= sample_bits(b, i, e, 0);
    return __reduce_or_sync(0xffffffffu, bits);
}

/// pixel_bits of pixel [s, e), the same on every lane of the warp, which reads it together.
__device__ __forceinline__ uint32_t pixel_bits_by_warp(const BandView& b, uint32_t lane, uint32_t s,
                                                       uint32_t e)
{
    return part_bits_by_warp(b, lane, s, e, e);
}

/// pixel_bits of each lane's pixel [s, e): a lane's own loop up to kThreadClassifyMax samples,
/// the whole warp's past that. Every lane of the warp calls it (an empty range for none).
__device__ __forceinline__ uint32_t warp_pixel_bits(const BandView& b, uint32_t s, uint32_t e)
{
    const uint32_t lane = threadIdx.x & 31u;
    const bool alone = e - s <= kThreadClassifyMax;
    uint32_t bits = alone ? pixel_bits(b, s, e) : 0u;
    for (unsigned long_lanes = __ballot_sync(0xffffffffu, !alone); long_lanes != 0;
         long_lanes &= long_lanes - 1) {
        const int owner = __ffs(int(long_lanes)) - 1;
        const uint32_t shared = pixel_bits_by_warp(b, lane, __shfl_sync(0xffffffffu, s, owner),
                                                   __shfl_sync(0xffffffffu, e, owner));
        if (int(lane) == owner)
            bits = shared;
    }
    return bits;
}

template <bool CLASSIFY>
__global__ void __launch_bounds__(kStatsThreads)
    stats_kernel(BandView b, DevStats* st, BinLists lists, int mode)
{
    Tally tally;
    // A warp's lanes run the loop together (its first pixel decides), so that CLASSIFY can
    // share long pixels among them; lanes past the band take an empty pixel and count nothing.
    const uint32_t lane = threadIdx.x & 31u;
    for (uint32_t first = global_thread() - lane; first < uint32_t(b.npix);
         first += gridDim.x * blockDim.x) {
        const uint32_t p = first + lane;
        const bool mine = p < uint32_t(b.npix);
        const uint32_t s = mine ? b.off[p] : 0u, e = mine ? b.off[p + 1] : 0u, n = e - s;
        const uint32_t found = CLASSIFY ? warp_pixel_bits(b, s, e) : mine ? b.flags[p] : 0u;
        if (!mine)
            continue;
        const uint32_t f = mode == 0 ? stored_order_flags(found) : found;
        if (CLASSIFY || f != found)
            b.flags[p] = f;
        if (mode == 0)
            tally.pixel(n);
        else if (f & kDone)
            tally.done(n, false);
        tally.classified(st, lists, p, n, f, mode);
    }
    tally.flush<kStatsThreads>(st);
}

// ---- pixel-parallel composite (PPC)

/// Samples a warp of the PPC kernel stages in shared memory per round, per channel; warps whose
/// pixels hold at most kPpcDirect samples read them straight from global memory.
constexpr uint32_t kPpcRound = 256;
constexpr uint32_t kPpcDirect = 128;
constexpr int kPpcThreads = 256;

/// In chunks of at least kWarpWalkMean samples per pixel (PpcForm::Walk), warps whose 32 pixels
/// hold at least kWarpWalkMean * 32 samples composite them one pixel after another with every
/// lane (warp_walk): staged, a round of kPpcRound samples holds about kPpcRound / mean + 1 of
/// the warp's pixels, so at a mean of 64 five of its lanes worked while the other 27 waited. On
/// an H100 (64M fragments, sorted, G/s) the walk against the staged rounds: 44.7 against 86.3
/// at a mean of 32, 59.2 against 71.2 at 48, 72.3 against 61.7 at 64 (a step of 128 samples
/// costs the same for a pixel of 32). Only those chunks take the walk's registers (64 against
/// 48). Sorted chunks that deep take PPC's lane groups instead (ppc_group_lanes; 64M at 64, 104.2
/// G/s against the walk's 69.4 on an H200), so the walk is for mostly unsorted ones
/// (kUnsortedWarpWalkMean).
constexpr uint32_t kWarpWalkMean = 56;
/// Warps with an unsorted pixel walk from this mean: staged, they read their pixels through
/// their order from global memory once the warp's samples pass one round. H100, 64M unsorted,
/// PPC forced, G/s: staged 8.8 at a mean of 32 and 7.2 at 48; walked 20.5 and 26.4.
constexpr uint32_t kUnsortedWarpWalkMean = 24;
/// Consecutive samples a lane of the walk folds before the lanes' runs are folded together.
/// H100, 64M sorted, Auto, G/s at means 32 / 48 / 64 / 256: 4 (walking from 56, staged below)
/// 86.4 / 71.0 / 71.6 / 99.0; 2 (from 32) 86.0 / 68.3 / 66.8 / 83.7; 1 (from 24) 48.2 / 50.7 /
/// 54.1 / 62.0.
constexpr int kWalkItems = 4;

/// How the PPC kernel reads a chunk's pixels. Direct: each thread its own pixel from global
/// memory. Staged: past kPpcDirect samples a warp stages its 32 pixels' samples in shared
/// memory. Walk: staged, and deep warps walk their pixels with every lane. GroupN: N lanes walk
/// each pixel together (walk_pixel; ppc_group_lanes). WarpPerPixel: a warp walks one pixel, for
/// deep chunks whose pixels are too few to fill the device a thread or 32 to a warp
/// (GpuSchedulePolicy::warp_per_pixel).
enum class PpcForm { Direct, Staged, Walk, Group4, Group8, Group16, WarpPerPixel };

/// The lanes that walk one pixel in a PPC form.
__host__ __device__ constexpr uint32_t ppc_lanes(PpcForm form)
{
    return form == PpcForm::WarpPerPixel ? 32u
           : form == PpcForm::Group4     ? 4u
           : form == PpcForm::Group8     ? 8u
           : form == PpcForm::Group16    ? 16u
                                         : 1u;
}

/// (t, c) followed by (bt, bc), front to back: c += t * bc, t *= bt; nothing behind an opaque
/// front (t = 0) contributes, so no 0 * Inf.
template <int NC>
__device__ __forceinline__ void over_behind(double& t, double (&c)[NC > 0 ? NC : 1], double bt,
                                            const double (&bc)[NC > 0 ? NC : 1])
{
    if (t == 0.0)
        return;
#pragma unroll
    for (int k = 0; k < NC; ++k)
        c[k] += t * bc[k];
    t *= bt;
}

/// The lanes of lane's group of G (a power of two, at most 32): the warp's mask for G = 32.
template <uint32_t G> __device__ __forceinline__ uint32_t group_mask(uint32_t lane)
{
    static_assert(G >= 1 && G <= 32 && (G & (G - 1)) == 0, "a group is a power of two lanes");
    return G == 32 ? 0xffffffffu : ((1u << G) - 1u) << (lane & ~(G - 1u));
}

/// The composite of a step of kWalkItems * G consecutive samples of one pixel, on every lane of
/// lane's group of G: each lane folds its kWalkItems samples (alpha a, colours col, stored index
/// idx, UINT_MAX for none), then a butterfly of shuffles folds the lanes' runs in lane order.
/// Both lanes of a pair compute front over back from the same operands, so every lane ends with
/// the same bits (and leaves the pixel at the same opaque step). FRONT and want_first (the same
/// on every lane of the group): first is the step's first sample of non-zero alpha, else (or for
/// none) UINT_MAX.
template <int NC, bool FRONT, uint32_t G = 32>
__device__ __forceinline__ void
fold_walk_step(uint32_t lane, const float (&a)[kWalkItems],
               const float (&col)[NC > 0 ? NC : 1][kWalkItems], const uint32_t (&idx)[kWalkItems],
               bool want_first, double& rt, double (&rc)[NC > 0 ? NC : 1], uint32_t& first)
{
    constexpr int kC = NC > 0 ? NC : 1;
    const uint32_t mask = group_mask<G>(lane);
    rt = 1.0;
#pragma unroll
    for (int k = 0; k < kC; ++k)
        rc[k] = 0.0;
    uint32_t mine = UINT_MAX;
#pragma unroll
    for (int j = 0; j < kWalkItems; ++j) {
        if (FRONT && mine == UINT_MAX && a[j] > 0.0f)
            mine = idx[j];
        double sc[kC];
#pragma unroll
        for (int k = 0; k < NC; ++k)
            sc[k] = double(col[k][j]);
        over_behind<NC>(rt, rc, 1.0 - double(a[j]), sc);
    }
#pragma unroll
    for (uint32_t m = 1; m < G; m <<= 1) {
        double ot = __shfl_xor_sync(mask, rt, int(m)), oc[kC];
#pragma unroll
        for (int k = 0; k < NC; ++k)
            oc[k] = __shfl_xor_sync(mask, rc[k], int(m));
        if (lane & m) { // the other lane's run is in front
            over_behind<NC>(ot, oc, rt, rc);
            rt = ot;
#pragma unroll
            for (int k = 0; k < NC; ++k)
                rc[k] = oc[k];
        } else {
            over_behind<NC>(rt, rc, ot, oc);
        }
    }
    first = UINT_MAX;
    if (FRONT && want_first) {
        const uint32_t hits = __ballot_sync(mask, mine != UINT_MAX) & mask;
        if (hits)
            first = __shfl_sync(mask, mine, __ffs(int(hits)) - 1);
    }
}

/// The group of G lanes around lane composites pixel samples [s, e) with flags f behind t, c
/// and found (on every lane of the group), kWalkItems * G samples a step (fold_walk_step),
/// stopping at opacity.
template <int NC, bool FRONT, uint32_t G>
__device__ __forceinline__ void walk_pixel(const BandView& b, const PassView& pass, uint32_t lane,
                                           uint32_t f, uint32_t s, uint32_t e, double& t,
                                           double (&c)[NC > 0 ? NC : 1], uint32_t& found)
{
    constexpr int kC = NC > 0 ? NC : 1;
    const uint32_t g = lane % G;
    for (uint32_t i0 = s; i0 < e; i0 += kWalkItems * G) {
        float a[kWalkItems], col[kC][kWalkItems];
        uint32_t idx[kWalkItems];
#pragma unroll
        for (int j = 0; j < kWalkItems; ++j) {
            const uint32_t i = i0 + g * kWalkItems + uint32_t(j);
            idx[j] = i < e ? stored_index(b, f, i) : UINT_MAX;
            a[j] = idx[j] != UINT_MAX ? pass.alpha[idx[j]] : 0.0f;
#pragma unroll
            for (int k = 0; k < NC; ++k)
                col[k][j] = idx[j] != UINT_MAX ? pass.col[k][idx[j]] : 0.0f;
        }
        double rt, rc[kC];
        uint32_t first;
        fold_walk_step<NC, FRONT, G>(lane, a, col, idx, found == UINT_MAX, rt, rc, first);
        if (FRONT && found == UINT_MAX)
            found = first;
        over_behind<NC>(t, c, rt, rc);
        if (t == 0.0)
            break; // opaque: nothing behind contributes
    }
}

/// The warp composites its pixels that are active one after another with every lane
/// (walk_pixel), stopping at opacity. Lane q gets pixel q's t, c and (FRONT) first sample of
/// non-zero alpha.
template <int NC, bool FRONT>
__device__ __forceinline__ void warp_walk(const BandView& b, const PassView& pass, uint32_t lane,
                                          uint32_t f, uint32_t s, uint32_t e, bool active,
                                          double& t, double (&c)[NC > 0 ? NC : 1], uint32_t& found)
{
    constexpr int kC = NC > 0 ? NC : 1;
    for (uint32_t pending = __ballot_sync(0xffffffffu, active && s != e); pending;
         pending &= pending - 1) {
        const int q = __ffs(int(pending)) - 1;
        const uint32_t qs = __shfl_sync(0xffffffffu, s, q), qe = __shfl_sync(0xffffffffu, e, q);
        const uint32_t qf = __shfl_sync(0xffffffffu, f, q);
        double pt = 1.0, pc[kC] = {};
        uint32_t pfound = UINT_MAX;
        walk_pixel<NC, FRONT, 32>(b, pass, lane, qf, qs, qe, pt, pc, pfound);
        if (lane == uint32_t(q)) {
            t = pt;
#pragma unroll
            for (int k = 0; k < NC; ++k)
                c[k] = pc[k];
            found = pfound;
        }
    }
}

/// One thread walks one simple pixel front to back: T *= (1 - a), C += T_before * c. The samples
/// of a warp's 32 pixels are contiguous. Past kPpcDirect of them the warp stages them in shared
/// memory, kPpcRound at a time with coalesced loads, and each thread composites its pixel from
/// there: a thread reading its own pixel straight from global memory strides through cache
/// lines that its neighbours evict before it comes back to them, which made this schedule fall
/// from 63 G fragments/s at a mean depth of 8 to 13 at 16 on an H100 (82 staged). Unsorted
/// pixels read through their order, from shared memory when the warp's samples fit one round.
/// FRONT: this pass is the image's only one (one alpha group of at most kPassColours colours)
/// and the options are the defaults, and the kernel also does finish_kernel's work for the
/// pixels it owns: front Z, front ids, and the outputs of empty and all-zero-alpha pixels; one
/// read of the pixel instead of two. FORM (PpcForm) says how the pixels are read; Direct takes
/// no shared memory (full occupancy, for chunks of at most kPpcDirect / 32 samples per pixel on
/// average). The composite keeps its own locals rather than the one pass's FrontToBack
/// (shallow_pvt.cuh): with its members the same kernel (same registers) ran 3-12 % slower at
/// mean depths 16-64 on an H100 (docs/PERFORMANCE.md, "Sixth run").
template <int NC, bool FRONT, PpcForm FORM>
__global__ void __launch_bounds__(kPpcThreads) ppc_kernel(BandView b, PassView pass, FinishView fv)
{
    constexpr bool kStaged = FORM == PpcForm::Staged || FORM == PpcForm::Walk;
    constexpr bool kPerWarp = FORM == PpcForm::WarpPerPixel;
    constexpr uint32_t kLanes = ppc_lanes(FORM); // a pixel's
    constexpr bool kGroup = kLanes > 1 && !kPerWarp;
    constexpr int kWarps = kPpcThreads / 32;
    const uint32_t lane = threadIdx.x & 31u, warp = threadIdx.x / 32u;
    // The warp's first pixel; WarpPerPixel: its only one, held by lane 0.
    const uint32_t p0 = (blockIdx.x * kPpcThreads + warp * 32u) / kLanes;
    const uint32_t p = p0 + lane / kLanes;
    if (p0 >= uint32_t(b.npix))
        return; // the whole warp
    const bool mine = p < uint32_t(b.npix) && (!kPerWarp || lane == 0);
    const uint32_t f = mine ? b.flags[p] : 0u;
    const uint32_t s = mine ? b.off[p] : 0u, e = mine ? b.off[p + 1] : 0u;
    const bool active = mine && is_simple_pending(f) && (FRONT || s != e);
    const bool unsorted = (f & kUnsorted) != 0;

    double t = 1.0;
    double c[NC > 0 ? NC : 1] = {};
    uint32_t found = UINT_MAX; // first sample with non-zero alpha
    bool done = !active;       // opaque (T = 0): nothing behind contributes (no 0 * Inf)
    auto composite = [&](uint32_t idx, float a, auto colour) {
        if (FRONT && found == UINT_MAX && a > 0.0f)
            found = idx;
#pragma unroll
        for (int k = 0; k < NC; ++k)
            c[k] += t * double(colour(k));
        t *= 1.0 - double(a);
        done = t == 0.0;
    };
    auto composite_from_global = [&] {
        for (uint32_t i = s; !done && i < e; ++i) {
            const uint32_t idx = stored_index(b, f, i);
            composite(idx, pass.alpha[idx], [&](int k) { return pass.col[k][idx]; });
        }
    };
    const uint32_t r0 = b.off[p0], r1 = b.off[min(p0 + 32u, uint32_t(b.npix))];
    bool walk = kPerWarp || kGroup;
    if constexpr (FORM == PpcForm::Walk) {
        const bool any_unsorted = __any_sync(0xffffffffu, active && unsorted);
        walk = r1 - r0 >= (any_unsorted ? kUnsortedWarpWalkMean : kWarpWalkMean) * 32u;
    }
    if (walk) {
        if constexpr (kGroup) { // each group of kLanes its own pixel
            if (active)
                walk_pixel<NC, FRONT, kLanes>(b, pass, lane, f, s, e, t, c, found);
        } else if constexpr (kPerWarp || FORM == PpcForm::Walk) // the others keep their registers
            warp_walk<NC, FRONT>(b, pass, lane, f, s, e, active, t, c, found);
    } else if (!kStaged || r1 - r0 <= kPpcDirect) {
        composite_from_global();
    } else if constexpr (kStaged) {
        __shared__ float s_alpha[kWarps][kPpcRound];
        __shared__ float s_col[NC > 0 ? NC : 1][kWarps][kPpcRound];
        const bool one_round = r1 - r0 <= kPpcRound;
        for (uint32_t base = r0; base < r1; base += kPpcRound) {
            if (__all_sync(0xffffffffu, done))
                break; // every pixel of the warp is opaque or finished: read no further
            const uint32_t n = min(kPpcRound, r1 - base);
            __syncwarp();
            for (uint32_t j = lane; j < n; j += 32u) {
                s_alpha[warp][j] = pass.alpha[base + j];
#pragma unroll
                for (int k = 0; k < NC; ++k)
                    s_col[k][warp][j] = pass.col[k][base + j];
            }
            __syncwarp();
            if (unsorted && !one_round)
                continue;
            for (uint32_t i = max(s, base); !done && i < min(e, base + n); ++i) {
                const uint32_t idx = unsorted ? b.order[i] : i;
                const uint32_t j = idx - base;
                composite(idx, s_alpha[warp][j], [&](int k) { return s_col[k][warp][j]; });
            }
        }
        if (unsorted && !one_round)
            composite_from_global();
    }
    if (!active || lane % kLanes != 0)
        return; // Group: the group's first lane writes
    if (FRONT) {
        write_front(b, fv, p, found);
        if (found == UINT_MAX) { // empty, or only zero alpha: flattens as empty
            t = 1.0;
#pragma unroll
            for (int k = 0; k < NC; ++k)
                c[k] = 0.0;
        }
    }
    if (pass.alpha_out)
        pass.alpha_out[p] = float(1.0 - t);
#pragma unroll
    for (int k = 0; k < NC; ++k)
        pass.col_out[k][p] = float(c[k]);
}

// ---- fragment-parallel composite (FPC) -----------------------------------------------------

/// A run of samples of pixel p composited front to back: transmittance t and colour c.
template <int NC> struct OverSeg {
    int p;
    double t;
    double c[NC > 0 ? NC : 1];
};

/// Segmented "over": a run followed by a run of the same pixel composites, else restarts.
/// Associative, not commutative (BlockScan is fine with that; DeviceSegmentedReduce is not).
template <int NC> struct OverOp {
    __device__ __forceinline__ OverSeg<NC> operator()(const OverSeg<NC>& a,
                                                      const OverSeg<NC>& b) const
    {
        if (a.p != b.p)
            return b;
        OverSeg<NC> r;
        r.p = b.p;
        r.t = a.t * b.t;
#pragma unroll
        for (int k = 0; k < NC; ++k) // no 0 * Inf behind opacity: scan_colour
            r.c[k] = a.c[k] + a.t * b.c[k];
        return r;
    }
};

/// A sample's colour as FPC's scan takes it: +-Inf as +-2^990, so that behind opacity (a
/// transmittance of 0) it adds 0 and not 0 * Inf = NaN, as the other schedules, which stop
/// there. In front its contribution still overflows the float output to +-Inf down to a
/// transmittance of about 1e-260, and no sum of a chunk's (at most 2^27) such contributions
/// overflows a double. A guard in OverOp instead made fpc_kernel spill (H100, 64M sorted: FPC
/// 12 % slower).
__device__ __forceinline__ double scan_colour(float c)
{
    return isinf(c) ? copysign(0x1p990, double(c)) : double(c);
}

/// The run of kTileItems samples from i0 (i0 a multiple of 4), two float4 loads.
__device__ __forceinline__ void load_run(const float* src, uint32_t i0, float (&out)[kTileItems])
{
    const float4 u = *reinterpret_cast<const float4*>(src + i0);
    const float4 v = *reinterpret_cast<const float4*>(src + i0 + 4);
    out[0] = u.x, out[1] = u.y, out[2] = u.z, out[3] = u.w;
    out[4] = v.x, out[5] = v.y, out[6] = v.z, out[7] = v.w;
}

/// The samples at idx (UINT_MAX: none, 0).
__device__ __forceinline__ void load_gathered(const float* src, const uint32_t (&idx)[kTileItems],
                                              float (&out)[kTileItems])
{
#pragma unroll
    for (int k = 0; k < kTileItems; ++k)
        out[k] = idx[k] != UINT_MAX ? src[idx[k]] : 0.0f;
}

/// A tile of kTile consecutive samples: one block scans them with OverOp keyed by pixel. Pixels
/// wholly inside the tile are written; the parts of cut pixels go to FpcPartials for the fixup.
template <int NC>
__global__ void __launch_bounds__(kTileThreads, 2)
    fpc_kernel(BandView b, PassView pass, FpcPartials part)
{
    using Seg = OverSeg<NC>;
    using Scan = cub::BlockScan<Seg, kTileThreads>;
    __shared__ typename Scan::TempStorage scan_temp;
    static_assert(kTileItems == 8, "load_run loads two float4");

    const uint32_t s0 = blockIdx.x * kTile;
    const uint32_t s1 = min(b.nsamp, s0 + kTile);
    int pf, pl;
    tile_pixels(b, &pf, &pl);

    const uint32_t i0 = s0 + threadIdx.x * kTileItems;
    // A whole run of items is loaded in stored order before the pixel search, so that the loads'
    // latency overlaps the search's chain of dependent offset loads; items of unsorted pixels
    // are loaded again through the order below (mostly from the same cache lines).
    const bool full = i0 + kTileItems <= s1;
    float a[kTileItems];
    float c[NC > 0 ? NC : 1][kTileItems];
    if (full) {
        load_run(pass.alpha, i0, a);
#pragma unroll
        for (int m = 0; m < NC; ++m)
            load_run(pass.col[m], i0, c[m]);
    }
    int pix[kTileItems];
    uint32_t idx[kTileItems];
    uint32_t active = 0; // bit k: item k belongs to a simple pixel
    bool gather = false;
    {
        int p = i0 < s1 ? find_pixel(b.off, pf, pl, i0) : pl;
#pragma unroll
        for (int k = 0; k < kTileItems; ++k) {
            const uint32_t i = i0 + k;
            if (i >= s1) {
                pix[k] = INT_MAX; // after every real pixel: never joins one
                idx[k] = UINT_MAX;
                continue;
            }
            p = next_pixel(b.off, p, pl, i);
            const uint32_t f = b.flags[p];
            pix[k] = p;
            if (is_simple_pending(f))
                active |= 1u << k;
            if (f & kUnsorted) {
                gather = true;
                idx[k] = b.order[i];
            } else {
                idx[k] = i;
            }
        }
    }
    if (gather || !full) {
        load_gathered(pass.alpha, idx, a);
#pragma unroll
        for (int m = 0; m < NC; ++m)
            load_gathered(pass.col[m], idx, c[m]);
    }

    auto element = [&](int k) {
        Seg e;
        e.p = pix[k];
        const bool on = (active >> k) & 1u;
        e.t = on ? 1.0 - double(a[k]) : 1.0;
#pragma unroll
        for (int m = 0; m < NC; ++m)
            e.c[m] = on ? scan_colour(c[m][k]) : 0.0;
        return e;
    };
    const OverOp<NC> op;
    Seg agg = element(0);
#pragma unroll
    for (int k = 1; k < kTileItems; ++k)
        agg = op(agg, element(k));
    Seg identity;
    identity.p = -1;
    identity.t = 1.0;
#pragma unroll
    for (int m = 0; m < NC; ++m)
        identity.c[m] = 0.0;
    Seg run;
    Scan(scan_temp).ExclusiveScan(agg, run, identity, op);

#pragma unroll
    for (int k = 0; k < kTileItems; ++k) {
        run = op(run, element(k));
        const uint32_t i = i0 + k;
        if (!((active >> k) & 1u))
            continue;
        const int p = pix[k];
        const uint32_t ps = b.off[p], pe = b.off[p + 1];
        if (i + 1 != pe && i + 1 != s1)
            continue; // not the pixel's last sample in this tile
        if (ps >= s0 && pe <= s1) {
            if (pass.alpha_out)
                pass.alpha_out[p] = float(1.0 - run.t);
#pragma unroll
            for (int m = 0; m < NC; ++m)
                pass.col_out[m][p] = float(run.c[m]);
        } else {
            const bool head = ps < s0;
            (head ? part.head_t : part.tail_t)[blockIdx.x] = run.t;
            double* pc = (head ? part.head_c : part.tail_c) + blockIdx.x * kPassColours;
#pragma unroll
            for (int m = 0; m < NC; ++m)
                pc[m] = run.c[m];
        }
    }
}

/// Composites the parts of every pixel that crosses tiles, in tile order.
template <int NC>
__global__ void fpc_fixup_kernel(BandView b, PassView pass, FpcPartials part, uint32_t tiles)
{
    const uint32_t t = global_thread();
    if (t >= tiles)
        return;
    const uint32_t s0 = t * kTile, s1 = min(b.nsamp, s0 + kTile);
    const int p = b.tile_last[t];
    const uint32_t ps = b.off[p], pe = b.off[p + 1];
    if (ps < s0 || pe <= s1 || !is_simple_pending(b.flags[p]))
        return; // not a simple pixel that begins in tile t and continues
    double tr = part.tail_t[t];
    double c[NC > 0 ? NC : 1];
#pragma unroll
    for (int m = 0; m < NC; ++m)
        c[m] = part.tail_c[t * kPassColours + m];
    for (uint32_t u = t + 1; tr != 0.0; ++u) { // past opacity the parts behind add nothing
#pragma unroll
        for (int m = 0; m < NC; ++m)
            c[m] += tr * part.head_c[u * kPassColours + m];
        tr *= part.head_t[u];
        if (pe <= min(b.nsamp, (u + 1) * kTile))
            break;
    }
    if (pass.alpha_out)
        pass.alpha_out[p] = float(1.0 - tr);
#pragma unroll
    for (int m = 0; m < NC; ++m)
        pass.col_out[m][p] = float(c[m]);
}

} // namespace detail
} // namespace cuda
FPC_NAMESPACE_END
