// The CPU finish of FlattenOptions::colour_matrix (colour_matrix.h).
#pragma once

#include <fpc/box.h>
#include <fpc/config.h>
#include <fpc/flat_image.h>

#include <array>

FPC_NAMESPACE_BEGIN
namespace cpu {

/// Replaces channels out[0..2] of dst's pixels inside `window` by m times them, on oneTBB.
void apply_colour_matrix(FlatImage& dst, const Box2i& window, const std::array<int, 3>& out,
                         const std::array<double, 9>& m);

} // namespace cpu
FPC_NAMESPACE_END
