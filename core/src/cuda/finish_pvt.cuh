// The per-pixel finish of the CUDA flatten: everything that is not a composite. The front
// sample, the channels under the front/min/max policies (ids among them), Z and ZBack under the
// depth policy and its mode, Nuke's 1/Z, and the outputs of empty and all-zero-alpha pixels.
// Same rules as the CPU (channel_policy.h, flatten.h). Included by the composite kernels and
// flatten_cuda.cu.
#pragma once

#include "cuda/band_pvt.cuh"

#include <fpc/colour_matrix.h>
#include <fpc/detail/sample_math.h>

#include <climits>
#include <cmath>

FPC_NAMESPACE_BEGIN
namespace cuda {
namespace detail {

/// A channel under the front, min or max policy.
struct SelectedView {
    enum Policy : int { Front, Min, Max };
    const float* in_f = nullptr; ///< float input (nullptr: UINT, or back depth)
    const uint32_t* in_u = nullptr;
    float* out_f = nullptr;
    uint32_t* out_u = nullptr;
    int policy = Front;
    bool back = false;  ///< the back depth (ZBack with OpenEXR's rule: below Z reads as Z)
    bool depth = false; ///< Z or ZBack: written through depth_out, filled when empty
};

/// Depth modes, as ZMode in channel_policy.h.
enum FinishDepthMode : int { kDepthFront, kDepthOpaque, kDepthRange, kDepthFiltered };

struct FinishView {
    const float* const* alphas = nullptr; ///< every alpha channel: visibility
    int alpha_count = 0;
    float* const* composited = nullptr; ///< outputs of the composite passes
    int composited_count = 0;
    const SelectedView* selected = nullptr;
    int selected_count = 0;
    float* z_out = nullptr;     ///< Z under the depth policy
    float* zback_out = nullptr; ///< range mode's ZBack
    int depth_mode = kDepthFront;
    const float* coverage = nullptr; ///< coverage alpha (opaque mode)
    /// Filtered mode: the flattened coverage alpha; z_out holds the composited midpoints.
    const float* coverage_out = nullptr;
    bool inverse_depth = false;
    float empty_depth = INFINITY;
    bool general_only = false; ///< the fused PPC pass did every simple pixel
};

__device__ __forceinline__ float depth_out(const FinishView& fv, float z)
{
    return fv.inverse_depth ? 1.0f / z : z;
}

__device__ __forceinline__ bool is_visible(const FinishView& fv, uint32_t idx)
{
    for (int q = 0; q < fv.alpha_count; ++q)
        if (fv.alphas[q][idx] > 0.0f)
            return true;
    return false;
}

/// Z and the front-policy channels of sample `found` (UINT_MAX: none) of pixel p, under the
/// default options (the fused PPC pass: front depth, front ids).
__device__ __forceinline__ void write_front(const BandView& b, const FinishView& fv, uint32_t p,
                                            uint32_t found)
{
    if (fv.z_out)
        fv.z_out[p] = found != UINT_MAX ? b.z[found] : INFINITY;
    for (int q = 0; q < fv.selected_count; ++q) {
        const SelectedView& s = fv.selected[q];
        if (s.out_u)
            s.out_u[p] = found != UINT_MAX ? s.in_u[found] : 0u;
        else
            s.out_f[p] = found != UINT_MAX ? s.in_f[found] : 0.0f;
    }
}

__device__ __forceinline__ float selected_value(const BandView& b, const SelectedView& s,
                                                uint32_t idx)
{
    return s.back ? zback_of(b, idx, b.z[idx]) : s.in_f[idx];
}

/// min or max of a selected channel over the visible samples of [s, e) (stored order).
template <class T, class Read>
__device__ T fold_visible(const FinishView& fv, uint32_t s, uint32_t e, bool max, Read read)
{
    return fpc::detail::fold_visible<T>(
        s, e, max, [&](uint32_t i) { return is_visible(fv, i); }, read);
}

/// Filtered mode, before the composite: Z times the coverage alpha of every sample (rounded to
/// float as the CPU does), a colour of the coverage group.
__global__ void premultiply_depth_kernel(BandView b, const float* coverage, float* out)
{
    const uint32_t i = blockIdx.x * blockDim.x + threadIdx.x;
    if (i < b.nsamp)
        out[i] = __fmul_rn(b.z[i], coverage[i]);
}

__device__ float depth_of_mode(const BandView& b, const FinishView& fv, uint32_t p, uint32_t s,
                               uint32_t e, uint32_t found)
{
    switch (fv.depth_mode) {
    case kDepthFiltered: {
        const float alpha = fv.coverage_out[p];
        return alpha > 0.0f ? fv.z_out[p] / alpha : fv.empty_depth;
    }
    case kDepthOpaque: {
        float best = fv.empty_depth;
        bool seen = false;
        for (uint32_t i = s; i < e; ++i)
            if (fv.coverage[i] >= 1.0f && (!seen || b.z[i] < best)) {
                best = b.z[i];
                seen = true;
            }
        return best;
    }
    case kDepthRange:
        return fold_visible<float>(fv, s, e, false, [&](uint32_t i) { return b.z[i]; });
    default: return b.z[found];
    }
}

/// One thread per pixel, after the composite passes. Every output that the passes do not write
/// is written here once per run.
__global__ void finish_kernel(BandView b, FinishView fv)
{
    const uint32_t p = blockIdx.x * blockDim.x + threadIdx.x;
    if (p >= uint32_t(b.npix))
        return;
    const uint32_t f = b.flags[p];
    if ((f & kDone) || (fv.general_only && !is_general(f)))
        return;
    const uint32_t s = b.off[p], e = b.off[p + 1];
    uint32_t found = UINT_MAX; // first visible sample in sorted order
    for (uint32_t i = s; i < e && found == UINT_MAX; ++i) {
        const uint32_t idx = stored_index(b, f, i);
        if (is_visible(fv, idx))
            found = idx;
    }
    if (found == UINT_MAX) { // empty, or only zero alpha: flattens as an empty pixel
        const float fill = depth_out(fv, fv.empty_depth);
        for (int q = 0; q < fv.composited_count; ++q)
            fv.composited[q][p] = 0.0f;
        if (fv.z_out)
            fv.z_out[p] = fill;
        if (fv.zback_out)
            fv.zback_out[p] = fill;
        for (int q = 0; q < fv.selected_count; ++q) {
            const SelectedView& sv = fv.selected[q];
            if (sv.out_u)
                sv.out_u[p] = 0u;
            else
                sv.out_f[p] = sv.depth ? fill : 0.0f;
        }
        return;
    }
    if (fv.z_out)
        fv.z_out[p] = depth_out(fv, depth_of_mode(b, fv, p, s, e, found));
    if (fv.zback_out)
        fv.zback_out[p] = depth_out(fv, fold_visible<float>(fv, s, e, true, [&](uint32_t i) {
                                        return zback_of(b, i, b.z[i]);
                                    }));
    for (int q = 0; q < fv.selected_count; ++q) {
        const SelectedView& sv = fv.selected[q];
        const bool max = sv.policy == SelectedView::Max;
        if (sv.out_u) {
            const auto read = [&](uint32_t i) { return sv.in_u[i]; };
            sv.out_u[p] = sv.policy == SelectedView::Front
                              ? read(found)
                              : fold_visible<uint32_t>(fv, s, e, max, read);
            continue;
        }
        const auto read = [&](uint32_t i) { return selected_value(b, sv, i); };
        const float v = sv.policy == SelectedView::Front ? read(found)
                                                         : fold_visible<float>(fv, s, e, max, read);
        sv.out_f[p] = sv.depth ? depth_out(fv, v) : v;
    }
}

/// FlattenOptions::colour_matrix (colour_matrix.h) on three composited outputs.
struct MatrixView {
    float* out[3] = {};
    double m[9] = {};
};

/// One thread per pixel, after the finish: the matrix of the composite equals the composite of
/// the converted samples, since the composite is linear in colour.
__global__ void colour_matrix_kernel(MatrixView mv, int npix)
{
    const uint32_t p = blockIdx.x * blockDim.x + threadIdx.x;
    if (p < uint32_t(npix))
        fpc::detail::multiply_colour_matrix(mv.m, mv.out[0][p], mv.out[1][p], mv.out[2][p]);
}

} // namespace detail
} // namespace cuda
FPC_NAMESPACE_END
