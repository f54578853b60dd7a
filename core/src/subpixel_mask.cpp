// OpenDCX subpixel masks: expansion to a deep image at 8x resolution, then the filtered flatten.
#include "deep_flags_pvt.h"

#include <fpc/error.h>
#include <fpc/subpixel_mask.h>

#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <cstring>
#include <string>

FPC_NAMESPACE_BEGIN
namespace {

constexpr int k_size = k_subpixel_mask_size;
constexpr uint64_t k_all = ~uint64_t(0);

/// The mask and flag channels under OpenDCX 2.2.2's names, else 2.2.1's; -1 when absent.
struct MaskChannels {
    int low = -1;
    int high = -1;
    int flags = -1;
};

MaskChannels find_mask_channels(const std::vector<Channel>& channels)
{
    const auto find = [&](const char* name, const char* old_name) {
        const int c = find_channel(channels, name);
        return c >= 0 ? c : find_channel(channels, old_name);
    };
    return {find("deepabuf.sp1", "spmask.1"), find("deepabuf.sp2", "spmask.2"),
            find("deepmeta.flags", "spmask.3")};
}

uint64_t mask_of(const float* low, const float* high, uint64_t i)
{
    uint32_t lo = 0, hi = 0;
    std::memcpy(&lo, &low[i], sizeof lo);
    std::memcpy(&hi, &high[i], sizeof hi);
    const uint64_t mask = uint64_t(lo) | (uint64_t(hi) << 32);
    return mask == 0 ? k_all : mask; // a legacy sample covers the whole pixel
}

/// Bit of the subpixel at column sx and EXR row ry (counted downwards) of a pixel.
uint64_t subpixel_bit(int sx, int ry)
{
    return uint64_t(1) << ((k_size - 1 - ry) * k_size + sx);
}

Box2i scaled(const Box2i& b)
{
    if (b.empty())
        return b;
    return {b.xmin * k_size, b.ymin * k_size, (b.xmax + 1) * k_size - 1, (b.ymax + 1) * k_size - 1};
}

} // namespace

bool is_subpixel_mask_channel(std::string_view name)
{
    for (const char* n :
         {"deepabuf.sp1", "deepabuf.sp2", "deepmeta.flags", "spmask.1", "spmask.2", "spmask.3"})
        if (name == n)
            return true;
    return false;
}

bool has_subpixel_masks(const std::vector<Channel>& channels)
{
    const MaskChannels m = find_mask_channels(channels);
    return m.low >= 0 && m.high >= 0;
}

