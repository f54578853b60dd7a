#include "channel_groups_pvt.h"
#include "flatten_layout_pvt.h"

#include <fpc/error.h>
#include <fpc/subpixel_mask.h>

#include <string>

FPC_NAMESPACE_BEGIN
namespace detail {
namespace {

int output_channel(const FlatImage& dst, const std::string& name)
{
    const int out = dst.find_channel(name);
    if (out < 0)
        throw Error(ErrorCode::InvalidArgument,
                    "flatten: the flat image has no channel \"" + name + "\"");
    return out;
}

/// Why flatten cannot apply options.colour_matrix to `channels` (empty: it can), and the deep
/// channels the matrix applies to, in its order.
std::string colour_matrix_rejection(const std::vector<Channel>& channels,
                                    const FlattenOptions& options, std::array<int, 3>& in)
{
    const ColourMatrix& matrix = *options.colour_matrix;
    for (size_t k = 0; k < 3; ++k) {
        const std::string& name = matrix.channels[k];
        const std::string channel = "flatten: colour matrix channel \"" + name + "\" ";
        const int c = find_channel(channels, name);
        if (c < 0)
            return channel + "is not in the image";
        const Channel& ch = channels[size_t(c)];
        if (ch.role != ChannelRole::Color || ch.type == PixelType::Uint ||
            is_subpixel_mask_channel(ch.name))
            return channel + "is not a colour channel";
        if (channel_policy(ch, options.channel_rules) != ChannelPolicy::Composite)
            return channel + "is not composited (its policy picks values, which a matrix does "
                             "not commute with)";
        if (ch.alpha < 0)
            return channel + "has no associated alpha";
        if (k > 0 && ch.alpha != channels[size_t(in[0])].alpha)
            return channel + "is not associated with the same alpha as \"" + matrix.channels[0] +
                   "\" (the three must composite with the same weights)";
        in[k] = c;
    }
    return {};
}

} // namespace

std::array<int, 3> colour_matrix_channels(const std::vector<Channel>& channels,
                                          const FlattenOptions& options)
{
    std::array<int, 3> in{};
    const std::string rejection = colour_matrix_rejection(channels, options, in);
    if (!rejection.empty())
        throw Error(ErrorCode::InvalidArgument, rejection);
    return in;
}

int coverage_alpha_channel(const std::vector<Channel>& channels)
{
    const int a = find_channel(channels, "A");
    if (a >= 0 && channels[a].role == ChannelRole::Alpha)
        return a;
    for (size_t c = 0; c < channels.size(); ++c)
        if (channels[c].role == ChannelRole::Alpha)
            return int(c);
    return -1;
}

FlattenLayout make_flatten_layout(const DeepImage& src, const FlatImage& dst,
                                  const FlattenOptions& options)
{
    if (!dst.data_window().contains(src.data_window()))
        throw Error(ErrorCode::InvalidArgument,
                    "flatten: the flat image's data window does not contain the deep image's");
    FlattenLayout layout;
    layout.z_mode = options.z_mode;
    layout.inverse_depth = options.inverse_depth;
    layout.empty_depth = options.empty_depth;
    const std::vector<Channel>& channels = src.channels();
    const ChannelGroups groups = make_channel_groups(channels, "flatten", "the deep image");
    layout.z = groups.z;
    layout.zback = groups.zback;
    const int coverage = coverage_alpha_channel(channels);
    for (size_t g = 0; g < groups.alphas.size(); ++g) {
        const Channel& alpha = channels[size_t(groups.alphas[g])];
        if (groups.alphas[g] == coverage)
            layout.coverage_group = int(g);
        const bool composited =
            channel_policy(alpha, options.channel_rules) == ChannelPolicy::Composite;
        layout.groups.push_back(
            {groups.alphas[g], composited ? output_channel(dst, alpha.name) : -1});
        for (int c : groups.colours[g])
            if (channel_policy(channels[size_t(c)], options.channel_rules) ==
                ChannelPolicy::Composite)
                layout.colours.push_back(
                    {c, output_channel(dst, channels[size_t(c)].name), int(g)});
    }
    for (size_t c = 0; c < channels.size(); ++c) {
        const Channel& ch = channels[c];
        if (is_subpixel_mask_channel(ch.name))
            continue; // not written (flatten_channels)
        const ChannelPolicy policy = channel_policy(ch, options.channel_rules);
        const bool written = ch.role != ChannelRole::ZBack || policy != ChannelPolicy::Depth;
        if (policy != ChannelPolicy::Composite && policy != ChannelPolicy::Depth && written)
            layout.selected.push_back({int(c), output_channel(dst, ch.name), policy, ch.role});
        if (policy == ChannelPolicy::Depth && ch.role == ChannelRole::Z)
            layout.z_out = output_channel(dst, ch.name);
    }
    if (options.z_mode == ZMode::Range) {
        // flatten_channels adds ZBack after Z when the input has none.
        const bool zback_depth = layout.zback >= 0
                                     ? channel_policy(channels[size_t(layout.zback)],
                                                      options.channel_rules) == ChannelPolicy::Depth
                                     : layout.z >= 0;
        if (zback_depth)
            layout.zback_out = output_channel(dst, "ZBack");
    }
    if (options.colour_matrix) {
        const std::array<int, 3> in = colour_matrix_channels(channels, options);
        for (size_t k = 0; k < 3; ++k)
            layout.matrix_out[k] = output_channel(dst, channels[size_t(in[k])].name);
        layout.matrix = options.colour_matrix->m;
    }
    return layout;
}

} // namespace detail

bool colour_matrix_applies(const std::vector<Channel>& channels, const FlattenOptions& options)
{
    std::array<int, 3> in{};
    return detail::colour_matrix_rejection(channels, options, in).empty();
}

FPC_NAMESPACE_END
