// The oneTBB flatten schedules.
#pragma once

#include "flatten_layout_pvt.h"

#include <fpc/deep_image.h>
#include <fpc/flat_image.h>
#include <fpc/flatten.h>

FPC_NAMESPACE_BEGIN
namespace cpu {

/// Flattens src into dst with the given (resolved, not Auto) schedule on the calling thread's
/// oneTBB arena.
void flatten(FlatImage& dst, const DeepImage& src, const detail::FlattenLayout& layout,
             Schedule schedule);

} // namespace cpu
FPC_NAMESPACE_END
