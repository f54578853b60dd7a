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

struct BandAccess {
    const uint64_t* offsets = nullptr;
    const float* z = nullptr;         ///< nullptr without Z: every sample sits at depth 0
    const float* zback = nullptr;     ///< nullptr without ZBack
    std::vector<const float*> alpha;  ///< per alpha group
    std::vector<const float*> colour; ///< per FlattenLayout::colours entry
    std::vector<int> colour_group;    ///< alpha group of each colour
    std::vector<std::vector<int>> group_colours; ///< colours of each alpha group
    std::vector<const uint32_t*> id;             ///< per FlattenLayout::ids entry

    std::vector<float*> alpha_out;
    std::vector<float*> colour_out;
    float* z_out = nullptr;
    std::vector<uint32_t*> id_out;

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
    int64_t dst_index(int64_t p) const
    {
        return dst_first + (p / src_width) * dst_stride + (p % src_width);
    }
};

BandAccess make_band_access(const DeepImage& src, FlatImage& dst,
                            const detail::FlattenLayout& layout);

} // namespace cpu
FPC_NAMESPACE_END
