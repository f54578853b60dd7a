#include "channel_groups_pvt.h"

#include <fpc/error.h>
#include <fpc/subpixel_mask.h>

FPC_NAMESPACE_BEGIN
namespace detail {

ChannelGroups make_channel_groups(const std::vector<Channel>& channels,
                                  const std::string& operation, const std::string& image)
{
    ChannelGroups groups;
    std::vector<int> group_of(channels.size(), -1);
    for (int c = 0; c < int(channels.size()); ++c) {
        const Channel& ch = channels[size_t(c)];
        switch (ch.role) {
        case ChannelRole::Z: groups.z = c; break;
        case ChannelRole::ZBack: groups.zback = c; break;
        case ChannelRole::Id: groups.ids.push_back(c); break;
        case ChannelRole::Alpha:
            group_of[size_t(c)] = int(groups.alphas.size());
            groups.alphas.push_back(c);
            break;
        case ChannelRole::Color:
            if (is_subpixel_mask_channel(ch.name))
                groups.masks.push_back(c);
            break;
        }
    }
    if (groups.alphas.empty()) {
        std::string message = operation + ": " + image + " has no alpha channel";
        for (const Channel& ch : channels)
            if (ch.role == ChannelRole::Color && !is_subpixel_mask_channel(ch.name)) {
                message += ", so channel \"" + ch.name + "\" has no associated alpha";
                break;
            }
        throw Error(ErrorCode::MissingChannel, message);
    }
    groups.colours.resize(groups.alphas.size());
    for (int c = 0; c < int(channels.size()); ++c) {
        const Channel& ch = channels[size_t(c)];
        if (ch.role != ChannelRole::Color || is_subpixel_mask_channel(ch.name))
            continue;
        if (ch.alpha < 0)
            throw Error(ErrorCode::MissingChannel,
                        operation + ": channel \"" + ch.name + "\" of " + image +
                            " has no associated alpha channel (no A, and no AR/AG/AB or RA/GA/BA "
                            "for R/G/B, in its layer or any enclosing layer)");
        groups.colours[size_t(group_of[size_t(ch.alpha)])].push_back(c);
    }
    return groups;
}

} // namespace detail
FPC_NAMESPACE_END
