// Device-side views of a band and the helpers every CUDA flatten kernel shares.
// CUDA-only header: include from .cu files.
#pragma once

#include "cuda/flatten_cuda_pvt.h"

#include <fpc/config.h>

#include <cuda_runtime.h>

#include <cstddef>
#include <cstdint>

FPC_NAMESPACE_BEGIN
namespace cuda {
namespace detail {

/// Class bits of a pixel (BandView::flags), set by the classify kernels.
enum : uint32_t {
    kUnsorted = 1u, ///< stored order is not (Z, ZBack) order: read samples through `order`
    kVolume = 2u,   ///< holds a volume sample (ZBack > Z)
    kTie = 4u,      ///< two consecutive samples (in sorted order) share Z
    kDone = 8u,     ///< composited and finished by a one pass: every later pass skips it
};

/// Pixels that need the general (volumetric, merging) path; all others are "simple".
__host__ __device__ inline bool is_general(uint32_t flags)
{
    return (flags & (kVolume | kTie)) != 0;
}

/// Simple pixels that a composite pass still has to do.
__host__ __device__ inline bool is_simple_pending(uint32_t flags)
{
    return (flags & (kVolume | kTie | kDone)) == 0;
}

/// Colour channels one pass over an alpha group composites.
constexpr int kPassColours = 4;

/// Sort classes of unsorted pixels: <= kRankSort samples are ranked in place (every sample
/// counts the keys before it, a memory-speed sort for shallow pixels); the others are listed by
/// size (two bins per octave from kRankSort) and sorted one pixel per warp up to kWarpSortMax
/// (a bitonic network in registers), one per block up to kBlockSortMax (radix, in shared
/// memory), and above that all together by two device-wide radix sorts. The lists keep a sort's
/// work that of its pixels: the merge-sorted tiles of 64 samples they replaced went over the whole
/// band, also for the 2 pixels of 33-64 samples in the 5.6M of a Poisson band of mean 12. The warp
/// sorts replaced CUB's segmented sort for 33-112 samples, which passed over every pixel and sample
/// of the band, waited on the host for its partition of the segments, and took 32-bit keys
/// only (without ZBack).
constexpr uint32_t kRankSort = 32;
constexpr uint32_t kWarpSortMax = 128;
constexpr uint32_t kBlockSortMax = 8192;
/// (32, 48], (48, 64], (64, 96], (96, 128], ... (6144, 8192], above 8192. Two bins per octave:
/// a block's sort then has at most a third more slots than its pixel has samples, where one
/// per octave sorted pixels of 4097 samples (Poisson depth 4096: half the band) in 8192.
constexpr int kSortBins = 17;

/// A band on the device: offsets rebased to the band (npix + 1 values), planar channels.
struct BandView {
    int npix = 0;
    uint32_t nsamp = 0;
    const uint32_t* off = nullptr;
    const float* z = nullptr;
    const float* zback = nullptr; ///< nullptr: ZBack = Z
    uint32_t* flags = nullptr;    ///< npix class bits
    uint32_t* order = nullptr;    ///< nsamp: sorted position -> stored index (kUnsorted pixels)
    /// Per tile of kTile samples: the pixels holding its first and its last sample
    /// (tile_map_kernel).
    int* tile_first = nullptr;
    int* tile_last = nullptr;
};

/// One compositing pass: an alpha group and up to kPassColours of its colour channels.
struct PassView {
    const float* alpha = nullptr;
    float* alpha_out = nullptr; ///< nullptr on a group's second and later passes
    int ncol = 0;
    const float* col[kPassColours] = {};
    float* col_out[kPassColours] = {};
    /// Filtered z mode: the slot whose colour is Z times the coverage alpha (simple pixels
    /// composite it; general pixels write the composite of their tidy midpoints instead), or -1.
    int depth_col = -1;
};

/// Statistics of a band that the host reads back to plan the next steps. The fields up to
/// done_unsorted are summed per block (Tally, in this order); the bins are appended to directly.
struct DevStats {
    unsigned long long nonempty;
    unsigned long long max_depth;
    unsigned long long unsorted_pixels;
    unsigned long long unsorted_samples;
    unsigned long long rank_unsorted; ///< unsorted pixels of <= kRankSort samples
    unsigned long long general_pixels;
    unsigned long long general_samples;
    unsigned long long done_pixels;          ///< non-empty pixels finished by a one pass (kDone)
    unsigned long long done_samples;         ///< their samples
    unsigned long long done_unsorted;        ///< of those, pixels it sorted itself
    unsigned long long bin_count[kSortBins]; ///< larger unsorted pixels, per bin
    unsigned long long big_samples;          ///< samples of the last bin's pixels
    unsigned long long deep_long;        ///< places asked of DeepLongList (none past kDeepLongMax)
    unsigned long long deep_long_parts;  ///< the parts of those listed, deep_long_kernel's blocks
    unsigned long long deep_long_left;   ///< of those, the ones deep_long_kernel left or won't walk
    unsigned long long deep_long_walked; ///< of those, the ones deep_long_kernel walks
};

/// The parts a chunk of this many samples can list (each pixel's last part may be short).
__host__ __device__ constexpr uint64_t deep_long_parts_max(uint64_t samples)
{
    return samples / kDeepLongPart + kDeepLongMax;
}

/// The samples every pixel of bin k has more of: 32, 48, 64, 96, ...
__host__ __device__ constexpr uint32_t bin_floor(int bin)
{
    return (bin % 2 ? kRankSort / 2 * 3 : kRankSort) << (bin / 2);
}
/// Bin of an unsorted pixel of n > kRankSort samples: bin k holds (bin_floor(k),
/// bin_floor(k + 1)], the last every larger pixel.
__host__ __device__ inline int sort_bin(uint32_t n)
{
    int bin = 0;
    while (bin < kSortBins - 1 && n > bin_floor(bin + 1))
        ++bin;
    return bin;
}
static_assert(bin_floor(kSortBins - 1) == kBlockSortMax,
              "the block-sorted bins end at kBlockSortMax");
/// Bins 0 to kWarpSortBins - 1 are warp-sorted, (32, 48] to (96, 128].
constexpr int kWarpSortBins = 4;
static_assert(bin_floor(kWarpSortBins) == kWarpSortMax, "the warp-sorted bins end at kWarpSortMax");

#if defined(__CUDACC__)

/// Monotone 32-bit key of a float (IEEE total order, -0 and +0 equal).
__device__ __forceinline__ uint32_t order_key(float f)
{
    uint32_t u = __float_as_uint(f);
    if (f == 0.0f)
        u = 0u;
    return (u & 0x80000000u) ? ~u : (u | 0x80000000u);
}

/// Inverse of order_key.
__device__ __forceinline__ float key_float(uint32_t k)
{
    const uint32_t u = (k & 0x80000000u) ? (k & 0x7fffffffu) : ~k;
    return __uint_as_float(u);
}

/// 64-bit sort key of a sample: Z, then ZBack.
__device__ __forceinline__ uint64_t depth_key(float z, float zback)
{
    return (uint64_t(order_key(z)) << 32) | uint64_t(order_key(zback));
}

/// The largest p in [lo, hi] with off[p] <= i (off non-decreasing, off[lo] <= i): the pixel that
/// holds sample i when lo..hi covers it.
__device__ __forceinline__ int find_pixel(const uint32_t* off, int lo, int hi, uint32_t i)
{
    while (lo < hi) {
        const int mid = lo + (hi - lo + 1) / 2;
        if (off[mid] <= i)
            lo = mid;
        else
            hi = mid - 1;
    }
    return lo;
}

/// Stored index of the sample at sorted position `pos` of a pixel with class bits `flags`.
__device__ __forceinline__ uint32_t stored_index(const BandView& b, uint32_t flags, uint32_t pos)
{
    return (flags & kUnsorted) ? b.order[pos] : pos;
}

/// Effective ZBack of a sample: ZBack < Z (or no ZBack channel) is a point sample at Z, and
/// sorts as (Z, Z), as the reference does.
__device__ __forceinline__ float zback_of(const BandView& b, uint32_t idx, float z)
{
    if (!b.zback)
        return z;
    const float zb = b.zback[idx];
    return zb > z ? zb : z;
}

#endif

} // namespace detail
} // namespace cuda
FPC_NAMESPACE_END
