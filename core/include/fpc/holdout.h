// Deep holdout: the main image as seen through the holdout image (SPEC.md section 6).
#pragma once

#include <fpc/config.h>
#include <fpc/deep_image.h>
#include <fpc/exec.h>

FPC_NAMESPACE_BEGIN

/// Holds `image` out by `holdout`, volumetrically. Per pixel, the samples of both are tidied
/// together (split at each other's boundaries, coincident ones merged, as tidy() does). For each
/// alpha group, a merged piece j has alpha a_j, of which the main image's share is m_j (its
/// alpha taken as a colour of the merge, the holdout's as 0: Gaffer's DeepHoldout) and its
/// colour share c_j (holdout colours count as 0). With T_j the transmittance of all pieces in
/// front of j, holdout included, the held-out image's flatten must be
///   alpha = sum_j T_j m_j,   colour = sum_j T_j c_j,
/// so a holdout sample partly in front of a main sample attenuates it partly, and several
/// semi-transparent holdout samples attenuate by their accumulated transmittance. The result
/// keeps the pieces holding main material only (holdout samples never reach the output), with
/// alpha T_j m_j / P_j and colour T_j c_j / P_j, where P_j = 1 - sum_{i<j} T_i m_i is the
/// transmittance of the held-out samples in front: then flatten(deep_holdout(a, h)) gives
/// exactly the sums above. (Scaling each sample by the holdout's transmittance, as Nuke does,
/// would not: over is not linear in alpha.) Unpremultiplied colours are unchanged.
/// - Where nothing of the main image's coverage gets through, every held-out sample has alpha
///   0 and the pixel flattens as empty (SPEC.md section 4), emission of zero-alpha main
///   samples included.
/// - Windows and channels are the main image's; holdout pixels outside them are ignored.
/// - Pixels where the holdout has no sample with non-zero alpha keep the main samples as they
///   are, so holding out by an empty image is the identity. Other pixels are tidy. state():
///   Tidy when every pixel was tidied, else the main image's.
/// - The holdout's alpha for each main alpha group is found as deep_merge finds a missing alpha
///   (find_alpha_stand_in); its other channels are not read.
/// - Ids of a piece come from its first main part with non-zero alpha; never blended. So do
///   OpenDCX's mask and flag bits (is_subpixel_mask_channel).
/// Throws Error(MissingChannel) when either image has no alpha, a main colour channel has no
/// alpha, or the holdout has no alpha for a main alpha group. Runs on the CPU (oneTBB,
/// Exec::threads, in parallel over pixels) under Backend::Cpu and Backend::Auto, on the GPU
/// under Backend::Cuda (Error(NoDevice) without a usable device), with the same samples and
/// ids and values equal to float rounding.
DeepImage deep_holdout(const DeepImage& image, const DeepImage& holdout, const Exec& exec = {});

FPC_NAMESPACE_END
