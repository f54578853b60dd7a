// Sorting unsorted pixels: binned by sample count (measured against CUB's segmented sort and a
// global radix sort: see docs/PERFORMANCE.md, "GPU").
#include "cuda/cuda_check_pvt.cuh"
#include "cuda/sort_pvt.cuh"
#include "cuda/workspace_pvt.cuh"

#include <cub/block/block_radix_sort.cuh>
#include <cub/device/device_scan.cuh>
#include <cub/device/device_segmented_sort.cuh>

FPC_NAMESPACE_BEGIN
namespace cuda {
namespace detail {
namespace {

__device__ __forceinline__ uint64_t sample_key(const BandView& b, uint32_t i)
{
    const float z = b.z[i];
    return depth_key(z, zback_of(b, i, z));
}

// ---- the shallowest pixels: ranks in shared memory ---------------------------------------

constexpr int kRankThreads = 256;
constexpr uint32_t kRankSpan = kTile + kRankSort;

/// Block t owns the unsorted pixels of 2..kRankSort samples that start in tile t of the tile
/// map, samples [t*kTile, (t+1)*kTile); they end before (t+1)*kTile + kRankSort. Every sample of
/// them counts the samples of its pixel that sort before it, (key, stored index) making every
/// key distinct, and writes itself at that rank: n compares per sample in shared memory, one
/// read of the keys and one write of the order from global memory. The lanes of one pixel read
/// the same key at the same time (a broadcast). The tile map gives the block its pixels: a
/// search of the offsets by one thread, two chains of ~log2(npix) dependent loads while the
/// block waited, kept an H100 at 0.67 TB/s in this kernel.
__global__ void __launch_bounds__(kRankThreads) rank_sort_kernel(BandView b)
{
    __shared__ uint64_t s_key[kRankSpan];
    __shared__ uint32_t s_seg[kRankSpan]; // (start of the sample's pixel) << 16 | n; 0: not ours

    const uint32_t t0 = blockIdx.x * kTile;
    // The pixel holding t0 is ours if it starts there; the one holding the tile's last sample
    // is the last to start in it.
    const int pf = b.tile_first[blockIdx.x];
    const int pa = b.off[pf] == t0 ? pf : pf + 1;
    const int pb = b.tile_last[blockIdx.x];
    for (uint32_t j = threadIdx.x; j < kRankSpan; j += kRankThreads)
        s_seg[j] = 0;
    __syncthreads();
    for (int p = pa + int(threadIdx.x); p <= pb; p += kRankThreads) {
        const uint32_t s = b.off[p], e = b.off[p + 1];
        if (e - s <= kRankSort && (b.flags[p] & kUnsorted))
            for (uint32_t i = s; i < e; ++i)
                s_seg[i - t0] = ((s - t0) << 16) | (e - s);
    }
    __syncthreads();
    for (uint32_t j = threadIdx.x; j < kRankSpan; j += kRankThreads)
        if (s_seg[j])
            s_key[j] = sample_key(b, t0 + j);
    __syncthreads();
    for (uint32_t j = threadIdx.x; j < kRankSpan; j += kRankThreads) {
        const uint32_t seg = s_seg[j];
        if (!seg)
            continue;
        const uint32_t start = seg >> 16, n = seg & 0xffffu;
        const uint64_t key = s_key[j];
        uint32_t rank = 0;
        for (uint32_t q = start; q < start + n; ++q) {
            const uint64_t other = s_key[q];
            rank += other < key || (other == key && q < j);
        }
        b.order[t0 + start + rank] = t0 + j;
    }
}

// ---- medium pixels: one block per pixel, radix-sorted in shared memory --------------------

/// The radix key of a sample: Z alone without a ZBack channel, else (Z, ZBack).
template <class Key> __device__ __forceinline__ Key radix_key(const BandView& b, uint32_t i);
template <> __device__ __forceinline__ uint32_t radix_key<uint32_t>(const BandView& b, uint32_t i)
{
    return order_key(b.z[i]);
}
template <> __device__ __forceinline__ uint64_t radix_key<uint64_t>(const BandView& b, uint32_t i)
{
    return sample_key(b, i);
}

__device__ __forceinline__ void shared_or(uint32_t* to, uint32_t v)
{
    atomicOr(to, v);
}
__device__ __forceinline__ void shared_or(uint64_t* to, uint64_t v)
{
    atomicOr(reinterpret_cast<unsigned long long*>(to), static_cast<unsigned long long>(v));
}
/// The lowest set bit and one past the highest of v != 0.
__device__ __forceinline__ int lowest_bit(uint32_t v)
{
    return __ffs(int(v)) - 1;
}
__device__ __forceinline__ int lowest_bit(uint64_t v)
{
    return __ffsll((long long)v) - 1;
}
__device__ __forceinline__ int bit_width(uint32_t v)
{
    return 32 - __clz(int(v));
}
__device__ __forceinline__ int bit_width(uint64_t v)
{
    return 64 - __clzll((long long)v);
}

/// One block sorts one pixel of at most THREADS * ITEMS samples, unless it has at most
/// `sorted_up_to` samples (CUB's segmented sort sorted those: the first bin, which is then not
/// launched, and part of the second). CUB's block radix
/// sort is stable for a blocked arrangement, so loading the samples in stored order keeps ties in
/// stored order without an index in the key; the value is the sample's position in its pixel.
/// Only the bits in which the pixel's keys differ are sorted (real depths share their high
/// bits: a shot's depths between 5 and 6 differ in the low 23 only). Padding keys are the
/// largest and come last in the blocked order, so they stay behind every real key.
template <class Key, int THREADS, int ITEMS>
__global__ void __launch_bounds__(THREADS)
    pixel_radix_sort_kernel(BandView b, const uint32_t* list, uint32_t sorted_up_to)
{
    using Sort = cub::BlockRadixSort<Key, THREADS, ITEMS, uint16_t>;
    static_assert(THREADS * ITEMS <= 65536, "positions in a pixel are 16-bit");
    extern __shared__ __align__(16) unsigned char smem[];
    auto& temp = *reinterpret_cast<typename Sort::TempStorage*>(smem);
    __shared__ Key s_first, s_diff;

    const int p = int(list[blockIdx.x]);
    const uint32_t base = b.off[p];
    const uint32_t n = b.off[p + 1] - base;
    if (n <= sorted_up_to)
        return; // the segmented sort took it
    if (threadIdx.x == 0) {
        s_first = radix_key<Key>(b, base);
        s_diff = 0;
    }
    __syncthreads();
    Key keys[ITEMS];
    uint16_t pos[ITEMS];
    Key diff = 0;
#pragma unroll
    for (int k = 0; k < ITEMS; ++k) {
        const uint32_t j = threadIdx.x * ITEMS + k;
        keys[k] = j < n ? radix_key<Key>(b, base + j) : ~Key(0);
        pos[k] = uint16_t(j);
        diff |= j < n ? keys[k] ^ s_first : Key(0);
    }
    if (diff)
        shared_or(&s_diff, diff);
    __syncthreads();
    const Key all = s_diff;
    if (all == 0) { // every key equal: the stored order is the sorted one
        for (uint32_t j = threadIdx.x; j < n; j += THREADS)
            b.order[base + j] = base + j;
        return;
    }
    Sort(temp).SortBlockedToStriped(keys, pos, lowest_bit(all), bit_width(all));
#pragma unroll
    for (int k = 0; k < ITEMS; ++k) {
        const uint32_t j = uint32_t(k) * THREADS + threadIdx.x;
        if (j < n)
            b.order[base + j] = base + pos[k];
    }
}

template <class Key, int THREADS, int ITEMS>
void launch_pixel_sort(const BandView& b, const uint32_t* list, uint64_t count,
                       uint32_t sorted_up_to, cudaStream_t stream)
{
    using Sort = cub::BlockRadixSort<Key, THREADS, ITEMS, uint16_t>;
    const size_t smem = sizeof(typename Sort::TempStorage);
    // Once per process (the attribute belongs to the function); thread-safe static init.
    static const bool configured = [smem] {
        FPC_CUDA_CHECK(cudaFuncSetAttribute(pixel_radix_sort_kernel<Key, THREADS, ITEMS>,
                                            cudaFuncAttributeMaxDynamicSharedMemorySize,
                                            int(smem)));
        return true;
    }();
    (void)configured;
    pixel_radix_sort_kernel<Key, THREADS, ITEMS>
        <<<unsigned(count), THREADS, smem, stream>>>(b, list, sorted_up_to);
    FPC_CUDA_CHECK_LAUNCH(pixel_radix_sort_kernel);
}

/// The block-sorted bins, (32, 64] up to (4096, 8192] samples; the first is all the segmented
/// sort's when it ran.
template <class Key>
void run_pixel_sorts(const BandView& b, const SortPlan& plan, cudaStream_t stream)
{
    static_assert(kSortBins == 9, "one launch per block-sorted bin");
    const uint32_t sorted_up_to = plan.segment_pixels > 0 ? kSegmentSort : 0;
    auto bin = [&](int k, auto launch) {
        if (plan.bin_count[k] > 0 && bin_floor(k + 1) > sorted_up_to)
            launch(b, plan.bin_list[k], plan.bin_count[k], sorted_up_to, stream);
    };
    bin(0, launch_pixel_sort<Key, 32, 2>);
    bin(1, launch_pixel_sort<Key, 32, 4>);
    bin(2, launch_pixel_sort<Key, 64, 4>);
    bin(3, launch_pixel_sort<Key, 128, 4>);
    bin(4, launch_pixel_sort<Key, 256, 4>);
    bin(5, launch_pixel_sort<Key, 256, 8>);
    bin(6, launch_pixel_sort<Key, 512, 8>);
    bin(7, launch_pixel_sort<Key, 512, 16>);
}

// ---- short pixels without ZBack: CUB's segmented sort on 32-bit keys ----------------------

/// Segment bounds for every pixel: its samples for the pixels of kRankSort+1..kSegmentSort
/// samples, empty for the others (which the segmented sort then leaves alone).
__global__ void segment_bounds_kernel(BandView b, uint32_t* begin, uint32_t* end)
{
    const int p = int(blockIdx.x * blockDim.x + threadIdx.x);
    if (p >= b.npix)
        return;
    const uint32_t s = b.off[p], e = b.off[p + 1];
    begin[p] = s;
    end[p] = (b.flags[p] & kUnsorted) && segment_sort_class(e - s) ? e : s;
}

/// Keys (Z) and stored indices of every sample, coalesced (the sort reads only its segments').
__global__ void segment_keys_kernel(BandView b, uint32_t* keys, uint32_t* vals)
{
    const uint32_t i = blockIdx.x * blockDim.x + threadIdx.x;
    if (i >= b.nsamp)
        return;
    keys[i] = order_key(b.z[i]);
    vals[i] = i;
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

/// Buffers of the segmented sort of short pixels and of the large-pixel sort. The one routine
/// both sizes and carves the workspace.
struct SortBuffers {
    uint32_t* seg_keys = nullptr;
    uint32_t* seg_keys_out = nullptr;
    uint32_t* seg_vals = nullptr;
    uint32_t* seg_begin = nullptr;
    uint32_t* seg_end = nullptr;
    void* seg_temp = nullptr;
    size_t seg_temp_bytes = 0;

    uint32_t* sizes = nullptr;
    uint32_t* boff = nullptr;
    uint64_t* keys_in = nullptr;
    uint64_t* keys_out = nullptr;
    uint32_t* vals_in = nullptr;
    uint32_t* vals_out = nullptr;
    void* temp = nullptr;
    size_t temp_bytes = 0;
};

SortBuffers sort_layout(const SortPlan& plan, void* base, size_t* total)
{
    Layout layout(base);
    SortBuffers buf;
    if (plan.segment_pixels > 0) {
        buf.seg_keys = layout.take<uint32_t>(plan.nsamp);
        buf.seg_keys_out = layout.take<uint32_t>(plan.nsamp);
        buf.seg_vals = layout.take<uint32_t>(plan.nsamp);
        buf.seg_begin = layout.take<uint32_t>(size_t(plan.npix));
        buf.seg_end = layout.take<uint32_t>(size_t(plan.npix));
        FPC_CUDA_CHECK(cub::DeviceSegmentedSort::StableSortPairs(
            nullptr, buf.seg_temp_bytes, buf.seg_keys, buf.seg_keys_out, buf.seg_vals,
            static_cast<uint32_t*>(nullptr), int64_t(plan.nsamp), int64_t(plan.npix), buf.seg_begin,
            buf.seg_end));
        buf.seg_temp = layout.take_bytes(buf.seg_temp_bytes);
    }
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
    if (plan.rank_pixels > 0) {
        const unsigned tiles = unsigned((uint64_t(b.nsamp) + kTile - 1) / kTile);
        rank_sort_kernel<<<tiles, kRankThreads, 0, stream>>>(b);
        FPC_CUDA_CHECK_LAUNCH(rank_sort_kernel);
    }
    size_t total = 0;
    const SortBuffers buf = sort_layout(plan, workspace, &total);
    if (plan.segment_pixels > 0) {
        segment_bounds_kernel<<<unsigned((uint64_t(b.npix) + 255) / 256), 256, 0, stream>>>(
            b, buf.seg_begin, buf.seg_end);
        FPC_CUDA_CHECK_LAUNCH(segment_bounds_kernel);
        segment_keys_kernel<<<unsigned((uint64_t(b.nsamp) + 255) / 256), 256, 0, stream>>>(
            b, buf.seg_keys, buf.seg_vals);
        FPC_CUDA_CHECK_LAUNCH(segment_keys_kernel);
        size_t bytes = buf.seg_temp_bytes;
        FPC_CUDA_CHECK(cub::DeviceSegmentedSort::StableSortPairs(
            buf.seg_temp, bytes, buf.seg_keys, buf.seg_keys_out, buf.seg_vals, b.order,
            int64_t(b.nsamp), int64_t(b.npix), buf.seg_begin, buf.seg_end, stream));
    }
    if (b.zback)
        run_pixel_sorts<uint64_t>(b, plan, stream);
    else
        run_pixel_sorts<uint32_t>(b, plan, stream);
    const uint64_t nbig = plan.bin_count[kSortBins - 1];
    if (nbig == 0)
        return;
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
