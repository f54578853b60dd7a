#include "cpu/band_access_pvt.h"

FPC_NAMESPACE_BEGIN
namespace cpu {

BandAccess make_band_access(const DeepImage& src, FlatImage& dst,
                            const detail::FlattenLayout& layout,
                            const std::vector<float>& premultiplied_depths,
                            std::vector<float>& coverage_alpha)
{
    BandAccess band;
    band.offsets = src.offsets();
    band.z = layout.z >= 0 ? src.floats(layout.z) : nullptr;
    band.zback = layout.zback >= 0 ? src.floats(layout.zback) : nullptr;
    band.z_out = layout.z_out >= 0 ? dst.floats(layout.z_out) : nullptr;
    band.zback_out = layout.zback_out >= 0 ? dst.floats(layout.zback_out) : nullptr;
    band.z_mode = layout.z_mode;
    band.coverage_group = layout.coverage_group;
    band.inverse_depth = layout.inverse_depth;
    band.empty_depth = layout.empty_depth;
    for (const auto& g : layout.groups) {
        band.alpha.push_back(src.floats(g.alpha_in));
        band.alpha_out.push_back(g.alpha_out >= 0 ? dst.floats(g.alpha_out) : nullptr);
    }
    band.group_colours.resize(layout.groups.size());
    const auto add_colour = [&](const float* in, float* out, int group) {
        band.group_colours[size_t(group)].push_back(int(band.colour.size()));
        band.colour.push_back(in);
        band.colour_group.push_back(group);
        band.colour_out.push_back(out);
    };
    for (const auto& c : layout.colours)
        add_colour(src.floats(c.in), dst.floats(c.out), c.group);
    if (band.z_out && band.z_mode == ZMode::Filtered) {
        // Premultiplied depths composite into Z; a last pass divides by the alpha.
        add_colour(premultiplied_depths.data(), band.z_out, band.coverage_group);
        coverage_alpha.resize(size_t(src.pixel_count()));
        band.coverage_alpha = coverage_alpha.data();
    }
    for (const auto& s : layout.selected) {
        SelectedAccess a;
        const bool uint = src.channels()[size_t(s.in)].type == PixelType::Uint;
        if (uint) {
            a.in_u = src.uints(s.in);
            a.out_u = dst.uints(s.out);
        } else {
            a.in_f = src.floats(s.in);
            a.out_f = dst.floats(s.out);
        }
        a.policy = s.policy;
        a.depth = s.role == ChannelRole::Z || s.role == ChannelRole::ZBack;
        a.back = s.role == ChannelRole::ZBack;
        band.selected.push_back(a);
    }
    const Box2i& w = src.data_window();
    band.pixel_count = src.pixel_count();
    band.src_width = w.width();
    band.dst_stride = dst.data_window().width();
    band.dst_first = w.empty() ? 0 : dst.pixel_index(w.xmin, w.ymin);
    return band;
}

} // namespace cpu
FPC_NAMESPACE_END
