// Sort methods measured on the same unsorted deep data, and the copy-bandwidth ceiling.
#include "cuda/band_pvt.cuh"
#include "cuda/cuda_check_pvt.cuh"
#include "cuda/sort_pvt.cuh"
#include "gpu_bench_pvt.h"

#include <cub/device/device_radix_sort.cuh>
#include <cub/device/device_segmented_sort.cuh>

#include <algorithm>
#include <vector>

namespace fpc_bench {
namespace {

using namespace fpc::cuda::detail;
using fpc::cuda::kTile;

template <class F> double median_ms(int reps, cudaStream_t s, F&& work)
{
    cudaEvent_t a, b;
    FPC_CUDA_CHECK(cudaEventCreate(&a));
    FPC_CUDA_CHECK(cudaEventCreate(&b));
    std::vector<float> ms;
    work(); // warm-up
    for (int r = 0; r < reps; ++r) {
        FPC_CUDA_CHECK(cudaEventRecord(a, s));
        work();
        FPC_CUDA_CHECK(cudaEventRecord(b, s));
        FPC_CUDA_CHECK(cudaEventSynchronize(b));
        float t = 0;
        FPC_CUDA_CHECK(cudaEventElapsedTime(&t, a, b));
        ms.push_back(t);
    }
    cudaEventDestroy(a);
    cudaEventDestroy(b);
    std::sort(ms.begin(), ms.end());
    return ms[ms.size() / 2];
}

template <class T> T* dalloc(size_t n)
{
    return static_cast<T*>(
        device_alloc(std::max<size_t>(n, 1) * sizeof(T), "bench", __FILE__, __LINE__));
}

__global__ void keys64_kernel(const float* z, uint32_t n, uint64_t* keys, uint32_t* vals)
{
    const uint32_t i = blockIdx.x * blockDim.x + threadIdx.x;
    if (i < n) {
        keys[i] = depth_key(z[i], z[i]);
        vals[i] = i;
    }
}

__global__ void keys32_kernel(const float* z, uint32_t n, uint32_t* keys, uint32_t* vals)
{
    const uint32_t i = blockIdx.x * blockDim.x + threadIdx.x;
    if (i < n) {
        keys[i] = order_key(z[i]);
        vals[i] = i;
    }
}

__global__ void pixel_keys_kernel(const uint32_t* off, int npix, const float* z, uint32_t n,
                                  uint64_t* keys, uint32_t* vals)
{
    const uint32_t i = blockIdx.x * blockDim.x + threadIdx.x;
    if (i < n) {
        const int p = find_pixel(off, 0, npix - 1, i);
        keys[i] = (uint64_t(p) << 32) | order_key(z[i]);
        vals[i] = i;
    }
}

} // namespace

double copy_bandwidth(size_t bytes)
{
    char* a = dalloc<char>(bytes);
    char* b = dalloc<char>(bytes);
    FPC_CUDA_CHECK(cudaMemset(a, 1, bytes));
    cudaStream_t s;
    FPC_CUDA_CHECK(cudaStreamCreate(&s));
    const double ms = median_ms(
        9, s, [&] { FPC_CUDA_CHECK(cudaMemcpyAsync(b, a, bytes, cudaMemcpyDeviceToDevice, s)); });
    cudaStreamDestroy(s);
    cudaFree(a);
    cudaFree(b);
    return 2.0 * double(bytes) / (ms * 1e-3);
}

std::string device_description()
{
    cudaDeviceProp prop{};
    FPC_CUDA_CHECK(cudaGetDeviceProperties(&prop, 0));
    int driver = 0;
    cudaDriverGetVersion(&driver);
    return std::string(prop.name) + ", " + std::to_string(prop.multiProcessorCount) +
           " SMs, CUDA driver " + std::to_string(driver / 1000) + "." +
           std::to_string((driver % 1000) / 10);
}

SortTimes time_sorts(const fpc::DeepImage& image, int reps)
{
    SortTimes out;
    const int npix = int(image.pixel_count());
    const uint32_t n = uint32_t(image.sample_count());
    const int zc = image.find_channel("Z");
    std::vector<uint32_t> off(size_t(npix) + 1);
    std::vector<uint32_t> flags(static_cast<size_t>(npix), 0u);
    for (int p = 0; p <= npix; ++p)
        off[size_t(p)] = uint32_t(image.offsets()[p]);
    SortPlan plan;
    std::vector<uint32_t> lists[kSortBins];
    std::vector<uint32_t> seg_begin, seg_end; // CUB's segmented sort below
    for (int p = 0; p < npix; ++p) {
        const uint32_t c = off[size_t(p) + 1] - off[size_t(p)];
        if (c < 2)
            continue;
        flags[size_t(p)] = kUnsorted;
        seg_begin.push_back(off[size_t(p)]);
        seg_end.push_back(off[size_t(p) + 1]);
        if (c <= kRankSort) {
            ++plan.rank_pixels;
        } else {
            const int bin = sort_bin(c);
            lists[bin].push_back(uint32_t(p));
            if (bin == kSortBins - 1)
                plan.big_samples += c;
        }
    }
    cudaStream_t s;
    FPC_CUDA_CHECK(cudaStreamCreate(&s));
    uint32_t* d_off = dalloc<uint32_t>(off.size());
    uint32_t* d_flags = dalloc<uint32_t>(flags.size());
    uint32_t* d_order = dalloc<uint32_t>(n);
    float* d_z = dalloc<float>(n);
    FPC_CUDA_CHECK(cudaMemcpy(d_off, off.data(), off.size() * 4, cudaMemcpyHostToDevice));
    FPC_CUDA_CHECK(cudaMemcpy(d_flags, flags.data(), flags.size() * 4, cudaMemcpyHostToDevice));
    FPC_CUDA_CHECK(cudaMemcpy(d_z, image.floats(zc), size_t(n) * 4, cudaMemcpyHostToDevice));
    uint32_t* d_lists[kSortBins];
    for (int bin = 0; bin < kSortBins; ++bin) {
        d_lists[bin] = dalloc<uint32_t>(lists[bin].size());
        FPC_CUDA_CHECK(cudaMemcpy(d_lists[bin], lists[bin].data(), lists[bin].size() * 4,
                                  cudaMemcpyHostToDevice));
        plan.bin_count[bin] = lists[bin].size();
        plan.bin_list[bin] = d_lists[bin];
    }
    // The tile map (tile_map_kernel's answers), which the rank sort reads.
    const size_t tiles = (size_t(n) + kTile - 1) / kTile;
    std::vector<int> tile_first(tiles), tile_last(tiles);
    for (int p = 0; p < npix; ++p)
        for (uint32_t i = off[size_t(p)]; i < off[size_t(p) + 1]; ++i) {
            if (i % kTile == 0)
                tile_first[i / kTile] = p;
            if (i % kTile == kTile - 1 || i == n - 1)
                tile_last[i / kTile] = p;
        }
    int* d_tile_first = dalloc<int>(tiles);
    int* d_tile_last = dalloc<int>(tiles);
    FPC_CUDA_CHECK(
        cudaMemcpy(d_tile_first, tile_first.data(), tiles * sizeof(int), cudaMemcpyHostToDevice));
    FPC_CUDA_CHECK(
        cudaMemcpy(d_tile_last, tile_last.data(), tiles * sizeof(int), cudaMemcpyHostToDevice));
    BandView b;
    b.npix = npix;
    b.nsamp = n;
    b.off = d_off;
    b.tile_first = d_tile_first;
    b.tile_last = d_tile_last;
    b.z = d_z;
    b.flags = d_flags;
    b.order = d_order;
    void* ws = dalloc<char>(sort_workspace_bytes(b, plan));
    out.binned_ms = median_ms(reps, s, [&] { run_sort(b, plan, ws, s); });
    {
        std::vector<uint32_t> order(n);
        FPC_CUDA_CHECK(cudaMemcpy(order.data(), d_order, size_t(n) * 4, cudaMemcpyDeviceToHost));
        const float* z = image.floats(zc);
        bool ok = true;
        for (int p = 0; p < npix && ok; ++p) {
            if (!flags[size_t(p)])
                continue;
            for (uint32_t i = off[size_t(p)] + 1; i < off[size_t(p) + 1] && ok; ++i)
                ok = order[i] >= off[size_t(p)] && order[i] < off[size_t(p) + 1] &&
                     (z[order[i - 1]] < z[order[i]] ||
                      (z[order[i - 1]] == z[order[i]] && order[i - 1] < order[i])); // stable
        }
        out.binned_ok = ok;
    }
    cudaFree(ws);

    // CUB's segmented sort over the same segments, and a global radix sort.
    const int64_t nseg = int64_t(seg_begin.size());
    uint32_t* d_begin = dalloc<uint32_t>(seg_begin.size());
    uint32_t* d_end = dalloc<uint32_t>(seg_end.size());
    FPC_CUDA_CHECK(
        cudaMemcpy(d_begin, seg_begin.data(), seg_begin.size() * 4, cudaMemcpyHostToDevice));
    FPC_CUDA_CHECK(cudaMemcpy(d_end, seg_end.data(), seg_end.size() * 4, cudaMemcpyHostToDevice));
    uint64_t* k64 = dalloc<uint64_t>(n);
    uint64_t* k64o = dalloc<uint64_t>(n);
    uint32_t* v = dalloc<uint32_t>(n);
    uint32_t* vo = dalloc<uint32_t>(n);
    const unsigned grid = (n + 255) / 256;
    size_t bytes = 0;
    FPC_CUDA_CHECK(cub::DeviceSegmentedSort::StableSortPairs(nullptr, bytes, k64, k64o, v, vo,
                                                             int64_t(n), nseg, d_begin, d_end, s));
    void* temp = dalloc<char>(bytes);
    size_t have = bytes;
    out.cub_segmented64_ms = median_ms(reps, s, [&] {
        keys64_kernel<<<grid, 256, 0, s>>>(d_z, n, k64, v);
        size_t t = have;
        FPC_CUDA_CHECK(cub::DeviceSegmentedSort::StableSortPairs(
            temp, t, k64, k64o, v, vo, int64_t(n), nseg, d_begin, d_end, s));
    });
    cudaFree(temp);
    uint32_t* k32 = reinterpret_cast<uint32_t*>(k64);
    uint32_t* k32o = reinterpret_cast<uint32_t*>(k64o);
    FPC_CUDA_CHECK(cub::DeviceSegmentedSort::StableSortPairs(nullptr, bytes, k32, k32o, v, vo,
                                                             int64_t(n), nseg, d_begin, d_end, s));
    temp = dalloc<char>(bytes);
    have = bytes;
    out.cub_segmented32_ms = median_ms(reps, s, [&] {
        keys32_kernel<<<grid, 256, 0, s>>>(d_z, n, k32, v);
        size_t t = have;
        FPC_CUDA_CHECK(cub::DeviceSegmentedSort::StableSortPairs(
            temp, t, k32, k32o, v, vo, int64_t(n), nseg, d_begin, d_end, s));
    });
    cudaFree(temp);
    int bits = 0;
    while (bits < 32 && (int64_t(1) << bits) < npix)
        ++bits;
    FPC_CUDA_CHECK(cub::DeviceRadixSort::SortPairs(nullptr, bytes, k64, k64o, v, vo, int64_t(n), 0,
                                                   32 + bits, s));
    temp = dalloc<char>(bytes);
    have = bytes;
    out.global_radix_ms = median_ms(reps, s, [&] {
        pixel_keys_kernel<<<grid, 256, 0, s>>>(d_off, npix, d_z, n, k64, v);
        size_t t = have;
        FPC_CUDA_CHECK(cub::DeviceRadixSort::SortPairs(temp, t, k64, k64o, v, vo, int64_t(n), 0,
                                                       32 + bits, s));
    });
    cudaFree(temp);
    for (void* p : {static_cast<void*>(d_begin), static_cast<void*>(d_end), static_cast<void*>(k64),
                    static_cast<void*>(k64o), static_cast<void*>(v), static_cast<void*>(vo),
                    static_cast<void*>(d_off), static_cast<void*>(d_flags),
                    static_cast<void*>(d_order), static_cast<void*>(d_z),
                    static_cast<void*>(d_tile_first), static_cast<void*>(d_tile_last)})
        cudaFree(p);
    for (uint32_t* l : d_lists)
        cudaFree(l);
    cudaStreamDestroy(s);
    return out;
}

} // namespace fpc_bench
