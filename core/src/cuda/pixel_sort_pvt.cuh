// One block sorts one unsorted pixel of kWarpSortMax + 1 to kBlockSortMax samples by depth with
// CUB's block radix sort, and one warp one of kRankSort + 1 to kWarpSortMax with a bitonic
// network: the sorts themselves and the block-sorted bins' shapes, shared by the band sorts
// (sort_cuda.cu), which write the pixel's order, and the sorts that composite the pixel where
// they sort it (sort_composite_pvt.cuh). CUDA-only header: include from .cu files.
#pragma once

#include "cuda/band_pvt.cuh"
#include "cuda/cuda_check_pvt.cuh"

#include <cub/block/block_radix_sort.cuh>

#include <cstddef>
#include <cstdint>

FPC_NAMESPACE_BEGIN
namespace cuda {
namespace detail {

/// The 64-bit sort key of sample i: (Z, ZBack).
__device__ __forceinline__ uint64_t sample_key(const BandView& b, uint32_t i)
{
    const float z = b.z[i];
    return depth_key(z, zback_of(b, i, z));
}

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

/// Calls f with a value of the band's radix key type (uint64_t with a ZBack channel, else
/// uint32_t), for the host to launch a sort kernel of that key.
template <class F> void with_radix_key(const BandView& b, F&& f)
{
    if (b.zback)
        f(uint64_t{});
    else
        f(uint32_t{});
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

/// Bits of the key each pass of the pixel radix sorts takes.
constexpr int kPixelRadixBits = 4;

template <class Key, int THREADS, int ITEMS>
using PixelSort = cub::BlockRadixSort<Key, THREADS, ITEMS, uint16_t, kPixelRadixBits>;

/// The block sorts pixel [base, base + n), n <= THREADS * ITEMS, by depth: keys[k] and pos[k]
/// are then the radix key and the position in the pixel of its sample of depth rank
/// k * THREADS + threadIdx.x (striped; padding, the largest key, past n). CUB's block radix
/// sort is stable for a blocked arrangement, so loading the samples in stored order keeps ties
/// in stored order without an index in the key. Only the bits in which the pixel's keys differ
/// are sorted (real depths share their high bits: a shot's depths between 5 and 6 differ in the
/// low 23 only). Padding keys are the largest and come last in the blocked order, so they stay
/// behind every real key. False, leaving keys and pos blocked and unsorted, when every key is
/// equal: the stored order is the sorted one. Every thread of the block calls it.
template <class Key, int THREADS, int ITEMS>
__device__ __forceinline__ bool
sort_pixel_keys(const BandView& b, uint32_t base, uint32_t n,
                typename PixelSort<Key, THREADS, ITEMS>::TempStorage& temp, Key (&keys)[ITEMS],
                uint16_t (&pos)[ITEMS])
{
    static_assert(THREADS * ITEMS <= 65536, "positions in a pixel are 16-bit");
    __shared__ Key s_first, s_diff;
    if (threadIdx.x == 0) {
        s_first = radix_key<Key>(b, base);
        s_diff = 0;
    }
    __syncthreads();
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
    if (all == 0)
        return false;
    PixelSort<Key, THREADS, ITEMS>(temp).SortBlockedToStriped(keys, pos, lowest_bit(all),
                                                              bit_width(all));
    return true;
}

/// Warps of the warp-sorted bins' kernels' blocks.
constexpr int kWarpSortThreads = 256;

/// (key, position) of a is before that of b.
template <class Key>
__device__ __forceinline__ bool before(Key ka, uint32_t pa, Key kb, uint32_t pb)
{
    return ka < kb || (ka == kb && pa < pb);
}

/// The warp sorts pixel [base, base + n), n <= 32 * ITEMS, and writes its order: a bitonic
/// network over (key, position in the pixel) pairs, element r * 32 + lane in lane's register r,
/// partners within a lane swapped in registers and across lanes by shuffles. Positions make
/// every pair distinct, so the order is the stable one; padding (the largest key, positions past
/// the pixel's) ends up last. Every lane of the warp calls it.
template <class Key, int ITEMS>
__device__ __forceinline__ void warp_sort_pixel_order(const BandView& b, uint32_t lane,
                                                      uint32_t base, uint32_t n)
{
    constexpr int kN = 32 * ITEMS;
    Key key[ITEMS];
    uint32_t pos[ITEMS];
#pragma unroll
    for (int r = 0; r < ITEMS; ++r) {
        pos[r] = uint32_t(r) * 32u + lane;
        key[r] = pos[r] < n ? radix_key<Key>(b, base + pos[r]) : ~Key(0);
    }
#pragma unroll
    for (int k = 2; k <= kN; k *= 2) {
#pragma unroll
        for (int j = k / 2; j > 0; j /= 2) {
#pragma unroll
            for (int r = 0; r < ITEMS; ++r) {
                const uint32_t e = uint32_t(r) * 32u + lane;
                const bool ascending = (e & uint32_t(k)) == 0;
                if (j >= 32) { // partner in this lane's register r ^ (j / 32)
                    const int q = r ^ (j / 32);
                    if (q > r && before(key[q], pos[q], key[r], pos[r]) == ascending) {
                        const Key tk = key[r];
                        const uint32_t tp = pos[r];
                        key[r] = key[q];
                        pos[r] = pos[q];
                        key[q] = tk;
                        pos[q] = tp;
                    }
                } else { // partner in lane ^ j, register r
                    const Key ok = __shfl_xor_sync(0xffffffffu, key[r], j);
                    const uint32_t op = __shfl_xor_sync(0xffffffffu, pos[r], j);
                    const bool lower = (lane & uint32_t(j)) == 0;
                    if (before(ok, op, key[r], pos[r]) == (lower == ascending)) {
                        key[r] = ok;
                        pos[r] = op;
                    }
                }
            }
        }
    }
#pragma unroll
    for (int r = 0; r < ITEMS; ++r) {
        const uint32_t j = uint32_t(r) * 32u + lane;
        if (j < n)
            b.order[base + j] = base + pos[r];
    }
}

/// A block-sorted bin: pixels of bin K, sorted by blocks of THREADS threads of ITEMS slots.
template <int K, int THREADS, int ITEMS> struct BlockBin {
    static_assert(THREADS * ITEMS >= int(bin_floor(K + 1)), "a block holds the bin's pixels");
    static constexpr int kBin = K, kThreads = THREADS, kItems = ITEMS;
};

/// Calls f(BlockBin<...>()) for each block-sorted bin, (128, 192] up to (6144, 8192]: at most a
/// third more slots than samples (two bins per octave), 64 to 512 threads.
template <class F> void for_each_block_bin(F&& f)
{
    static_assert(kSortBins == 17 && bin_floor(4) == kWarpSortMax, "bins 4 to 15 are block-sorted");
    f(BlockBin<4, 64, 3>());
    f(BlockBin<5, 64, 4>());
    f(BlockBin<6, 128, 3>());
    f(BlockBin<7, 128, 4>());
    f(BlockBin<8, 256, 3>());
    f(BlockBin<9, 256, 4>());
    f(BlockBin<10, 256, 6>());
    f(BlockBin<11, 256, 8>());
    f(BlockBin<12, 512, 6>());
    f(BlockBin<13, 512, 8>());
    f(BlockBin<14, 512, 12>());
    f(BlockBin<15, 512, 16>());
}

/// Lets `kernel` take `bytes` of dynamic shared memory; true. The attribute belongs to the
/// function: its launcher calls this once, as a function-local static's initialiser (thread-safe).
template <class Kernel> bool allow_dynamic_shared(Kernel kernel, size_t bytes)
{
    FPC_CUDA_CHECK(
        cudaFuncSetAttribute(kernel, cudaFuncAttributeMaxDynamicSharedMemorySize, int(bytes)));
    return true;
}

} // namespace detail
} // namespace cuda
FPC_NAMESPACE_END
