// Sorting the unsorted pixels of a band (stable by Z, then ZBack) into BandView::order.
// Dispatch layer: plan -> workspace size -> run, one layout routine for both (STYLE 6).
#pragma once

#include "cuda/band_pvt.cuh"

#include <cstddef>
#include <cstdint>

FPC_NAMESPACE_BEGIN
namespace cuda {
namespace detail {

/// What the stats kernel found: how many unsorted pixels of each size class, and the device
/// lists of the larger ones (one list per bin, any order).
struct SortPlan {
    uint64_t rank_pixels = 0;           ///< unsorted pixels of 2..kRankSort samples
    uint64_t bin_count[kSortBins] = {}; ///< larger unsorted pixels per bin
    uint64_t big_samples = 0;           ///< samples of the last bin's pixels
    const uint32_t* bin_list[kSortBins] = {};
};

/// Device workspace run_sort needs for `plan` over `band`.
size_t sort_workspace_bytes(const BandView& band, const SortPlan& plan);

/// Writes, for every pixel with kUnsorted (the band's tile map written), order[off[p] + k] = stored
/// index of its k-th sample in (Z, ZBack) order, ties in stored order. The shallowest pixels are
/// ranked in shared memory; the listed ones sorted one warp (bitonic) or one block (radix) per
/// pixel, the largest (past kBlockSortMax samples) together: one device-wide radix sort of their
/// samples by (pixel, depth), or with ZBack and more than one such pixel, by depth and then stably
/// by pixel.
void run_sort(const BandView& band, const SortPlan& plan, void* workspace, cudaStream_t stream);

} // namespace detail
} // namespace cuda
FPC_NAMESPACE_END
