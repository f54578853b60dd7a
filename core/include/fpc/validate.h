// Checks of sample values against SPEC.md section 7, and the policy for invalid input.
//
// Invalid input, every case of SPEC.md section 7, and what each policy does with it
// (--invalid=error|clamp|drop; the default is error). A ZBack below Z is valid (a point).
//
//   case                                   error   clamp                     drop
//   NaN alpha                              reject  0                         the sample
//   alpha below 0 (-inf included)          reject  0                         the sample
//   alpha above 1 (+inf included)          reject  1                         the sample
//   NaN colour or auxiliary value          reject  0                         the sample
//   +inf / -inf colour or auxiliary value  reject  FLT_MAX / -FLT_MAX        the sample
//   negative Z or ZBack (-inf included)    reject  0                         the sample
//   +inf Z or ZBack                        reject  FLT_MAX                   the sample
//   NaN Z or ZBack                         reject  the sample (no depth is   the sample
//                                                  nearer NaN than another)
//   no alpha channel, for an operation     always Error(MissingChannel); deep_merge takes a
//     that needs one                       supplied alpha (MergeOptions::missing_alpha)
//   a flat image where a deep one is       always Error(NotDeep)
//     required
//   sample counts that do not fit memory   always Error(OutOfMemory)
//   truncated or corrupt file              always Error(Corrupt)
//
// "reject" is Error(InvalidInput) naming file, part, pixel (x, y), sample and channel; dropping
// removes the whole sample from every channel. UINT channels and OpenDCX mask and flag
// channels (bit patterns, is_subpixel_mask_channel) are never checked. No operation crashes,
// hangs or writes a partial file over an existing one on any of these (writers write a
// temporary file and rename it).
#pragma once

#include <fpc/config.h>
#include <fpc/deep_image.h>

#include <cstdint>
#include <string>
#include <string_view>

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

/// What to do with invalid sample values (table at the top of this header).
enum class InvalidPolicy { Error, Clamp, Drop };
const char* to_string(InvalidPolicy policy) noexcept;
/// Parses "error", "clamp" or "drop"; throws Error(InvalidArgument) naming the bad word and the
/// valid ones.
InvalidPolicy parse_invalid_policy(std::string_view word);

/// What apply_invalid_policy changed.
struct InvalidReport {
    uint64_t values_clamped = 0;
    uint64_t samples_dropped = 0;
};

/// Applies `policy` to every sample of `image` (table at the top of this header). `source`
/// names where the image comes from, file and part, and starts every message, e.g.
///   "in.exr" part 0: pixel (12, 40) sample 3 channel "A": alpha 1.5 is outside [0, 1]
/// Error: throws Error(InvalidInput) at the first invalid value (validate_samples) and leaves
/// the image unchanged. Clamp and Drop repair the image in place; dropping keeps the order of
/// the other samples (and so the image's state).
InvalidReport apply_invalid_policy(DeepImage& image, InvalidPolicy policy,
                                   const std::string& source);

FPC_NAMESPACE_END
