#include "commands_pvt.h"

#include <fpc/error.h>

#include <algorithm>
#include <cctype>
#include <string_view>
#include <vector>

FPC_NAMESPACE_BEGIN
namespace oiio {

namespace {

/// One entry of a CHANLIST: the channel it takes (a name or an index) and its new name.
struct ChannelPick {
    std::string source;
    std::string name;
};

bool is_index(const std::string& s)
{
    return !s.empty() && s.size() < 6 &&
           std::all_of(s.begin(), s.end(), [](char c) { return c >= '0' && c <= '9'; });
}

std::vector<ChannelPick> parse_channel_list(const std::string& list)
{
    std::vector<ChannelPick> picks;
    size_t start = 0;
    while (start <= list.size()) {
        const size_t comma = std::min(list.find(',', start), list.size());
        const std::string item = list.substr(start, comma - start);
        const size_t eq = item.find('=');
        ChannelPick pick;
        pick.source = eq == std::string::npos ? item : item.substr(eq + 1);
        pick.name = eq == std::string::npos ? item : item.substr(0, eq);
        if (pick.source.empty() || pick.name.empty())
            throw UsageError("--ch \"" + list + "\": empty channel in \"" + item + "\"");
        if (std::isdigit(static_cast<unsigned char>(pick.source[0])) && !is_index(pick.source))
            throw UsageError("--ch \"" + list + "\": \"" + pick.source +
                             "\" is not a channel; fpctool does not fill channels with "
                             "constants");
        if (eq == std::string::npos && is_index(item))
            pick.name.clear(); // an index keeps the channel's own name
        picks.push_back(pick);
        start = comma + 1;
    }
    return picks;
}

/// The channel of `channels` that `source` names (a name, or an index), or an Error.
int resolve(const std::vector<Channel>& channels, const std::string& source,
            const std::string& label)
{
    if (is_index(source)) {
        const int index = std::stoi(source);
        if (index < int(channels.size()))
            return index;
    } else if (const int c = find_channel(channels, source); c >= 0) {
        return c;
    }
    std::string names;
    for (const Channel& c : channels)
        names += (names.empty() ? "" : ", ") + c.name;
    throw Error(ErrorCode::MissingChannel,
                "--ch: " + label + " has no channel \"" + source + "\" (it has " + names + ")");
}

struct Selection {
    std::vector<int> sources;
    std::vector<Channel> channels; ///< with roles for their new names
};

Selection select(const std::vector<Channel>& channels, const std::string& list,
                 const std::string& label)
{
    Selection selection;
    std::vector<ChannelSpec> specs;
    for (const ChannelPick& pick : parse_channel_list(list)) {
        const int source = resolve(channels, pick.source, label);
        const std::string name = pick.name.empty() ? channels[size_t(source)].name : pick.name;
        for (const ChannelSpec& s : specs)
            if (s.name == name)
                throw Error(ErrorCode::InvalidArgument,
                            "--ch \"" + list + "\": channel \"" + name + "\" named twice");
        selection.sources.push_back(source);
        specs.push_back({name, channels[size_t(source)].type});
    }
    selection.channels = make_channel_table(specs);
    return selection;
}

DeepImage select_deep(const DeepImage& image, const Selection& selection)
{
    DeepImage out(image.data_window(), image.display_window(), selection.channels);
    std::vector<uint32_t> counts(size_t(image.pixel_count()));
    for (int64_t p = 0; p < image.pixel_count(); ++p)
        counts[size_t(p)] = image.samples_in_pixel(p);
    out.set_sample_counts(counts.data());
    const size_t samples = size_t(image.sample_count());
    for (size_t k = 0; k < selection.sources.size(); ++k) {
        const int from = selection.sources[k];
        if (selection.channels[k].type == PixelType::Uint)
            std::copy_n(image.uints(from), samples, out.uints(int(k)));
        else
            std::copy_n(image.floats(from), samples, out.floats(int(k)));
    }
    out.set_state(image.state());
    return out;
}

FlatImage select_flat(const FlatImage& image, const Selection& selection)
{
    FlatImage out(image.data_window(), image.display_window(), selection.channels);
    const size_t pixels = size_t(image.pixel_count());
    for (size_t k = 0; k < selection.sources.size(); ++k) {
        const int from = selection.sources[k];
        if (selection.channels[k].type == PixelType::Uint)
            std::copy_n(image.uints(from), pixels, out.uints(int(k)));
        else
            std::copy_n(image.floats(from), pixels, out.floats(int(k)));
    }
    return out;
}

} // namespace

void check_channel_list(const std::string& list)
{
    parse_channel_list(list);
}

void select_channels(StackImage& image, const std::string& list, int threads)
{
    if (image.is_deep()) {
        const DeepImage& deep = image.deep(threads);
        image.set_deep(select_deep(deep, select(deep.channels(), list, image.label())));
    } else {
        const FlatImage& flat = image.flat();
        image.set_flat(select_flat(flat, select(flat.channels(), list, image.label())));
    }
}

} // namespace oiio
FPC_NAMESPACE_END
