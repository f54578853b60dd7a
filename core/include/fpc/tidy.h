// Tidy: the sorted, non-overlapping form of a deep image (SPEC.md sections 2 and 3).
#pragma once

#include <fpc/config.h>
#include <fpc/deep_image.h>
#include <fpc/exec.h>

FPC_NAMESPACE_BEGIN

/// Optional sample pruning of tidy(). Both kinds drop whole tidy samples.
struct TidyOptions {
    /// Drop samples whose every alpha and every colour value is exactly 0. Exact: such a sample
    /// changes no flattened value under any channel policy or z mode.
    bool prune_transparent = false;
    /// Drop the samples behind the first one at which every alpha group's accumulated alpha
    /// (front-to-back over of the tidy samples) has reached `occluded_threshold`, or is
    /// exactly opaque (a sample of alpha 1 was met).
    bool prune_occluded = false;
    /// In (0, 1]. At 1 only exact opacity counts and pruning is exact for composite channels,
    /// front-mode Z, opaque and filtered Z and ids. Below 1 the flattened result changes by at
    /// most 1 - threshold in every alpha and by at most (1 - threshold) * sum(|c|) over the
    /// dropped samples in a colour c (at most 1 - threshold for colours no brighter than their
    /// alpha). Min, max and range outputs look at every visible sample and may change either way.
    float occluded_threshold = 1.0f;
};

/// The tidy form of src: per pixel, samples sorted by (Z, ZBack), every volume split at every
/// other sample's Z and ZBack, coincident samples merged (SPEC.md section 3, in double, opaque
/// exact), then pruned as `options` ask. Same windows and channels as src; state() is Tidy.
/// - A volume that nothing cuts and a point that nothing coincides with keep their values
///   bit for bit; so tidy(tidy(x)) == tidy(x).
/// - Points are written with ZBack = Z (a stored ZBack below Z means a point).
/// - A merged sample's UINT ids are those of its first part (in sorted order) with non-zero
///   alpha in any group, else of its first part: ids are never blended. OpenDCX's mask and
///   flag channels (is_subpixel_mask_channel) are bit patterns, copied from that part too.
/// - flatten(tidy(x)) == flatten(x) to float rounding.
/// Throws Error(MissingChannel) when src has no alpha channel or a colour channel has no
/// associated alpha, Error(InvalidArgument) for an occluded_threshold outside (0, 1].
/// Runs on the CPU (oneTBB, Exec::threads, in parallel over pixels) under Backend::Cpu and
/// Backend::Auto, on the GPU under Backend::Cuda (Error(NoDevice) without a usable device),
/// with the same pieces, ids and pruning and values equal to float rounding.
DeepImage tidy(const DeepImage& src, const TidyOptions& options = {}, const Exec& exec = {});

FPC_NAMESPACE_END
