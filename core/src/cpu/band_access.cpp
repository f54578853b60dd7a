#include "cpu/band_access_pvt.h"

FPC_NAMESPACE_BEGIN
namespace cpu {

BandAccess make_band_access(const DeepImage& src, FlatImage& dst,
                            const detail::FlattenLayout& layout)
{
    BandAccess band;
    band.offsets = src.offsets();
    band.z = layout.z >= 0 ? src.floats(layout.z) : nullptr;
    band.zback = layout.zback >= 0 ? src.floats(layout.zback) : nullptr;
    band.z_out = layout.z_out >= 0 ? dst.floats(layout.z_out) : nullptr;
    for (const auto& g : layout.groups) {
        band.alpha.push_back(src.floats(g.alpha_in));
        band.alpha_out.push_back(dst.floats(g.alpha_out));
    }
    band.group_colours.resize(layout.groups.size());
    for (const auto& c : layout.colours) {
        band.group_colours[size_t(c.group)].push_back(int(band.colour.size()));
        band.colour.push_back(src.floats(c.in));
        band.colour_group.push_back(c.group);
        band.colour_out.push_back(dst.floats(c.out));
    }
    for (const auto& id : layout.ids) {
        band.id.push_back(src.uints(id.in));
        band.id_out.push_back(dst.uints(id.out));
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
