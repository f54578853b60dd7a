// The shallowest unsorted pixels of a tile (2..kRankSort samples) ranked in shared memory, shared
// by the band sort that writes their order (sort_cuda.cu) and the one that composites them where
// it ranks them (sort_composite_pvt.cuh). CUDA-only header: include from .cu files.
#pragma once

#include "cuda/band_pvt.cuh"
#include "cuda/pixel_sort_pvt.cuh"

#include <cstdint>

FPC_NAMESPACE_BEGIN
namespace cuda {
namespace detail {

constexpr int kRankThreads = 256;
/// A tile's pixels of at most kRankSort samples end before its end plus kRankSort.
constexpr uint32_t kRankSpan = kTile + kRankSort;

/// The pixels of the tile starting at sample t0 that are ranked there: unsorted, of 2..kRankSort
/// samples, starting in the tile (tile map: the one holding t0 if it starts there, up to the
/// one holding the tile's last sample, which is the last to start in it).
struct RankTile {
    int first = 0, last = -1;

    __device__ __forceinline__ RankTile(const BandView& b, uint32_t tile, uint32_t t0)
    {
        const int pf = b.tile_first[tile];
        first = b.off[pf] == t0 ? pf : pf + 1;
        last = b.tile_last[tile];
    }

    /// Whether pixel [s, e) with flags f is ranked.
    static __device__ __forceinline__ bool ranked(uint32_t s, uint32_t e, uint32_t f)
    {
        return e - s <= kRankSort && (f & kUnsorted);
    }
};

/// seg[j] = (start of the pixel's span) << 16 | n for every sample j of the tile's ranked
/// pixels (spans relative to t0), 0 elsewhere, and their sort keys in key[j]. Every thread of
/// the block calls it; it ends with a barrier.
__device__ __forceinline__ void load_rank_tile(const BandView& b, const RankTile& tile, uint32_t t0,
                                               uint32_t* seg, uint64_t* key)
{
    for (uint32_t j = threadIdx.x; j < kRankSpan; j += kRankThreads)
        seg[j] = 0;
    __syncthreads();
    for (int p = tile.first + int(threadIdx.x); p <= tile.last; p += kRankThreads) {
        const uint32_t s = b.off[p], e = b.off[p + 1];
        if (RankTile::ranked(s, e, b.flags[p]))
            for (uint32_t i = s; i < e; ++i)
                seg[i - t0] = ((s - t0) << 16) | (e - s);
    }
    __syncthreads();
    for (uint32_t j = threadIdx.x; j < kRankSpan; j += kRankThreads)
        if (seg[j])
            key[j] = sample_key(b, t0 + j);
    __syncthreads();
}

/// The rank of sample j (of segment seg) among its pixel's: the keys before it, (key, place)
/// making every key distinct, so that the ranks of a pixel are a permutation of its places.
/// SHARED: `shared_depth` also says whether another of its pixel's samples has its depth (Z).
/// The lanes of one pixel read the same key at the same time (a broadcast).
template <bool SHARED>
__device__ __forceinline__ uint32_t rank_in_pixel(const uint64_t* key, uint32_t j, uint32_t seg,
                                                  bool& shared_depth)
{
    const uint32_t start = seg >> 16, n = seg & 0xffffu;
    const uint64_t mine = key[j];
    uint32_t rank = 0;
    for (uint32_t q = start; q < start + n; ++q) {
        const uint64_t other = key[q];
        rank += other < mine || (other == mine && q < j);
        if (SHARED)
            shared_depth = shared_depth || ((other >> 32) == (mine >> 32) && q != j);
    }
    return rank;
}

} // namespace detail
} // namespace cuda
FPC_NAMESPACE_END
