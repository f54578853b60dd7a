// Unsorted pixels composited where they are sorted: under the one pass's conditions (one
// compositing pass, the default options) the sort of an unsorted pixel of up to kBlockSortMax
// samples also finishes it, where the band sorts wrote its order for two more passes over the band
// to read it through (classify_kernel's mode 1 for shared depths, then the composite): the ranked
// pixels of 2..kRankSort samples in shared memory (rank_composite_kernel), the warp-sorted ones
// in registers, two of up to 64 samples a warp (pair_sort_composite_kernel) and one of up to
// kWarpSortMax a warp (warp_sort_composite_kernel), and the block-sorted
// ones of 129-8192 (pixel_sort_pvt.cuh) by their block, as the deep pass's block form finishes a
// sorted pixel (sort_composite_kernel). A block-sorted pixel's samples' alpha
// and colours are read once, coalesced, into shared memory at their depth ranks, and walked from
// there: gathered from global memory in depth order, each load of a warp touched 32 cache lines
// (H200, 64M fragments at a mean of 4096: this kernel's two bins took 2.55 ms that way, 2.14
// staged, where the band sorts alone take 1.88).
// A pixel with a volume, two samples at one depth or a NaN depth (its sorted keys say so) gets
// its order written, as the band sorts write it, for those passes. Included by flatten_cuda.cu.
#pragma once

#include "cuda/deep_block_pvt.cuh"
#include "cuda/pixel_sort_pvt.cuh"
#include "cuda/rank_pvt.cuh"
#include "cuda/sort_pvt.cuh"

#include <climits>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <utility>

