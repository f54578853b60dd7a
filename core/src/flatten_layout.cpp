#include "flatten_layout_pvt.h"

#include <fpc/error.h>

#include <string>

FPC_NAMESPACE_BEGIN
namespace detail {
namespace {

int output_channel(const FlatImage& dst, const Channel& in)
{
    const int out = dst.find_channel(in.name);
    if (out < 0)
        throw Error(ErrorCode::InvalidArgument,
                    "flatten: the flat image has no channel \"" + in.name + "\"");
    return out;
}

} // namespace

FlattenLayout make_flatten_layout(const DeepImage& src, const FlatImage& dst)
{
    if (!dst.data_window().contains(src.data_window()))
        throw Error(ErrorCode::InvalidArgument,
                    "flatten: the flat image's data window does not contain the deep image's");
    FlattenLayout layout;
    const std::vector<Channel>& channels = src.channels();
    std::vector<int> group_of_alpha(channels.size(), -1);
    for (size_t c = 0; c < channels.size(); ++c) {
        const Channel& ch = channels[c];
        switch (ch.role) {
        case ChannelRole::Z:
            layout.z = int(c);
            layout.z_out = output_channel(dst, ch);
            break;
        case ChannelRole::ZBack: layout.zback = int(c); break;
        case ChannelRole::Id: layout.ids.push_back({int(c), output_channel(dst, ch)}); break;
        case ChannelRole::Alpha:
            group_of_alpha[c] = int(layout.groups.size());
            layout.groups.push_back({int(c), output_channel(dst, ch)});
            break;
        case ChannelRole::Color: break;
        }
    }
    for (size_t c = 0; c < channels.size(); ++c) {
        const Channel& ch = channels[c];
        if (ch.role != ChannelRole::Color)
            continue;
        if (ch.alpha < 0)
            throw Error(ErrorCode::MissingChannel,
                        "channel \"" + ch.name +
                            "\" has no associated alpha channel (no A, and no AR/AG/AB or "
                            "RA/GA/BA for R/G/B, in its layer or any enclosing layer)");
        layout.colours.push_back({int(c), output_channel(dst, ch), group_of_alpha[ch.alpha]});
    }
    if (layout.groups.empty())
        throw Error(ErrorCode::MissingChannel, "the deep image has no alpha channel");
    return layout;
}

} // namespace detail
FPC_NAMESPACE_END
