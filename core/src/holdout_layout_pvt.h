// HoldoutLayout: which channels of the main and holdout images deep_holdout() reads, resolved
// and checked once, and the per-pixel helpers the CPU (holdout.cpp) and CUDA
// (cuda/holdout_cuda.cu) versions share. Plain C++.
#pragma once

#include "channel_groups_pvt.h"

#include <fpc/deep_image.h>

#include <cstdint>
#include <vector>

FPC_NAMESPACE_BEGIN
namespace detail {

/// The main image's channel groups, and what the holdout gives each group.
struct HoldoutLayout : ChannelGroups {
    int holdout_z = -1, holdout_zback = -1;
    std::vector<int> holdout_alphas; ///< the holdout's alpha for each group
};

/// The layout of holding `image` out by `holdout`. Throws Error(MissingChannel) as
/// deep_holdout() documents.
HoldoutLayout make_holdout_layout(const DeepImage& image, const DeepImage& holdout);

/// The pixel of one image at (x, y): its first sample and count (0 outside its window).
struct PixelRef {
    uint64_t first = 0;
    uint32_t count = 0;
};
PixelRef pixel_at(const DeepImage& image, int x, int y);

/// Whether the holdout has a sample with non-zero alpha (in the alpha of any group) at (x, y).
bool holds_out(const DeepImage& holdout, const HoldoutLayout& layout, int x, int y);

/// Copies pixel p's samples of src to the same pixel of dst (same windows and channels).
void copy_pixel(const DeepImage& src, int64_t p, DeepImage& dst);

} // namespace detail
FPC_NAMESPACE_END
