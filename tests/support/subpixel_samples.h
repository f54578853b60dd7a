// Deep images with OpenDCX subpixel masks for the tests, and their reference: fpc's
// flatten_reference run on each subpixel's samples, averaged over the 64 subpixels (the rule
// OpenDCX's flattener follows; not OpenDCX's code).
#pragma once

#include <fpc/deep_image.h>
#include <fpc/flat_image.h>

#include <gtest/gtest.h>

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

/// The raw bits of sample i of float channel c.
uint32_t float_bits(const fpc::DeepImage& image, int c, uint64_t i);

/// One pixel: a volume sample (Z 1 to 3, alpha 0.5, over columns 0 to 5 of the bottom four
/// rows and the whole top four, whose high mask half 0xffffffff reads as NaN; flags 1, the
/// hard-surface bit) and a matte point sample at Z 2 inside it (alpha 1, over the left half;
/// flags 2). Tidy splits the volume at 2. Channels R G B A Z ZBack deepabuf.sp1 deepabuf.sp2
/// deepmeta.flags.
fpc::DeepImage masked_volume_and_point();

/// `image` with deepabuf.sp1, deepabuf.sp2 and deepmeta.flags appended, each sample's bits
/// drawn from `seed`: zero (a legacy sample), all ones (NaN as a float), an infinity's or a
/// random pattern.
fpc::DeepImage with_random_masks(const fpc::DeepImage& image, uint64_t seed);

/// Whether sample i of `got` carries exactly the mask and flag bits of sample `from` of `src`.
::testing::AssertionResult same_mask_bits(const fpc::DeepImage& got, uint64_t i,
                                          const fpc::DeepImage& src, uint64_t from);

/// Whether `got` and `ref` have the same sample counts and, sample by sample, exactly the same
/// mask and flag bits.
::testing::AssertionResult mask_bits_equal(const fpc::DeepImage& got, const fpc::DeepImage& ref);

} // namespace fpc_test
