// BandAccess: the raw arrays of one band and of its destination, resolved once from a
// FlattenLayout so that the per-pixel code does no lookups.
#pragma once

#include "flatten_layout_pvt.h"

#include <fpc/deep_image.h>
#include <fpc/flat_image.h>

#include <cstdint>
#include <vector>

FPC_NAMESPACE_BEGIN
namespace cpu {

/// A front, min or max output (FlattenLayout::Selected) as raw arrays: exactly one of the
/// float and uint pairs is set.
struct SelectedAccess {
    const float* in_f = nullptr;
    const uint32_t* in_u = nullptr;
    float* out_f = nullptr;
    uint32_t* out_u = nullptr;
    ChannelPolicy policy = ChannelPolicy::Front;
    bool depth = false; ///< Z or ZBack: fill and 1/z apply
    bool back = false;  ///< ZBack: read as the back depth (at least Z)
};

struct BandAccess {
    const uint64_t* offsets = nullptr;
    const float* z = nullptr;         ///< nullptr without Z: every sample sits at depth 0
    const float* zback = nullptr;     ///< nullptr without ZBack
    std::vector<const float*> alpha;  ///< per alpha group
    std::vector<const float*> colour; ///< per FlattenLayout::colours entry, then, in filtered
                                      ///< z mode, each sample's Z times its coverage alpha (the
                                      ///< tidy midpoint of a point; general pixels replace it)
    std::vector<int> colour_group;    ///< alpha group of each colour
    std::vector<std::vector<int>> group_colours; ///< colours of each alpha group
    std::vector<SelectedAccess> selected;

    std::vector<float*> alpha_out; ///< per group; nullptr when the alpha is not composited
    std::vector<float*> colour_out;
    float* z_out = nullptr;     ///< Z under the depth policy
    float* zback_out = nullptr; ///< ZBack under the depth policy (range mode)
    ZMode z_mode = ZMode::Front;
    int coverage_group = -1;
    /// Filtered mode: the coverage group's flattened alpha, per band pixel p.
    float* coverage_alpha = nullptr;
    bool inverse_depth = false;
    float empty_depth = 0.0f;

    int64_t pixel_count = 0;
    int src_width = 0;
    int64_t dst_first = 0;  ///< dst index of the band's first pixel
    int64_t dst_stride = 0; ///< dst row length
    int groups() const { return int(alpha.size()); }

    uint32_t samples(int64_t p) const { return uint32_t(offsets[p + 1] - offsets[p]); }
    float depth(uint64_t i) const { return z ? z[i] : 0.0f; }
    /// Back depth with OpenEXR's rule: ZBack < Z (or no ZBack) is a point at Z.
    float depth_back(uint64_t i) const
    {
        const float front = depth(i);
        return zback && zback[i] > front ? zback[i] : front;
    }
    /// A depth as written: 1/z when inverse_depth.
    float depth_out(float value) const { return inverse_depth ? 1.0f / value : value; }
    int64_t dst_index(int64_t p) const
    {
        return dst_first + (p / src_width) * dst_stride + (p % src_width);
    }
};

/// Resolves the band's arrays. `premultiplied_depths` (one per sample of src) is read in
/// filtered mode and `coverage_alpha` (one per pixel of src) written there; both may be empty
/// otherwise.
BandAccess make_band_access(const DeepImage& src, FlatImage& dst,
                            const detail::FlattenLayout& layout,
                            const std::vector<float>& premultiplied_depths,
                            std::vector<float>& coverage_alpha);

} // namespace cpu
FPC_NAMESPACE_END
