// OpenDCX's per-sample surface flags (`deepmeta.flags`, DcxDeepFlags.h) applied to the subpixels
// of flatten_subpixel_masks (subpixel_mask.h states the rules).
#pragma once

#include <fpc/config.h>
#include <fpc/deep_image.h>
#include <fpc/exec.h>

#include <cstdint>

FPC_NAMESPACE_BEGIN
namespace detail {

/// DeepFlags' bits: a matte sample cuts out what is behind it; an additive one adds to the
/// adjacent additive samples instead of being laid over them.
constexpr uint32_t k_matte_flag = 0x2;
constexpr uint32_t k_additive_flag = 0x4;

/// The bits of a flags value: OpenDCX stores them as the float value of the integer
/// (DeepFlags::fromFloat, floor). Anything that is not such a value (negative, NaN, beyond
/// float's exact integers) has no flags.
uint32_t deep_flags_of(float value);

/// Whether any sample of `image` has the matte or the additive bit in channel `flags`.
bool has_surface_flags(const DeepImage& image, int flags);

/// `image` (each pixel a subpixel of expand_subpixel_masks, with the flags channel `flags`
/// kept) with its flags applied, ready for a plain flatten, without the flags channel:
/// runs of adjacent additive point samples merged, matte samples held out (deep_holdout).
DeepImage apply_surface_flags(const DeepImage& image, int flags, const Exec& exec);

} // namespace detail
FPC_NAMESPACE_END