FPC_NAMESPACE_BEGIN
namespace cuda {
namespace detail {

/// The depth (Z) half of a radix key.
__device__ __forceinline__ uint32_t depth_half(uint32_t key)
{
    return key;
}
__device__ __forceinline__ uint32_t depth_half(uint64_t key)
{
    return uint32_t(key >> 32);
}

/// Whether a sample of this radix key is not a point at a number: a NaN depth (its key is past
/// +Inf's or before -Inf's) or, with ZBack, a volume (ZBack's half differs from Z's).
__device__ __forceinline__ bool not_a_point(uint32_t key)
{
    return key > order_key(INFINITY) || key < order_key(-INFINITY);
}
__device__ __forceinline__ bool not_a_point(uint64_t key)
{
    return not_a_point(depth_half(key)) || uint32_t(key) != depth_half(key);
}

/// The shared memory of a sort_composite_kernel block: the sort's, then each position's rank in
/// the pixel and alpha and NC colours in rank order (floats, 16-byte aligned: a slot count is a
/// multiple of 32).
template <class Key, int THREADS, int ITEMS, int NC> constexpr size_t sort_composite_bytes()
{
    constexpr size_t sort = sizeof(typename PixelSort<Key, THREADS, ITEMS>::TempStorage);
    constexpr size_t staged = size_t(THREADS) * ITEMS * (sizeof(uint16_t) + (NC + 1) * 4);
    return sort > staged ? sort : staged;
}

/// Blocks of 512 threads a multiprocessor holds two of when their shared memory fits twice
/// (H100 and H200: 228 KiB a multiprocessor, 1 KiB of it a block's, and the kernel's own arrays
/// under another): held to 64 registers for it, so that one block walks while the other sorts.
/// H200, 64M fragments of mean 4096, bins (3072, 4096] and (4096, 6144]: 80 registers and one
/// block left the second at 1.49 ms to the first's 0.96; 64 and two, 1.17.
template <class Key, int THREADS, int ITEMS, int NC> constexpr int sort_composite_min_blocks()
{
    return THREADS == 512 &&
                   2 * (sort_composite_bytes<Key, THREADS, ITEMS, NC>() + 2048) <= 228 * 1024
               ? 2
               : 1;
}

/// One block per listed pixel of at most THREADS * ITEMS samples: sorts it (sort_pixel_keys),
/// and unless its sorted keys show a volume, a shared depth or a NaN (then it writes the pixel's
/// order and leaves its flags to classify_kernel's mode 1), reads its alpha and colours into
/// shared memory at their depth ranks, finding the front sample of non-zero alpha on the way;
/// warp w composites ranks of part w of kWarps equal parts (fold_walk_step, kWalkItems a lane,
/// stopping at opacity) and thread 0 joins the parts (join_shared_parts) and finishes the pixel
/// (kDone).
template <class Key, int THREADS, int ITEMS, int NC>
__global__ void __launch_bounds__(THREADS, sort_composite_min_blocks<Key, THREADS, ITEMS, NC>())
    sort_composite_kernel(BandView b, PassView pass, FinishView fv, const uint32_t* list)
{
    constexpr uint32_t kSlots = uint32_t(THREADS) * ITEMS;
    constexpr uint32_t kWarps = THREADS / 32;
    constexpr int kC = NC > 0 ? NC : 1;
    static_assert(kSlots % 32 == 0, "the staged arrays stay 16-byte aligned");
    extern __shared__ __align__(16) unsigned char smem[];
    auto& temp = *reinterpret_cast<typename PixelSort<Key, THREADS, ITEMS>::TempStorage*>(smem);
    uint16_t* rank_of = reinterpret_cast<uint16_t*>(smem);      // [position]
    float* staged = reinterpret_cast<float*>(rank_of + kSlots); // [NC + 1][rank]: A, colours
    uint32_t* depth_of = reinterpret_cast<uint32_t*>(staged);   // [rank], before the staging
    __shared__ double s_t[kWarps], s_c[kWarps][kC];
    __shared__ uint32_t s_found[kWarps];
    __shared__ uint32_t s_front; // the least rank << 16 | position of a sample of non-zero alpha

    const uint32_t p = list[blockIdx.x];
    const uint32_t base = b.off[p];
    const uint32_t n = b.off[p + 1] - base;
    Key keys[ITEMS];
    uint16_t pos[ITEMS];
    const bool sorted = sort_pixel_keys<Key, THREADS, ITEMS>(b, base, n, temp, keys, pos);
    __syncthreads(); // the sort's shared memory is read before it holds the ranks
    if (threadIdx.x == 0)
        s_front = UINT_MAX;
    bool plain = sorted; // every key equal: shared depths
#pragma unroll
    for (int k = 0; k < ITEMS; ++k) {
        const uint32_t r = uint32_t(k) * THREADS + threadIdx.x;
        if (r < n) {
            rank_of[pos[k]] = uint16_t(r);
            depth_of[r] = depth_half(keys[k]);
            plain = plain && !not_a_point(keys[k]);
        }
    }
    __syncthreads();
#pragma unroll
    for (int k = 0; k < ITEMS; ++k) {
        const uint32_t r = uint32_t(k) * THREADS + threadIdx.x;
        plain = plain && (r + 1 >= n || depth_of[r] != depth_of[r + 1]);
    }
    if (!__syncthreads_and(plain)) {
#pragma unroll
        for (int k = 0; k < ITEMS; ++k) {
            const uint32_t r = uint32_t(k) * THREADS + threadIdx.x;
            if (r < n)
                b.order[base + r] = base + (sorted ? uint32_t(pos[k]) : r);
        }
        return;
    }
    for (uint32_t j = threadIdx.x; j < n; j += THREADS) {
        const uint32_t r = rank_of[j];
        const float a = pass.alpha[base + j];
        staged[r] = a;
#pragma unroll
        for (int k = 0; k < NC; ++k)
            staged[(k + 1) * kSlots + r] = pass.col[k][base + j];
        if (a > 0.0f)
            atomicMin(&s_front, r << 16 | j);
    }
    __syncthreads();

    const uint32_t lane = threadIdx.x & 31u, warp = threadIdx.x / 32u;
    const uint32_t step = kWalkItems * 32u;
    const uint32_t part = ((n + kWarps - 1) / kWarps + kWalkItems - 1) / kWalkItems * kWalkItems;
    const uint32_t ps = min(warp * part, n), pe = min(ps + part, n);
    FrontToBack<NC> sum;
    for (uint32_t i0 = ps + lane * kWalkItems; i0 - lane * kWalkItems < pe && sum.t != 0.0;
         i0 += step) {
        static_assert(kWalkItems == 4, "a lane's items are one float4 of each array");
        // A lane's items start at a multiple of 4 below n: all four lie in the arrays.
        const bool any = i0 < pe;
        auto load4 = [&](const float* array) {
            return any ? *reinterpret_cast<const float4*>(array + i0) : float4{};
        };
        const float4 a4 = load4(staged);
        float a[kWalkItems] = {a4.x, a4.y, a4.z, a4.w}, col[kC][kWalkItems] = {};
#pragma unroll
        for (int k = 0; k < NC; ++k) {
            const float4 c4 = load4(staged + (k + 1) * kSlots);
            col[k][0] = c4.x, col[k][1] = c4.y, col[k][2] = c4.z, col[k][3] = c4.w;
        }
#pragma unroll
        for (int j = 0; j < kWalkItems; ++j) {
            if (i0 + j < pe)
                continue;
            a[j] = 0.0f;
#pragma unroll
            for (int k = 0; k < NC; ++k)
                col[k][j] = 0.0f;
        }
        const uint32_t no_index[kWalkItems] = {UINT_MAX, UINT_MAX, UINT_MAX, UINT_MAX};
        double rt, rc[kC];
        uint32_t unused;
        fold_walk_step<NC, false>(lane, a, col, no_index, false, rt, rc, unused);
        over_behind<NC>(sum.t, sum.c, rt, rc);
    }
    share_part<NC, kWarps>(lane, warp, sum, s_t, s_c, s_found);
    __syncthreads();
    if (threadIdx.x == 0) {
        FrontToBack<NC> all = join_shared_parts<NC, kWarps>(s_t, s_c, s_found);
        all.found = s_front == UINT_MAX ? UINT_MAX : base + (s_front & 0xffffu);
        b.flags[p] = kDone;
        all.store(b, pass, fv, p);
    }
}

template <class Key, int THREADS, int ITEMS, int NC>
void launch_sort_composite(const BandView& b, const PassView& pass, const FinishView& fv,
                           const uint32_t* list, uint64_t count, cudaStream_t stream)
{
    constexpr size_t smem = sort_composite_bytes<Key, THREADS, ITEMS, NC>();
    static const bool allowed =
        allow_dynamic_shared(sort_composite_kernel<Key, THREADS, ITEMS, NC>, smem);
    (void)allowed;
    sort_composite_kernel<Key, THREADS, ITEMS, NC>
        <<<unsigned(count), THREADS, smem, stream>>>(b, pass, fv, list);
    FPC_CUDA_CHECK_LAUNCH(sort_composite_kernel);
}

// ---- pixels of 2..kRankSort samples: ranked and composited in shared memory ---------------

/// The dynamic shared memory of a rank_composite_kernel block: the tile's keys, then (once
/// ranked) alpha and NC colours of every slot in rank order.
template <int NC> constexpr size_t rank_composite_bytes()
{
    constexpr size_t keys = kRankSpan * sizeof(uint64_t), staged = kRankSpan * (NC + 1) * 4;
    return keys > staged ? keys : staged;
}

/// Block t ranks the unsorted pixels of 2..kRankSort samples that start in tile t of the tile map
/// as rank_sort_kernel does, and composites and finishes them: every slot of a pixel loads the
/// alpha and colours of the sample of its rank into shared memory (gathered within the pixel's
/// few cache lines), then a thread per pixel composites them front to back (kDone). A pixel with
/// a volume, a NaN depth or two samples at one depth gets its order written, as the band sort
/// writes it, for classify_kernel's mode 1 and the general path. Where the band sort wrote the
/// order for two more passes over the band to read it through (mode 1, then the composite), each
/// sample is read once here.
template <int NC>
__global__ void __launch_bounds__(kRankThreads)
    rank_composite_kernel(BandView b, PassView pass, FinishView fv)
{
    extern __shared__ __align__(16) unsigned char smem[];
    uint64_t* s_key = reinterpret_cast<uint64_t*>(smem);
    float* staged = reinterpret_cast<float*>(smem); // [NC + 1][slot]: A, colours, once ranked
    __shared__ uint32_t s_seg[kRankSpan];
    __shared__ uint16_t s_at[kRankSpan];   // rank slot -> the sample's place in the tile
    __shared__ uint8_t s_plain[kRankSpan]; // at a pixel's first slot: its samples are points
                                           // at distinct depths

    const uint32_t t0 = blockIdx.x * kTile;
    const RankTile tile(b, blockIdx.x, t0);
    for (uint32_t j = threadIdx.x; j < kRankSpan; j += kRankThreads)
        s_plain[j] = 1;
    load_rank_tile(b, tile, t0, s_seg, s_key);
    for (uint32_t j = threadIdx.x; j < kRankSpan; j += kRankThreads) {
        const uint32_t seg = s_seg[j];
        if (!seg)
            continue;
        bool shared_depth = false;
        const uint32_t rank = rank_in_pixel<true>(s_key, j, seg, shared_depth);
        s_at[(seg >> 16) + rank] = uint16_t(j);
        if (shared_depth || not_a_point(s_key[j]))
            s_plain[seg >> 16] = 0;
    }
    __syncthreads(); // the keys are read before the slots hold their staged samples
    for (uint32_t r = threadIdx.x; r < kRankSpan; r += kRankThreads) {
        const uint32_t seg = s_seg[r]; // a rank slot's pixel is its place's
        if (!seg)
            continue;
        const uint32_t i = t0 + s_at[r];
        if (!s_plain[seg >> 16]) {
            b.order[t0 + r] = i;
            continue;
        }
        staged[r] = pass.alpha[i];
#pragma unroll
        for (int k = 0; k < NC; ++k)
            staged[(k + 1) * kRankSpan + r] = pass.col[k][i];
    }
    __syncthreads();
    for (int p = tile.first + int(threadIdx.x); p <= tile.last; p += kRankThreads) {
        // A pixel of 2 or more samples owns the slot it starts at when it is ranked (an empty
        // pixel starts where the next one does).
        const uint32_t first = b.off[p] - t0, n = b.off[p + 1] - t0 - first;
        if (n < 2 || !s_seg[first] || !s_plain[first])
            continue;
        FrontToBack<NC> sum;
        for (uint32_t r = first; r < first + n && !sum.done; ++r)
            sum.add(t0 + s_at[r], staged[r],
                    [&](int k) { return staged[(k + 1) * kRankSpan + r]; });
        b.flags[p] = kDone;
        sum.store(b, pass, fv, uint32_t(p));
    }
}

// ---- pixels of 33-128 samples: sorted in a warp's registers and composited there ----------

constexpr uint32_t kWarpCompositeMax = kDeepPassStep;
static_assert(kWarpCompositeMax == kWarpSortMax, "the warp-sorted bins are one deep-pass step");

/// The depths of the step of slots place * kWalkItems + j of the pixel [s, s + n) (+Inf past
/// n) and those slots in pos, for sort_step_network; whether this lane's samples are points
/// (ZBack not beyond Z: a volume, or a NaN depth, is not).
__device__ __forceinline__ bool load_step_depths(const BandView& b, uint32_t s, uint32_t n,
                                                 uint32_t place, float (&z)[kWalkItems],
                                                 uint32_t (&pos)[kWalkItems])
{
    bool points = true;
#pragma unroll
    for (int j = 0; j < kWalkItems; ++j) {
        pos[j] = place * kWalkItems + uint32_t(j);
        z[j] = pos[j] < n ? b.z[s + pos[j]] : INFINITY;
        if (pos[j] < n)
            points = points && (b.zback ? b.zback[s + pos[j]] : z[j]) <= z[j];
    }
    return points;
}

/// A warp per listed pixel of kRankSort + 1 to kWarpSortMax samples: sorts its depths in
/// registers as the deep pass sorts a step (sort_step_by_depth) and, when they are points at
/// rising depths, loads its alpha and colours in that order from the cache lines just read and
/// composites it there (fold_step_into, the PPC walk's arithmetic) and finishes it (kDone). Any
/// other (a volume, a NaN depth, two samples at one depth) gets its order written by the band
/// sort's network (warp_sort_pixel_order, by the full key) for classify_kernel's mode 1 and the
/// general path.
template <class Key, int NC>
__global__ void __launch_bounds__(kWarpSortThreads)
    warp_sort_composite_kernel(BandView b, PassView pass, FinishView fv, const uint32_t* list,
                               uint32_t count)
{
    constexpr int kC = NC > 0 ? NC : 1;
    const uint32_t warp = (blockIdx.x * blockDim.x + threadIdx.x) / 32;
    const uint32_t lane = threadIdx.x & 31u;
    if (warp >= count)
        return;
    const uint32_t p = list[warp];
    const uint32_t s = b.off[p], n = b.off[p + 1] - s;
    float z[kWalkItems];
    uint32_t pos[kWalkItems];
    if (__all_sync(0xffffffffu, load_step_depths(b, s, n, lane, z, pos))) {
        sort_step_by_depth(lane, z, pos, n);
        if (rises_strictly(lane, z, n, 0.0f, true)) {
            float a[kWalkItems], col[kC][kWalkItems];
            uint32_t idx[kWalkItems];
            load_step_at<NC>(pass, s, n, pos, idx, a, col);
            FrontToBack<NC> sum;
            fold_step_into<NC>(lane, a, col, idx, sum);
            if (lane == 0) {
                b.flags[p] = kDone;
                sum.store(b, pass, fv, p);
            }
            return;
        }
    }
    warp_sort_pixel_order<Key, kWarpCompositeMax / 32>(b, lane, s, n);
}

/// Pixels of at most this many samples share a warp with another (pair_sort_composite_kernel).
constexpr uint32_t kPairCompositeMax = kWarpCompositeMax / 2;
constexpr int kPairSortBins = 2;
static_assert(bin_floor(kPairSortBins) == kPairCompositeMax, "bins (32, 48] and (48, 64]");

/// Whether the depths z of a half-warp's 64 slots (lane & 15 its place), in order, rise strictly
/// among its first n; the same on every lane of the half (rises_strictly, for a group of 16).
__device__ __forceinline__ bool half_rises_strictly(uint32_t lane, const float (&z)[kWalkItems],
                                                    uint32_t n)
{
    const uint32_t mask = group_mask<16>(lane);
    const float prev_last = __shfl_up_sync(0xffffffffu, z[kWalkItems - 1], 1);
    float prev = (lane & 15u) == 0 ? 0.0f : prev_last;
    bool rising = true;
#pragma unroll
    for (int j = 0; j < kWalkItems; ++j) {
        const uint32_t e = (lane & 15u) * kWalkItems + uint32_t(j);
        if (e < n)
            rising = rising && (e == 0 || prev < z[j]); // NaN never rises
        prev = z[j];
    }
    return (__ballot_sync(0xffffffffu, rising) & mask) == mask;
}

/// Two listed pixels of kRankSort + 1 to kPairCompositeMax samples a warp, a half each: as
/// warp_sort_composite_kernel, but each half sorts its pixel's 64 slots (sort_step_network<64>,
/// whose partners lie within 8 lanes) and folds them over its 16 lanes (fold_walk_step with
/// groups of 16), where a warp per pixel sorted and folded 128 slots for at most 64 samples. The
/// pixels it cannot finish get their order written by the whole warp, one after the other.
template <class Key, int NC>
__global__ void __launch_bounds__(kWarpSortThreads)
    pair_sort_composite_kernel(BandView b, PassView pass, FinishView fv, const uint32_t* list,
                               uint32_t count)
{
    constexpr int kC = NC > 0 ? NC : 1;
    const uint32_t lane = threadIdx.x & 31u, half = lane >> 4, place = lane & 15u;
    const uint32_t first = (blockIdx.x * blockDim.x + threadIdx.x) / 32u * 2u;
    if (first >= count)
        return; // the whole warp
    const uint32_t k = first + half;
    const uint32_t p = k < count ? list[k] : 0u;
    const uint32_t s = k < count ? b.off[p] : 0u, n = k < count ? b.off[p + 1] - s : 0u;
    float z[kWalkItems];
    uint32_t pos[kWalkItems];
    const bool my_points = load_step_depths(b, s, n, place, z, pos);
    const uint32_t mask = group_mask<16>(lane);
    const bool points = (__ballot_sync(0xffffffffu, my_points) & mask) == mask;
    sort_step_network<64>(place, z, pos);
    const bool rising = half_rises_strictly(lane, z, n); // every lane: its shuffles span the warp
    const bool plain = k < count && points && rising;
    float a[kWalkItems], col[kC][kWalkItems];
    uint32_t idx[kWalkItems];
    load_step_at<NC>(pass, s, plain ? n : 0u, pos, idx, a, col); // none for a pixel left
    FrontToBack<NC> sum;
    uint32_t front;
    fold_walk_step<NC, true, 16>(lane, a, col, idx, true, sum.t, sum.c, front);
    sum.found = front;
    if (plain && place == 0) {
        b.flags[p] = kDone;
        sum.store(b, pass, fv, p);
    }
    // The pixels left, by the whole warp (its network's shuffles span it).
    const uint32_t left = __ballot_sync(0xffffffffu, k < count && !plain && place == 0);
    for (uint32_t h = 0; h < 2; ++h)
        if (left & (1u << (16 * h)))
            warp_sort_pixel_order<Key, kPairCompositeMax / 32>(
                b, lane, __shfl_sync(0xffffffffu, s, int(16 * h)),
                __shfl_sync(0xffffffffu, n, int(16 * h)));
}

/// Ranks and composites the unsorted pixels of 2..kRankSort samples (rank_composite_kernel), under
/// the one pass's conditions; the tile map is written.
template <int NC>
void rank_composite(const BandView& b, const PassView& pass, const FinishView& fv,
                    cudaStream_t stream)
{
    constexpr size_t smem = rank_composite_bytes<NC>();
    static const bool allowed = allow_dynamic_shared(rank_composite_kernel<NC>, smem);
    (void)allowed;
    const unsigned tiles = unsigned((uint64_t(b.nsamp) + kTile - 1) / kTile);
    rank_composite_kernel<NC><<<tiles, kRankThreads, smem, stream>>>(b, pass, fv);
    FPC_CUDA_CHECK_LAUNCH(rank_composite_kernel);
}

/// Sorts and composites the unsorted pixels of plan's warp-sorted bins
/// (warp_sort_composite_kernel), under the one pass's conditions.
template <int NC>
void sort_composite_warp_bins(const BandView& b, const SortPlan& plan, const PassView& pass,
                              const FinishView& fv, cudaStream_t stream)
{
    constexpr unsigned kWarps = kWarpSortThreads / 32;
    for (int bin = 0; bin < kWarpSortBins; ++bin) {
        const uint64_t count = plan.bin_count[bin];
        if (count == 0)
            continue;
        with_radix_key(b, [&](auto key) {
            using Key = decltype(key);
            const uint32_t* list = plan.bin_list[bin];
            if (bin < kPairSortBins) {
                const unsigned blocks = unsigned((count + 2 * kWarps - 1) / (2 * kWarps));
                pair_sort_composite_kernel<Key, NC>
                    <<<blocks, kWarpSortThreads, 0, stream>>>(b, pass, fv, list, uint32_t(count));
                FPC_CUDA_CHECK_LAUNCH(pair_sort_composite_kernel);
            } else {
                const unsigned blocks = unsigned((count + kWarps - 1) / kWarps);
                warp_sort_composite_kernel<Key, NC>
                    <<<blocks, kWarpSortThreads, 0, stream>>>(b, pass, fv, list, uint32_t(count));
                FPC_CUDA_CHECK_LAUNCH(warp_sort_composite_kernel);
            }
        });
    }
}

/// Moves from `from` to `to` the unsorted pixels of 2..kWarpSortMax samples (the ranked ones and
/// the warp-sorted bins'); returns the pixels moved.
inline uint64_t take_rank_and_warp_bins(SortPlan& from, SortPlan& to)
{
    uint64_t pixels = to.rank_pixels = std::exchange(from.rank_pixels, 0);
    for (int bin = 0; bin < kWarpSortBins; ++bin) {
        to.bin_count[bin] = std::exchange(from.bin_count[bin], 0);
        to.bin_list[bin] = from.bin_list[bin];
        pixels += to.bin_count[bin];
    }
    return pixels;
}

/// Moves from `from` to `to` the block-sorted bins whose sort_composite_kernel at NC colours
/// (64-bit keys with ZBack) takes at most max_shared bytes of shared memory, its own arrays
/// (under 1 KiB) counted; returns the pixels moved.
template <int NC>
uint64_t take_sort_composite_bins(SortPlan& from, SortPlan& to, bool zback, size_t max_shared)
{
    uint64_t pixels = 0;
    for_each_block_bin([&](auto bin) {
        using Bin = decltype(bin);
        const size_t bytes =
            1024 + (zback ? sort_composite_bytes<uint64_t, Bin::kThreads, Bin::kItems, NC>()
                          : sort_composite_bytes<uint32_t, Bin::kThreads, Bin::kItems, NC>());
        if (bytes > max_shared)
            return;
        to.bin_count[Bin::kBin] = std::exchange(from.bin_count[Bin::kBin], 0);
        to.bin_list[Bin::kBin] = from.bin_list[Bin::kBin];
        pixels += to.bin_count[Bin::kBin];
    });
    return pixels;
}

/// Sorts and composites the unsorted pixels of plan's block-sorted bins (sort_composite_kernel),
/// under the one pass's conditions (pass is the image's only one, the options the defaults).
template <int NC>
void sort_composite_block_bins(const BandView& b, const SortPlan& plan, const PassView& pass,
                               const FinishView& fv, cudaStream_t stream)
{
    for_each_block_bin([&](auto bin) {
        using Bin = decltype(bin);
        const uint64_t count = plan.bin_count[Bin::kBin];
        if (count == 0)
            return;
        with_radix_key(b, [&](auto key) {
            launch_sort_composite<decltype(key), Bin::kThreads, Bin::kItems, NC>(
                b, pass, fv, plan.bin_list[Bin::kBin], count, stream);
        });
    });
}

} // namespace detail
} // namespace cuda
FPC_NAMESPACE_END
