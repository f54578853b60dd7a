// Deep images with OpenDCX subpixel masks for the tests, and their reference: fpc's
// flatten_reference run on each subpixel's samples, averaged over the 64 subpixels (the rule
// OpenDCX's flattener follows; not OpenDCX's code).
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

/// For each of the 64 subpixels of a pixel, fpc's flatten_reference of the samples that cover
/// it; the pixel's R, G, B, A are their mean (the mean of subpixel composites, as OpenDCX
/// flattens, computed by fpc's reference rather than by OpenDCX). The flags are
/// not read: for images whose flags are all 0.
fpc::FlatImage flatten_reference_per_subpixel(const fpc::DeepImage& masked);

} // namespace fpc_test
