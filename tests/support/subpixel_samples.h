// Deep images with OpenDCX subpixel masks for the tests, and OpenDCX's flattener written out
// literally as their reference.
#pragma once

#include <fpc/deep_image.h>
#include <fpc/flat_image.h>

#include <cstdint>
#include <vector>

namespace fpc_test {

/// One sample of a masked image: premultiplied colour, alpha, depth and the 64 mask bits
/// (bit sy * 8 + sx, Y up; 0 covers the whole pixel).
struct MaskedSample {
    float r, g, b, a, z;
    uint64_t mask;
    float flags = 0.0f; ///< deepmeta.flags: OpenDCX stores the bits' integer value as a float
};

/// An image of `width` pixels a row (rows follow, `pixels.size() / width` of them) with float
/// channels R G B A Z deepabuf.sp1 deepabuf.sp2 deepmeta.flags.
fpc::DeepImage masked_image(const std::vector<std::vector<MaskedSample>>& pixels, int width = 0);

/// OpenDCX's flattener, literally: for each of the 64 subpixels of a pixel, the reference
/// flatten of the samples that cover it; the pixel's R, G, B, A are their mean. The flags are
/// not read: for images whose flags are all 0.
fpc::FlatImage per_subpixel_reference(const fpc::DeepImage& masked);

} // namespace fpc_test
