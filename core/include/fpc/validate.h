// Checks of sample values against SPEC.md section 7.
#pragma once

#include <fpc/config.h>
#include <fpc/deep_image.h>

FPC_NAMESPACE_BEGIN

/// Throws Error(InvalidInput) at the first invalid value: NaN or Inf in any float channel,
/// alpha outside [0, 1], negative Z or ZBack. The message names the pixel (x, y), the sample
/// index within the pixel, the channel (in quotes) and the value, e.g.
///   pixel (12, 40) sample 3 channel "A": alpha 1.5 is outside [0, 1]
/// Callers prefix the file and part. A ZBack smaller than Z is legal (a point sample). OpenDCX
/// mask and flag channels hold bit patterns and are not checked (is_subpixel_mask_channel).
/// Runs in parallel over blocks of samples (so one very deep pixel is shared by every thread) on
/// the calling thread's oneTBB arena; the reported value is the first in row order all the same.
void validate_samples(const DeepImage& image);

FPC_NAMESPACE_END
