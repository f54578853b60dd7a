// OpenDCX subpixel masks (../shared/research/anchors.md section 5): per-sample 8x8 coverage
// bits, composited per subpixel and then filtered.
//
// Conventions (OpenDCX 2.2.2, DcxSpMask.h and DcxChannelDefs.h):
// - The 64-bit mask is stored as two FLOAT channels holding its bit pattern: `deepabuf.sp1`
//   the low 32 bits, `deepabuf.sp2` the high 32 (OpenDCX 2.2.1 named them `spmask.1` and
//   `spmask.2`). The channels must be FLOAT in the file: half would destroy the bits.
// - Bit `sy * 8 + sx` covers subpixel column sx (left to right) and row sy counted *upwards*
//   from the pixel's bottom edge (OpenDCX is Y-up; EXR rows go down).
// - A sample whose mask is 0 (a legacy sample) or all ones covers the whole pixel.
// - `deepmeta.flags` (or 2.2.1's `spmask.3`) holds the float value of OpenDCX's flag bits
//   (DeepFlags::toFloat). flatten_subpixel_masks honours two of them in every subpixel, in
//   depth order (Z, then the back depth):
//   - matte (0x2): the sample cuts out what is behind it as its alpha says, and adds neither
//     colour nor alpha (OpenDCX's cutout alpha): the subpixel is held out by its matte samples
//     (deep_holdout, volumes included). Z and ids come from the other samples. (OpenDCX's
//     no-overlap path adds a matte sample's own colour; fpc never does.)
//   - additive (0x4): a run of adjacent additive point samples (same matte bit) adds up instead
//     of being laid over one another: it composites as one sample at its first with, per alpha
//     group, alpha S = the sum of its alphas and each colour the sum of its colours, both
//     times 1 / S when S > 1. Other channels are the run's first sample's. Additive volume
//     samples composite as plain samples.
//   The partial-coverage weight (0xff00, already in the colours), the hard-surface bit (0x1:
//   volumes are always composited by SPEC.md section 3) and the reserved bits are not read;
//   without matte or additive samples every sample composites by SPEC.md's rules.
#pragma once

#include <fpc/channel.h>
#include <fpc/config.h>
#include <fpc/deep_image.h>
#include <fpc/exec.h>
#include <fpc/flat_image.h>
#include <fpc/flatten.h>
#include <fpc/resample.h>

#include <string_view>
#include <vector>

FPC_NAMESPACE_BEGIN

/// Subpixels per pixel side of an OpenDCX mask.
constexpr int k_subpixel_mask_size = 8;

/// Whether a channel holds OpenDCX mask or flag bits (deepabuf.sp1, deepabuf.sp2,
/// deepmeta.flags, or 2.2.1's spmask.1 to spmask.3): bit patterns stored as float, which may
/// read as NaN or Inf and are not values (validate_samples skips them).
bool is_subpixel_mask_channel(std::string_view name);

/// Whether the channels carry OpenDCX masks (both halves, under either spelling).
bool has_subpixel_masks(const std::vector<Channel>& channels);

/// The image at 8 times the resolution (both windows scaled by 8), where every subpixel holds
/// the samples of its pixel that cover it, in their stored order, without the mask and flag
/// channels. Sample count grows by the number of subpixels each sample covers (64 for legacy
/// samples). Throws Error(MissingChannel) when the masks are absent and Error(InvalidArgument)
/// when a mask channel is not FLOAT or the flags channel is UINT.
DeepImage expand_subpixel_masks(const DeepImage& src, const Exec& exec = {});

/// Composites every subpixel and filters them to the output: flatten_filtered of
/// expand_subpixel_masks(src), with the matte and additive flags applied (rules above), with
/// the windows and resolution taken relative to src's (an
/// empty display window is src's, so the output has src's size). With no filter given it
/// uses OpenDCX's: a box over the pixel's 64 subpixels (the mean of their composites). Other
/// filters reconstruct from the subpixels at their positions.
FlatImage flatten_subpixel_masks(const DeepImage& src, const ResampleOptions& options = {},
                                 const FlattenOptions& flatten_options = {}, const Exec& exec = {});

FPC_NAMESPACE_END
