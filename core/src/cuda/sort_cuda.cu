// Sorting unsorted pixels: binned by sample count (measured against CUB's segmented sort and a
// global radix sort: see docs/PERFORMANCE.md, "GPU").
#include "cuda/cuda_check_pvt.cuh"
#include "cuda/pixel_sort_pvt.cuh"
#include "cuda/rank_pvt.cuh"
#include "cuda/sort_pvt.cuh"
#include "cuda/workspace_pvt.cuh"

#include <cub/device/device_radix_sort.cuh>
#include <cub/device/device_scan.cuh>

#include <algorithm>

FPC_NAMESPACE_BEGIN
namespace cuda {
namespace detail {
namespace {

// ---- the shallowest pixels: ranks in shared memory ---------------------------------------

/// Block t owns the unsorted pixels of 2..kRankSort samples that start in tile t of the tile
/// map (RankTile). Every sample of them counts the samples of its pixel that sort before it
/// (rank_in_pixel) and writes itself at that rank: n compares per sample in shared memory, one
/// read of the keys and one write of the order from global memory. The tile map gives the block
/// its pixels: a search of the offsets by one thread, two chains of ~log2(npix) dependent loads
/// while the block waited, kept an H100 at 0.67 TB/s in this kernel.
__global__ void __launch_bounds__(kRankThreads) rank_sort_kernel(BandView b)
{
    __shared__ uint64_t s_key[kRankSpan];
    __shared__ uint32_t s_seg[kRankSpan];

    const uint32_t t0 = blockIdx.x * kTile;
    load_rank_tile(b, RankTile(b, blockIdx.x, t0), t0, s_seg, s_key);
    for (uint32_t j = threadIdx.x; j < kRankSpan; j += kRankThreads) {
        const uint32_t seg = s_seg[j];
        if (!seg)
            continue;
        bool unused = false;
        b.order[t0 + (seg >> 16) + rank_in_pixel<false>(s_key, j, seg, unused)] = t0 + j;
    }
}

// ---- pixels of 129-8192 samples: one block per pixel, radix-sorted in shared memory ------

/// One block sorts one listed pixel of at most THREADS * ITEMS samples (sort_pixel_keys) and
/// writes its order.
template <class Key, int THREADS, int ITEMS>
__global__ void __launch_bounds__(THREADS) pixel_radix_sort_kernel(BandView b, const uint32_t* list)
{
    extern __shared__ __align__(16) unsigned char smem[];
    auto& temp = *reinterpret_cast<typename PixelSort<Key, THREADS, ITEMS>::TempStorage*>(smem);
    const int p = int(list[blockIdx.x]);
    const uint32_t base = b.off[p];
    const uint32_t n = b.off[p + 1] - base;
    Key keys[ITEMS];
    uint16_t pos[ITEMS];
    if (!sort_pixel_keys<Key, THREADS, ITEMS>(b, base, n, temp, keys, pos)) {
        for (uint32_t j = threadIdx.x; j < n; j += THREADS)
            b.order[base + j] = base + j;
        return;
    }
#pragma unroll
    for (int k = 0; k < ITEMS; ++k) {
        const uint32_t j = uint32_t(k) * THREADS + threadIdx.x;
        if (j < n)
            b.order[base + j] = base + pos[k];
    }
}

template <class Key, int THREADS, int ITEMS>
void launch_pixel_sort(const BandView& b, const uint32_t* list, uint64_t count, cudaStream_t stream)
{
    const size_t smem = sizeof(typename PixelSort<Key, THREADS, ITEMS>::TempStorage);
    static const bool allowed =
        allow_dynamic_shared(pixel_radix_sort_kernel<Key, THREADS, ITEMS>, smem);
    (void)allowed;
    pixel_radix_sort_kernel<Key, THREADS, ITEMS>
        <<<unsigned(count), THREADS, smem, stream>>>(b, list);
    FPC_CUDA_CHECK_LAUNCH(pixel_radix_sort_kernel);
}

// ---- pixels of 33-128 samples: one warp per pixel, bitonic in registers --------------------

/// One warp sorts one listed pixel of at most 32 * ITEMS samples and writes its order
/// (warp_sort_pixel_order).
template <class Key, int ITEMS>
__global__ void __launch_bounds__(kWarpSortThreads)
    pixel_warp_sort_kernel(BandView b, const uint32_t* list, uint32_t count)
{
    const uint32_t warp = (blockIdx.x * blockDim.x + threadIdx.x) / 32;
    if (warp >= count)
        return;
    const int p = int(list[warp]);
    const uint32_t base = b.off[p];
    warp_sort_pixel_order<Key, ITEMS>(b, threadIdx.x & 31u, base, b.off[p + 1] - base);
}

/// Sorts the pixels of bin K with a warp each.
template <int K, class Key, int ITEMS>
void warp_sort_bin_pixels(const BandView& b, const SortPlan& plan, cudaStream_t stream)
{
    static_assert(32 * ITEMS >= int(bin_floor(K + 1)), "a warp holds the bin's pixels");
    const uint64_t count = plan.bin_count[K];
    if (count == 0)
        return;
    constexpr unsigned kWarps = kWarpSortThreads / 32;
    pixel_warp_sort_kernel<Key, ITEMS>
        <<<unsigned((count + kWarps - 1) / kWarps), kWarpSortThreads, 0, stream>>>(
            b, plan.bin_list[K], uint32_t(count));
    FPC_CUDA_CHECK_LAUNCH(pixel_warp_sort_kernel);
}

/// The warp- and block-sorted bins, (32, 48] up to (6144, 8192].
template <class Key>
void run_pixel_sorts(const BandView& b, const SortPlan& plan, cudaStream_t stream)
{
    static_assert(kWarpSortBins == 4, "four warp-sorted bins, then for_each_block_bin's");
    warp_sort_bin_pixels<0, Key, 2>(b, plan, stream);
    warp_sort_bin_pixels<1, Key, 2>(b, plan, stream);
    warp_sort_bin_pixels<2, Key, 4>(b, plan, stream);
    warp_sort_bin_pixels<3, Key, 4>(b, plan, stream);
    for_each_block_bin([&](auto bin) {
        using Bin = decltype(bin);
        if (plan.bin_count[Bin::kBin] > 0)
            launch_pixel_sort<Key, Bin::kThreads, Bin::kItems>(b, plan.bin_list[Bin::kBin],
                                                               plan.bin_count[Bin::kBin], stream);
    });
}

// ---- large pixels: device-wide radix sorts of a compacted copy ----------------------------
//
// CUB's segmented sort gives each segment one block, so a band whose one unsorted pixel held
// 100,000 samples sorted it on one multiprocessor (about 1.7 ms on an H200). Instead the large
// pixels' samples are copied out together and radix-sorted across the whole device, stably, so
// that a pixel's samples end in (Z, ZBack, stored position) order, as the other sorts leave
// them. Without ZBack the key is (pixel's place in the list, Z) and one sort does it; with ZBack
// the depth key fills 64 bits, and a second stable sort, by the pixel's place, follows when there
// is more than one pixel. At 20,000 samples a CUB sort is latency (H100: its onesweep passes of
// 4 blocks take 9-10 us each), so every sort and pass left out counts.

/// CUB's SM90 radix-sort tuning with onesweep tiles of 256 threads and 8 nominal items (4 of a
/// 64-bit key) in place of 384 and 30: a pass over 20,000 keys then takes 20 blocks, not 4, and
/// 7.4 us in place of 9.7 (H200; the rest of a pass is its launch and look-back).
/// CUB's tuning takes a policy hub as DispatchRadixSort's last parameter; this one reuses CUB's
/// own SM90 policies (cub::detail, so tied to the CCCL of the CUDA toolkit it builds with) and
/// changes the onesweep tile alone. Those types are checked against CCCL 3.0 (CUDA 13.0) only:
/// with another CCCL the sorts take CUB's own tiles (sort_pairs) rather than risk the build.
#if CCCL_MAJOR_VERSION == 3 && CCCL_MINOR_VERSION == 0
#define FPC_SMALL_TILE_SORT 1
template <class Key, class Value, class Offset> struct SmallTileSortPolicies {
    using Tuned = cub::detail::radix::policy_hub<Key, Value, Offset>;
    struct Policy900
        : cub::ChainedPolicy<900, Policy900, Policy900>,
          Tuned::template OnesweepSmallKeyTunedPolicy<cub::detail::radix::sm90_small_key_tuning<
              sizeof(Key), sizeof(Value), sizeof(Offset)>> {
        using OnesweepPolicy = cub::AgentRadixSortOnesweepPolicy<
            256, 8, Key, 1, cub::RADIX_RANK_MATCH_EARLY_COUNTS_ANY, cub::BLOCK_SCAN_RAKING_MEMOIZE,
            cub::RADIX_SORT_STORE_DIRECT, 8>;
    };
    using MaxPolicy = Policy900;
};

/// Keys past which the large pixels' sorts take CUB's own tiles.
constexpr uint64_t kSmallTileSortMax = uint64_t(1) << 20;
#else
#define FPC_SMALL_TILE_SORT 0
#endif

/// cub::DeviceRadixSort::SortPairs over n items, with small tiles up to kSmallTileSortMax.
template <class Key>
cudaError_t sort_pairs(void* temp, size_t& bytes, Key* keys_in, Key* keys_out, uint32_t* values_in,
                       uint32_t* values_out, uint64_t n, int begin_bit, int end_bit,
                       cudaStream_t stream = nullptr)
{
#if FPC_SMALL_TILE_SORT
    if (n <= kSmallTileSortMax) {
        using Offset = uint32_t;
        cub::DoubleBuffer<Key> keys(keys_in, keys_out);
        cub::DoubleBuffer<uint32_t> values(values_in, values_out);
        return cub::DispatchRadixSort<
            cub::SortOrder::Ascending, Key, uint32_t, Offset, cub::detail::identity_decomposer_t,
            SmallTileSortPolicies<Key, uint32_t, Offset>>::Dispatch(temp, bytes, keys, values,
                                                                    Offset(n), begin_bit, end_bit,
                                                                    false, stream);
    }
#endif
    return cub::DeviceRadixSort::SortPairs(temp, bytes, keys_in, keys_out, values_in, values_out,
                                           int64_t(n), begin_bit, end_bit, stream);
}

/// Whether the large pixels need the second sort, by their place in the list.
bool sorts_by_owner(const BandView& b, const SortPlan& plan)
{
    return b.zback && plan.bin_count[kSortBins - 1] > 1;
}

/// Bits of the list indices below count: the pixel's share of a key.
int index_bits(uint64_t count)
{
    int bits = 0;
    while (bits < 32 && (uint64_t(1) << bits) < count)
        ++bits;
    return bits;
}

__global__ void big_count_kernel(BandView b, const uint32_t* list, uint32_t count, uint32_t* sizes)
{
    const uint32_t k = blockIdx.x * blockDim.x + threadIdx.x;
    if (k < count)
        sizes[k] = b.off[list[k] + 1] - b.off[list[k]];
    else if (k == count)
        sizes[k] = 0;
}

/// The listed pixel whose samples hold place k of the copy: the last o with boff[o] <= k.
__device__ __forceinline__ uint32_t big_owner(const uint32_t* boff, uint32_t count, uint32_t k)
{
    uint32_t lo = 0, hi = count; // boff[lo] <= k < boff[hi]
    while (hi - lo > 1) {
        const uint32_t mid = (lo + hi) / 2;
        if (boff[mid] <= k)
            lo = mid;
        else
            hi = mid;
    }
    return lo;
}

/// A thread per place k of the copy, of the listed pixel o that holds it: the sort key of the
/// pixel's sample there and k as the value; with ZBack the key is the sample's depth key and o
/// goes to owners (when there is more than one pixel), without it the key is (o, Z). A block per
/// pixel was bound by one multiprocessor's loads (H100: 36 us for one pixel of 20,000 samples,
/// where the whole 1M chunk's other kernels took 20 us).
__global__ void big_fill_kernel(BandView b, const uint32_t* list, const uint32_t* boff,
                                uint32_t count, uint32_t n, uint64_t* keys, uint32_t* places,
                                uint32_t* owners)
{
    const uint32_t k = blockIdx.x * blockDim.x + threadIdx.x;
    if (k >= n)
        return;
    const uint32_t o = big_owner(boff, count, k);
    const uint64_t key = sample_key(b, b.off[list[o]] + (k - boff[o]));
    // Without ZBack a key's low half repeats its high half (depth_key(z, z)).
    keys[k] = b.zback ? key : (uint64_t(o) << 32) | (key >> 32);
    places[k] = k;
    if (owners)
        owners[k] = o;
}

/// The list index of each sample in depth order: the second sort's keys.
__global__ void big_owner_keys_kernel(const uint32_t* places, const uint32_t* owners, uint32_t n,
                                      uint32_t* owner_keys)
{
    const uint32_t k = blockIdx.x * blockDim.x + threadIdx.x;
    if (k < n)
        owner_keys[k] = owners[places[k]];
}

/// A thread per place k of the copy, now in depth order within each listed pixel o's range
/// [boff[o], boff[o + 1]): the pixel's order there as stored indices (a place boff[o] + j of the
/// copy is stored index off + j).
__global__ void big_scatter_kernel(BandView b, const uint32_t* list, const uint32_t* boff,
                                   uint32_t count, uint32_t n, const uint32_t* places)
{
    const uint32_t k = blockIdx.x * blockDim.x + threadIdx.x;
    if (k >= n)
        return;
    const uint32_t o = big_owner(boff, count, k), base = b.off[list[o]];
    b.order[base + (k - boff[o])] = base + (places[k] - boff[o]);
}

/// Buffers of the large-pixel sort. The one routine both sizes and carves the workspace.
struct SortBuffers {
    uint32_t* sizes = nullptr;
    uint32_t* boff = nullptr;
    uint64_t* keys_in = nullptr;
    uint64_t* keys_out = nullptr;
    uint32_t* places_in = nullptr;
    uint32_t* places_out = nullptr;
    uint32_t* owners = nullptr;         ///< only when sorts_by_owner
    uint32_t* owner_keys_in = nullptr;  ///< only when sorts_by_owner
    uint32_t* owner_keys_out = nullptr; ///< only when sorts_by_owner
    void* temp = nullptr;
    size_t temp_bytes = 0;
};

SortBuffers sort_layout(const BandView& b, const SortPlan& plan, void* base, size_t* total)
{
    Layout layout(base);
    SortBuffers buf;
    const uint64_t nbig = plan.bin_count[kSortBins - 1];
    if (nbig > 0) {
        const uint64_t n = plan.big_samples;
        buf.sizes = layout.take<uint32_t>(nbig + 1);
        buf.boff = layout.take<uint32_t>(nbig + 1);
        buf.keys_in = layout.take<uint64_t>(n);
        buf.keys_out = layout.take<uint64_t>(n);
        buf.places_in = layout.take<uint32_t>(n);
        buf.places_out = layout.take<uint32_t>(n);
        size_t scan_bytes = 0, depth_bytes = 0, owner_bytes = 0;
        FPC_CUDA_CHECK(cub::DeviceScan::ExclusiveSum(nullptr, scan_bytes, buf.sizes, buf.boff,
                                                     int64_t(nbig + 1)));
        FPC_CUDA_CHECK(sort_pairs(nullptr, depth_bytes, buf.keys_in, buf.keys_out, buf.places_in,
                                  buf.places_out, n, 0, 64));
        if (sorts_by_owner(b, plan)) {
            buf.owners = layout.take<uint32_t>(n);
            buf.owner_keys_in = layout.take<uint32_t>(n);
            buf.owner_keys_out = layout.take<uint32_t>(n);
            FPC_CUDA_CHECK(sort_pairs(nullptr, owner_bytes, buf.owner_keys_in, buf.owner_keys_out,
                                      buf.places_out, buf.places_in, n, 0, index_bits(nbig)));
        }
        buf.temp_bytes = std::max(scan_bytes, std::max(depth_bytes, owner_bytes));
        buf.temp = layout.take_bytes(buf.temp_bytes);
    }
    *total = layout.size();
    return buf;
}

/// The large pixels' sort (the last bin): copy, sort by (pixel, depth) or by depth and then by
/// pixel, write the order.
void sort_big_pixels(const BandView& b, const SortPlan& plan, const SortBuffers& buf,
                     cudaStream_t stream)
{
    const uint64_t nbig = plan.bin_count[kSortBins - 1];
    const uint64_t n = plan.big_samples;
    const uint32_t* list = plan.bin_list[kSortBins - 1];
    big_count_kernel<<<unsigned((nbig + 1 + 255) / 256), 256, 0, stream>>>(b, list, uint32_t(nbig),
                                                                           buf.sizes);
    FPC_CUDA_CHECK_LAUNCH(big_count_kernel);
    size_t bytes = buf.temp_bytes;
    FPC_CUDA_CHECK(cub::DeviceScan::ExclusiveSum(buf.temp, bytes, buf.sizes, buf.boff,
                                                 int64_t(nbig + 1), stream));
    const unsigned blocks = unsigned((n + 255) / 256);
    big_fill_kernel<<<blocks, 256, 0, stream>>>(b, list, buf.boff, uint32_t(nbig), uint32_t(n),
                                                buf.keys_in, buf.places_in, buf.owners);
    FPC_CUDA_CHECK_LAUNCH(big_fill_kernel);
    bytes = buf.temp_bytes;
    const int end_bit = b.zback ? 64 : 32 + index_bits(nbig);
    FPC_CUDA_CHECK(sort_pairs(buf.temp, bytes, buf.keys_in, buf.keys_out, buf.places_in,
                              buf.places_out, n, 0, end_bit, stream));
    const uint32_t* sorted = buf.places_out;
    if (sorts_by_owner(b, plan)) {
        big_owner_keys_kernel<<<blocks, 256, 0, stream>>>(buf.places_out, buf.owners, uint32_t(n),
                                                          buf.owner_keys_in);
        FPC_CUDA_CHECK_LAUNCH(big_owner_keys_kernel);
        bytes = buf.temp_bytes;
        FPC_CUDA_CHECK(sort_pairs(buf.temp, bytes, buf.owner_keys_in, buf.owner_keys_out,
                                  buf.places_out, buf.places_in, n, 0, index_bits(nbig), stream));
        sorted = buf.places_in;
    }
    big_scatter_kernel<<<blocks, 256, 0, stream>>>(b, list, buf.boff, uint32_t(nbig), uint32_t(n),
                                                   sorted);
    FPC_CUDA_CHECK_LAUNCH(big_scatter_kernel);
}

} // namespace

size_t sort_workspace_bytes(const BandView& b, const SortPlan& plan)
{
    size_t total = 0;
    sort_layout(b, plan, nullptr, &total);
    return total;
}

void run_sort(const BandView& b, const SortPlan& plan, void* workspace, cudaStream_t stream)
{
    if (plan.rank_pixels > 0) {
        const unsigned tiles = unsigned((uint64_t(b.nsamp) + kTile - 1) / kTile);
        rank_sort_kernel<<<tiles, kRankThreads, 0, stream>>>(b);
        FPC_CUDA_CHECK_LAUNCH(rank_sort_kernel);
    }
    size_t total = 0;
    const SortBuffers buf = sort_layout(b, plan, workspace, &total);
    with_radix_key(b, [&](auto key) { run_pixel_sorts<decltype(key)>(b, plan, stream); });
    if (plan.bin_count[kSortBins - 1] > 0)
        sort_big_pixels(b, plan, buf, stream);
}

} // namespace detail
} // namespace cuda
FPC_NAMESPACE_END
