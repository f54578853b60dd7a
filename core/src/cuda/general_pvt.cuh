// The general path: pixels with volume samples or coincident depths, composited by the
// continuous formulation of docs/ARCHITECTURE.md with device-wide segmented primitives
// (fragment-parallel: a pixel of 100,000 samples is shared by the whole GPU).
#pragma once

#include "cuda/band_pvt.cuh"

#include <cstddef>
#include <cstdint>

FPC_NAMESPACE_BEGIN
namespace cuda {
namespace detail {

struct GeneralPlan {
    int npix = 0;                ///< pixels of the band
    uint32_t pixels = 0;         ///< general pixels (is_general, non-empty)
    uint32_t samples = 0;        ///< their samples
    bool filtered_depth = false; ///< a pass has a depth_col (filtered z mode)
};

/// Device workspace run_general needs for `plan`.
size_t general_workspace_bytes(const GeneralPlan& plan);

/// Writes alpha and colour outputs of every general pixel for the given passes (consecutive
/// passes of one alpha group share its weights). A pass's depth_col gets, instead of its
/// colour's composite, the composite of the tidy midpoints: sum over events of T * alpha *
/// midpoint (a point event's depth, an interval's centre), as the CPU sweep computes it.
void run_general(const BandView& band, const GeneralPlan& plan, const PassView* passes,
                 int pass_count, void* workspace, cudaStream_t stream);

} // namespace detail
} // namespace cuda
FPC_NAMESPACE_END
