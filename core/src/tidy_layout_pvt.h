// TidyLayout: which channel plays which part in tidy() (ChannelGroups: alpha groups, ids, OpenDCX
// masks), resolved and checked once, for the CPU tidy (tidy.cpp) and the CUDA one
// (cuda/tidy_cuda.cu). Plain C++.
#pragma once

#include "channel_groups_pvt.h"

#include <fpc/deep_image.h>

FPC_NAMESPACE_BEGIN
namespace detail {

using TidyLayout = ChannelGroups;

/// The layout of src. Throws Error(MissingChannel) when src has no alpha channel or a colour
/// channel has no associated alpha.
TidyLayout make_tidy_layout(const DeepImage& src);

} // namespace detail
FPC_NAMESPACE_END
