// Shared deep-sample math (SPEC.md section 3): one copy for the reference, oneTBB and CUDA.
// Plain header: no OpenEXR, Imath or OIIO includes, so .cu files can use it.
#pragma once

#include <fpc/config.h>

#include <cfloat>
#include <cmath>

FPC_NAMESPACE_BEGIN
namespace detail {

/// Alpha at or below FLT_MIN splits linearly, as in OpenEXR's splitVolumeSample.
template <class T> FPC_HD inline bool is_transparent(T alpha)
{
    return alpha <= T(FLT_MIN);
}
/// Exactly opaque (alpha >= 1). Opacity must survive merging exactly (SPEC.md section 3).
template <class T> FPC_HD inline bool is_opaque(T alpha)
{
    return alpha >= T(1);
}

/// Alpha of the fraction x in (0, 1) of a volume sample of alpha a:
/// -expm1(x * log1p(-a)); 0 when transparent; 1 when opaque.
template <class T> FPC_HD inline T split_alpha(T alpha, T x)
{
    if (is_transparent(alpha))
        return T(0);
    if (is_opaque(alpha))
        return T(1);
    return -expm1(x * log1p(-alpha));
}

/// Factor applied to a colour for the fraction x of its sample: split_alpha / a; x when
/// transparent; 1 when opaque (both parts of an opaque sample keep its colour).
template <class T> FPC_HD inline T split_colour_scale(T alpha, T x)
{
    if (is_transparent(alpha))
        return x;
    if (is_opaque(alpha))
        return T(1);
    return split_alpha(alpha, x) / alpha;
}

/// Optical depth u = -log1p(-a) of a sample: 0 when transparent, +inf when opaque.
template <class T> FPC_HD inline T optical_depth(T alpha)
{
    if (is_transparent(alpha))
        return T(0);
    if (is_opaque(alpha))
        return T(INFINITY);
    return -log1p(-alpha);
}

/// Emission weight v = u / a of a non-opaque sample (1 when transparent): the colour a sample
/// contributes per unit of optical depth, relative to its premultiplied colour.
template <class T> FPC_HD inline T emission_weight(T alpha)
{
    if (is_transparent(alpha))
        return T(1);
    return optical_depth(alpha) / alpha;
}

/// Alpha of an optical depth: -expm1(-u).
template <class T> FPC_HD inline T alpha_of_depth(T depth)
{
    return -expm1(-depth);
}

/// (1 - exp(-x)) / x, and 1 at x = 0: how much of the light emitted uniformly through a slab of
/// optical depth x leaves it.
template <class T> FPC_HD inline T escape_ratio(T x)
{
    return x > T(1e-12) ? -expm1(-x) / x : T(1) - T(0.5) * x;
}

/// Merge weight w = a / (u1 + u2 + ...), and 1 when the depths sum to 0 (SPEC.md section 3):
/// a merged non-opaque sample's colour is w * sum(c_k * v_k). Callers merging three or more
/// samples must carry the summed optical depth, not recompute it from the merged alpha: near
/// opacity -log1p(-a) of a rounded alpha loses the depth, and the fold stops being associative.
template <class T> FPC_HD inline T merge_weight(T merged_alpha, T depth_sum)
{
    return depth_sum > T(0) ? merged_alpha / depth_sum : T(1);
}

/// Front-to-back "over" of one sample onto an accumulation: C += (1 - A) c, A += (1 - A) a.
/// Nothing is added once A has reached 1 (no NaN from 0 * Inf behind an opaque sample).
template <class T> FPC_HD inline void over(T& acc_alpha, T& acc_colour, T alpha, T colour)
{
    if (acc_alpha >= T(1))
        return;
    const T t = T(1) - acc_alpha;
    acc_colour += t * colour;
    acc_alpha += t * alpha;
}

/// The least (max = false) or greatest value of read(i) over the samples i in [first, last)
/// with visible(i), T(0) when there are none: the min and max channel policies
/// (channel_policy.h), on the CPU and the GPU alike.
template <class T, class Index, class Visible, class Read>
FPC_HD T fold_visible(Index first, Index last, bool max, Visible visible, Read read)
{
    bool seen = false;
    T best = T(0);
    for (Index i = first; i < last; ++i) {
        if (!visible(i))
            continue;
        const T v = read(i);
        if (!seen || (max ? v > best : v < best))
            best = v;
        seen = true;
    }
    return best;
}

} // namespace detail
FPC_NAMESPACE_END
