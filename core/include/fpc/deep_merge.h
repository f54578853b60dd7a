// Deep merge: the samples of N deep images, concatenated per pixel (SPEC.md section 6).
#pragma once

#include <fpc/config.h>
#include <fpc/deep_image.h>
#include <fpc/exec.h>

#include <optional>
#include <string>
#include <vector>

FPC_NAMESPACE_BEGIN

struct MergeOptions {
    /// Names of the inputs for error messages, by input index, used as given (so quote file
    /// names: "\"a.exr\" part 0"); inputs without one are called "input k" (k from 0).
    std::vector<std::string> names;
    /// Alpha read by an input for an output alpha channel it cannot supply (see deep_merge).
    /// Unset: such an input is an error.
    std::optional<float> missing_alpha;
};

/// Merges `inputs` in one pass: every output pixel holds the samples of input 0, then those of
/// input 1, and so on, in their stored order (merging needs no tidiness; pass the result to
/// tidy() for the tidy form: flatten treats it as tidy either way).
/// - Data window: the union of the inputs' data windows. Display window: input 0's.
/// - Channels: the union by name, in order of first appearance; roles and associated alphas
///   from make_channel_table. A name that is UINT in one input and half or float in another
///   is an error; half and float give float. deepImageState: Messy.
/// - An input without a channel reads it as 0, except:
///   - ZBack: the input's Z (a point sample);
///   - an alpha channel: the input's stand-in for it (find_alpha_stand_in in channel.h: the
///     alpha that a colour of that group would find in the input). When none
///     exists: MergeOptions::missing_alpha if set; else 0 when the input has no colour channel
///     composited with that alpha, else Error(MissingChannel) naming the input and channel.
/// - An input with no alpha channel at all is Error(MissingChannel) naming it, unless
///   MergeOptions::missing_alpha is set (SPEC.md section 6: alpha 0 would be wrong).
/// - UINT ids are copied, never blended.
/// Throws Error(InvalidArgument) for no inputs or a null one. Runs on the CPU (oneTBB,
/// Exec::threads), in parallel over rows.
DeepImage deep_merge(const std::vector<const DeepImage*>& inputs, const MergeOptions& options = {},
                     const Exec& exec = {});

FPC_NAMESPACE_END
