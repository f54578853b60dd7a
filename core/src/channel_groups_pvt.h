// ChannelGroups: how the channels of a deep image take part in a weighted sum over its samples,
// resolved and checked once for every operation that merges or composites samples: flatten's
// layout (flatten_layout.cpp) and the CUDA channel plan, tidy (tidy_layout_pvt.h) and
// deep_holdout (holdout_layout_pvt.h), on the CPU and in CUDA. Plain C++.
#pragma once

#include <fpc/deep_image.h>

#include <string>
#include <vector>

FPC_NAMESPACE_BEGIN
namespace detail {

struct ChannelGroups {
    int z = -1;     ///< the Z channel, -1 when absent
    int zback = -1; ///< the ZBack channel, -1 when absent
    /// One alpha group per alpha channel, in channel order: its alpha and its colour channels
    /// (in channel order), which are weighted with that alpha.
    std::vector<int> alphas;
    std::vector<std::vector<int>> colours;
    std::vector<int> ids; ///< UINT ids: taken from one sample, never blended
    /// OpenDCX's mask and flag channels (is_subpixel_mask_channel): bit patterns, not
    /// premultiplied values, so never weighted (that would rewrite the bits) and never colours
    /// of a group; tidy and holdout copy them from the ids' sample, flatten leaves them out.
    std::vector<int> masks;
};

/// The groups of `channels`. Throws Error(MissingChannel) "<operation>: <image> has no alpha
/// channel" (naming a colour channel that needed one, if any) when there is none, and naming
/// the channel when a colour channel (masks aside) has no associated alpha.
ChannelGroups make_channel_groups(const std::vector<Channel>& channels,
                                  const std::string& operation, const std::string& image);

} // namespace detail
FPC_NAMESPACE_END
