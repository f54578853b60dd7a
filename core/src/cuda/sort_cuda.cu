// Sorting unsorted pixels: binned by sample count (measured against CUB's segmented sort and a
// global radix sort: see docs/PERFORMANCE.md, "GPU").
#include "cuda/cuda_check_pvt.cuh"
#include "cuda/sort_pvt.cuh"
#include "cuda/workspace_pvt.cuh"

#include <cub/block/block_merge_sort.cuh>
#include <cub/device/device_scan.cuh>
#include <cub/device/device_segmented_sort.cuh>

#include <climits>

FPC_NAMESPACE_BEGIN
namespace cuda {
namespace detail {
namespace {

// ---- keys -------------------------------------------------------------------------------

/// A sample of a tile of small pixels: pixel first, then (Z, ZBack), then stored index (which
/// makes every key distinct, so the sort is stable by construction).
struct TileKey {
    uint32_t pixel;
    uint32_t idx;
    uint64_t zkey;
};
struct TileKeyLess {
    __device__ __forceinline__ bool operator()(const TileKey& a, const TileKey& b) const
    {
        if (a.pixel != b.pixel)
            return a.pixel < b.pixel;
        if (a.zkey != b.zkey)
            return a.zkey < b.zkey;
        return a.idx < b.idx;
    }
};

/// A sample of one pixel: (Z, ZBack), then stored index.
struct PixelKey {
    uint64_t zkey;
    uint32_t idx;
};
struct PixelKeyLess {
    __device__ __forceinline__ bool operator()(const PixelKey& a, const PixelKey& b) const
    {
        return a.zkey != b.zkey ? a.zkey < b.zkey : a.idx < b.idx;
    }
};

__device__ __forceinline__ uint64_t sample_key(const BandView& b, uint32_t i)
{
    const float z = b.z[i];
    return depth_key(z, zback_of(b, i, z));
}

// ---- small pixels: tiles of kSmallSort samples -------------------------------------------

constexpr int kTileThreads = 256;
constexpr int kTileItems = 8; // capacity 2048 = 2 * kSmallSort (see below)
static_assert(kTileThreads * kTileItems >= 2 * int(kSmallSort), "tile capacity");

/// Tile t owns the unsorted pixels of 2..kSmallSort samples that start in samples
/// [t*kSmallSort, (t+1)*kSmallSort). They span less than 2*kSmallSort samples, and only whole
/// small pixels lie between them, so one block sorts them all at once by (pixel, Z, ZBack, index).
/// The other pixels in that span keep their order (their key is (pixel, 0, index)).
__global__ void __launch_bounds__(kTileThreads) tile_sort_kernel(BandView b)
{
    using Sort = cub::BlockMergeSort<TileKey, kTileThreads, kTileItems>;
    __shared__ typename Sort::TempStorage temp;
    __shared__ int s_pa, s_pb;
    __shared__ unsigned int s_r0, s_r1;

    const uint32_t t0 = blockIdx.x * kSmallSort;
    const uint32_t t1 = min(b.nsamp, t0 + kSmallSort);
    if (threadIdx.x == 0) {
        // First pixel starting at or after t0, and last pixel starting before t1.
        int lo = 0, hi = b.npix;
        while (lo < hi) {
            const int mid = (lo + hi) / 2;
            if (b.off[mid] >= t0)
                hi = mid;
            else
                lo = mid + 1;
        }
        s_pa = lo;
        lo = s_pa, hi = b.npix;
        while (lo < hi) {
            const int mid = (lo + hi) / 2;
            if (b.off[mid] >= t1)
                hi = mid;
            else
                lo = mid + 1;
        }
        s_pb = lo - 1;
        s_r0 = UINT_MAX;
        s_r1 = 0;
    }
    __syncthreads();
    const int pa = s_pa, pb = s_pb;
    for (int p = pa + int(threadIdx.x); p <= pb; p += kTileThreads) {
        const uint32_t s = b.off[p], e = b.off[p + 1];
        if (e - s >= 2 && e - s <= kSmallSort && (b.flags[p] & kUnsorted)) {
            atomicMin(&s_r0, s);
            atomicMax(&s_r1, e);
        }
    }
    __syncthreads();
    const uint32_t r0 = s_r0, r1 = s_r1;
    if (r0 == UINT_MAX)
        return; // uniform: no small unsorted pixel starts in this tile

    TileKey keys[kTileItems];
    const uint32_t i0 = r0 + threadIdx.x * kTileItems;
    int p = i0 < r1 ? find_pixel(b.off, pa, pb, i0) : pb;
#pragma unroll
    for (int k = 0; k < kTileItems; ++k) {
        const uint32_t i = i0 + k;
        if (i >= r1) {
            keys[k] = TileKey{UINT_MAX, UINT_MAX, ~0ull};
            continue;
        }
        if (b.off[p + 1] <= i)
            p = find_pixel(b.off, p + 1, pb, i);
        const uint32_t n = b.off[p + 1] - b.off[p];
        const bool mine = n <= kSmallSort && (b.flags[p] & kUnsorted);
        keys[k] = TileKey{uint32_t(p), i, mine ? sample_key(b, i) : 0ull};
    }
    Sort(temp).Sort(keys, TileKeyLess());
#pragma unroll
    for (int k = 0; k < kTileItems; ++k) {
        const uint32_t pos = r0 + threadIdx.x * kTileItems + k;
        if (pos < r1)
            b.order[pos] = keys[k].idx; // whole pixels: sorted rank k sits at position r0 + k
    }
}

// ---- medium pixels: one block per pixel ---------------------------------------------------

template <int THREADS, int ITEMS>
__global__ void __launch_bounds__(THREADS) pixel_sort_kernel(BandView b, const uint32_t* list)
{
    using Sort = cub::BlockMergeSort<PixelKey, THREADS, ITEMS>;
    extern __shared__ __align__(16) unsigned char smem[];
    auto& temp = *reinterpret_cast<typename Sort::TempStorage*>(smem);

    const int p = int(list[blockIdx.x]);
    const uint32_t base = b.off[p];
    const uint32_t n = b.off[p + 1] - base;
    PixelKey keys[ITEMS];
#pragma unroll
    for (int k = 0; k < ITEMS; ++k) {
        const uint32_t j = threadIdx.x * ITEMS + k;
        keys[k] = j < n ? PixelKey{sample_key(b, base + j), base + j} : PixelKey{~0ull, UINT_MAX};
    }
    Sort(temp).Sort(keys, PixelKeyLess());
#pragma unroll
    for (int k = 0; k < ITEMS; ++k) {
        const uint32_t j = threadIdx.x * ITEMS + k;
        if (j < n)
            b.order[base + j] = keys[k].idx;
    }
}

template <int THREADS, int ITEMS>
void launch_pixel_sort(const BandView& b, const uint32_t* list, uint64_t count, cudaStream_t stream)
{
    using Sort = cub::BlockMergeSort<PixelKey, THREADS, ITEMS>;
    const size_t smem = sizeof(typename Sort::TempStorage);
    // Once per process (the attribute belongs to the function); thread-safe static init.
    static const bool configured = [smem] {
        FPC_CUDA_CHECK(cudaFuncSetAttribute(pixel_sort_kernel<THREADS, ITEMS>,
                                            cudaFuncAttributeMaxDynamicSharedMemorySize,
                                            int(smem)));
        return true;
    }();
    (void)configured;
    pixel_sort_kernel<THREADS, ITEMS><<<unsigned(count), THREADS, smem, stream>>>(b, list);
    FPC_CUDA_CHECK_LAUNCH(pixel_sort_kernel);
}

// ---- large pixels: CUB segmented sort on a compacted copy ----------------------------------

__global__ void big_count_kernel(BandView b, const uint32_t* list, uint32_t count, uint32_t* sizes)
{
    const uint32_t k = blockIdx.x * blockDim.x + threadIdx.x;
    if (k < count)
        sizes[k] = b.off[list[k] + 1] - b.off[list[k]];
    else if (k == count)
        sizes[k] = 0;
}

__global__ void big_fill_kernel(BandView b, const uint32_t* list, const uint32_t* boff,
                                uint64_t* keys, uint32_t* vals)
{
    const int p = int(list[blockIdx.x]);
    const uint32_t base = b.off[p], n = b.off[p + 1] - base, to = boff[blockIdx.x];
    for (uint32_t j = threadIdx.x; j < n; j += blockDim.x) {
        keys[to + j] = sample_key(b, base + j);
        vals[to + j] = base + j;
    }
}

__global__ void big_scatter_kernel(BandView b, const uint32_t* list, const uint32_t* boff,
                                   const uint32_t* vals)
{
    const int p = int(list[blockIdx.x]);
    const uint32_t base = b.off[p], n = b.off[p + 1] - base, from = boff[blockIdx.x];
    for (uint32_t j = threadIdx.x; j < n; j += blockDim.x)
        b.order[base + j] = vals[from + j];
}

/// Buffers of the large-pixel sort. The one routine both sizes and carves the workspace.
struct BigSortBuffers {
    uint32_t* sizes = nullptr;
    uint32_t* boff = nullptr;
    uint64_t* keys_in = nullptr;
    uint64_t* keys_out = nullptr;
    uint32_t* vals_in = nullptr;
    uint32_t* vals_out = nullptr;
    void* temp = nullptr;
    size_t temp_bytes = 0;
};

BigSortBuffers sort_layout(const SortPlan& plan, void* base, size_t* total)
{
    Layout layout(base);
    BigSortBuffers buf;
    const uint64_t nbig = plan.bin_count[kSortBins - 1];
    if (nbig > 0) {
        buf.sizes = layout.take<uint32_t>(nbig + 1);
        buf.boff = layout.take<uint32_t>(nbig + 1);
        buf.keys_in = layout.take<uint64_t>(plan.big_samples);
        buf.keys_out = layout.take<uint64_t>(plan.big_samples);
        buf.vals_in = layout.take<uint32_t>(plan.big_samples);
        buf.vals_out = layout.take<uint32_t>(plan.big_samples);
        size_t scan_bytes = 0, sort_bytes = 0;
        FPC_CUDA_CHECK(cub::DeviceScan::ExclusiveSum(nullptr, scan_bytes, buf.sizes, buf.boff,
                                                     int64_t(nbig + 1)));
        FPC_CUDA_CHECK(cub::DeviceSegmentedSort::StableSortPairs(
            nullptr, sort_bytes, buf.keys_in, buf.keys_out, buf.vals_in, buf.vals_out,
            int64_t(plan.big_samples), int64_t(nbig), buf.boff, buf.boff + 1));
        buf.temp_bytes = scan_bytes > sort_bytes ? scan_bytes : sort_bytes;
        buf.temp = layout.take_bytes(buf.temp_bytes);
    }
    *total = layout.size();
    return buf;
}

} // namespace

size_t sort_workspace_bytes(const SortPlan& plan)
{
    size_t total = 0;
    sort_layout(plan, nullptr, &total);
    return total;
}

void run_sort(const BandView& b, const SortPlan& plan, void* workspace, cudaStream_t stream)
{
    if (plan.small_pixels > 0) {
        const unsigned tiles = unsigned((uint64_t(b.nsamp) + kSmallSort - 1) / kSmallSort);
        tile_sort_kernel<<<tiles, kTileThreads, 0, stream>>>(b);
        FPC_CUDA_CHECK_LAUNCH(tile_sort_kernel);
    }
    if (plan.bin_count[0] > 0)
        launch_pixel_sort<256, 8>(b, plan.bin_list[0], plan.bin_count[0], stream);
    if (plan.bin_count[1] > 0)
        launch_pixel_sort<512, 8>(b, plan.bin_list[1], plan.bin_count[1], stream);
    if (plan.bin_count[2] > 0)
        launch_pixel_sort<512, 16>(b, plan.bin_list[2], plan.bin_count[2], stream);
    const uint64_t nbig = plan.bin_count[kSortBins - 1];
    if (nbig == 0)
        return;
    size_t total = 0;
    BigSortBuffers buf = sort_layout(plan, workspace, &total);
    const uint32_t* list = plan.bin_list[kSortBins - 1];
    big_count_kernel<<<unsigned((nbig + 1 + 255) / 256), 256, 0, stream>>>(b, list, uint32_t(nbig),
                                                                           buf.sizes);
    FPC_CUDA_CHECK_LAUNCH(big_count_kernel);
    size_t bytes = buf.temp_bytes;
    FPC_CUDA_CHECK(cub::DeviceScan::ExclusiveSum(buf.temp, bytes, buf.sizes, buf.boff,
                                                 int64_t(nbig + 1), stream));
    big_fill_kernel<<<unsigned(nbig), 256, 0, stream>>>(b, list, buf.boff, buf.keys_in,
                                                        buf.vals_in);
    FPC_CUDA_CHECK_LAUNCH(big_fill_kernel);
    bytes = buf.temp_bytes;
    FPC_CUDA_CHECK(cub::DeviceSegmentedSort::StableSortPairs(
        buf.temp, bytes, buf.keys_in, buf.keys_out, buf.vals_in, buf.vals_out,
        int64_t(plan.big_samples), int64_t(nbig), buf.boff, buf.boff + 1, stream));
    big_scatter_kernel<<<unsigned(nbig), 256, 0, stream>>>(b, list, buf.boff, buf.vals_out);
    FPC_CUDA_CHECK_LAUNCH(big_scatter_kernel);
}

} // namespace detail
} // namespace cuda
FPC_NAMESPACE_END