namespace {

/// src's mask and flag channels. Throws Error(MissingChannel) when the masks are absent and
/// Error(InvalidArgument) when a mask channel is not FLOAT or the flags channel is UINT (OpenDCX
/// writes the flags as the float value of their bits, DeepFlags::toFloat).
MaskChannels checked_mask_channels(const DeepImage& src)
{
    const MaskChannels m = find_mask_channels(src.channels());
    if (m.low < 0 || m.high < 0)
        throw Error(ErrorCode::MissingChannel,
                    "no subpixel masks: the image has no \"deepabuf.sp1\" and \"deepabuf.sp2\" "
                    "(or \"spmask.1\" and \"spmask.2\") channels");
    for (int c : {m.low, m.high})
        if (src.channels()[size_t(c)].type != PixelType::Float)
            throw Error(ErrorCode::InvalidArgument, "subpixel mask channel \"" +
                                                        src.channels()[size_t(c)].name + "\" is " +
                                                        to_string(src.channels()[size_t(c)].type) +
                                                        ": masks must be stored as float");
    if (m.flags >= 0 && src.channels()[size_t(m.flags)].type == PixelType::Uint)
        throw Error(ErrorCode::InvalidArgument,
                    "subpixel flags channel \"" + src.channels()[size_t(m.flags)].name +
                        "\" is uint: OpenDCX stores the flags as float");
    return m;
}

/// expand_subpixel_masks, keeping the flags channel when `keep_flags`.
DeepImage expand(const DeepImage& src, const Exec& exec, bool keep_flags)
{
    const MaskChannels m = checked_mask_channels(src);
    std::vector<ChannelSpec> specs;
    std::vector<int> from; // source channel of each output channel
    for (int c = 0; c < src.channel_count(); ++c) {
        if (c == m.low || c == m.high || (c == m.flags && !keep_flags))
            continue;
        specs.push_back({src.channels()[size_t(c)].name, src.channels()[size_t(c)].type});
        from.push_back(c);
    }
    DeepImage out(scaled(src.data_window()), scaled(src.display_window()),
                  make_channel_table(specs));
    out.set_state(src.state()); // a subset of sorted, non-overlapping samples stays so
    const Box2i& w = src.data_window();
    const int out_width = out.data_window().width();
    const float* low = src.floats(m.low);
    const float* high = src.floats(m.high);
    // Which samples of pixel p cover the subpixel: calls f(i) for each, in stored order.
    const auto for_each_covering = [&](int64_t p, uint64_t bit, auto&& f) {
        for (uint64_t i = src.offsets()[p]; i < src.offsets()[p + 1]; ++i)
            if (mask_of(low, high, i) & bit)
                f(i);
    };
    tbb::task_arena arena(exec.threads > 0 ? exec.threads : tbb::task_arena::automatic);
    arena.execute([&] {
        std::vector<uint32_t> counts(size_t(out.pixel_count()));
        tbb::parallel_for(0, w.height(), [&](int y) {
            for (int x = 0; x < w.width(); ++x) {
                const int64_t p = src.pixel_index(w.xmin + x, w.ymin + y);
                for (int ry = 0; ry < k_size; ++ry)
                    for (int sx = 0; sx < k_size; ++sx) {
                        uint32_t n = 0;
                        for_each_covering(p, subpixel_bit(sx, ry), [&](uint64_t) { ++n; });
                        counts[size_t(int64_t(y * k_size + ry) * out_width + x * k_size + sx)] = n;
                    }
            }
        });
        out.set_sample_counts(counts.data());
        tbb::parallel_for(0, w.height(), [&](int y) {
            for (int x = 0; x < w.width(); ++x) {
                const int64_t p = src.pixel_index(w.xmin + x, w.ymin + y);
                for (int ry = 0; ry < k_size; ++ry)
                    for (int sx = 0; sx < k_size; ++sx) {
                        const int64_t q = int64_t(y * k_size + ry) * out_width + x * k_size + sx;
                        uint64_t o = out.offsets()[q];
                        for_each_covering(p, subpixel_bit(sx, ry), [&](uint64_t i) {
                            for (size_t c = 0; c < from.size(); ++c) {
                                if (out.channels()[c].type == PixelType::Uint)
                                    out.uints(int(c))[o] = src.uints(from[c])[i];
                                else
                                    out.floats(int(c))[o] = src.floats(from[c])[i];
                            }
                            ++o;
                        });
                    }
            }
        });
    });
    return out;
}

} // namespace

DeepImage expand_subpixel_masks(const DeepImage& src, const Exec& exec)
{
    return expand(src, exec, false);
}

FlatImage flatten_subpixel_masks(const DeepImage& src, const ResampleOptions& options,
                                 const FlattenOptions& flatten_options, const Exec& exec)
{
    const int flags = checked_mask_channels(src).flags;
    const bool flagged = flags >= 0 && detail::has_surface_flags(src, flags);
    DeepImage subpixels = expand(src, exec, flagged);
    if (flagged)
        subpixels = detail::apply_surface_flags(
            subpixels, find_mask_channels(subpixels.channels()).flags, exec);
    ResampleOptions o = options;
    if (o.display_window.empty())
        o.display_window = src.display_window();
    if (!o.filter)
        o.filter = make_filter("box"); // OpenDCX: the mean of the pixel's 64 subpixels
    if (o.data_window.empty())
        o.data_window =
            resampled_data_window(src.data_window(), src.display_window(), o.display_window);
    return flatten_filtered(subpixels, o, flatten_options, exec);
}

FPC_NAMESPACE_END
