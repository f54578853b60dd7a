#include <fpc/channel.h>

#include <array>

FPC_NAMESPACE_BEGIN

const char* to_string(PixelType type) noexcept
{
    switch (type) {
    case PixelType::Uint: return "uint";
    case PixelType::Half: return "half";
    case PixelType::Float: return "float";
    }
    return "?";
}

const char* to_string(ChannelRole role) noexcept
{
    switch (role) {
    case ChannelRole::Color: return "colour";
    case ChannelRole::Alpha: return "alpha";
    case ChannelRole::Z: return "Z";
    case ChannelRole::ZBack: return "ZBack";
    case ChannelRole::Id: return "id";
    }
    return "?";
}

int find_channel(const std::vector<Channel>& channels, std::string_view name) noexcept
{
    for (size_t i = 0; i < channels.size(); ++i)
        if (channels[i].name == name)
            return int(i);
    return -1;
}

namespace {

constexpr std::array<std::string_view, 7> k_alpha_names = {"A", "AR", "AG", "AB", "RA", "GA", "BA"};

/// "L1.L2.G" -> layer "L1.L2", base "G"; "G" -> layer "", base "G".
std::pair<std::string_view, std::string_view> split_layer(std::string_view name)
{
    const size_t dot = name.rfind('.');
    if (dot == std::string_view::npos)
        return {std::string_view(), name};
    return {name.substr(0, dot), name.substr(dot + 1)};
}

bool is_alpha_name(std::string_view base)
{
    for (std::string_view a : k_alpha_names)
        if (base == a)
            return true;
    return false;
}

/// The alpha base names a channel looks for in each layer, best first.
std::array<std::string_view, 3> alpha_candidates(std::string_view base)
{
    if (base == "R")
        return {"AR", "RA", "A"};
    if (base == "G")
        return {"AG", "GA", "A"};
    if (base == "B")
        return {"AB", "BA", "A"};
    return {"A", "", ""};
}

/// Walks from the channel's layer out to the base layer.
int find_associated_alpha(const std::vector<Channel>& table, std::string_view name)
{
    auto [layer, base] = split_layer(name);
    const auto candidates = alpha_candidates(base);
    while (true) {
        for (std::string_view candidate : candidates) {
            if (candidate.empty())
                continue;
            std::string full = layer.empty() ? std::string(candidate)
                                             : std::string(layer) + "." + std::string(candidate);
            int index = find_channel(table, full);
            if (index >= 0 && table[index].role == ChannelRole::Alpha)
                return index;
        }
        if (layer.empty())
            return -1;
        layer = split_layer(layer).first;
    }
}

} // namespace

std::vector<Channel> make_channel_table(const std::vector<ChannelSpec>& specs)
{
    std::vector<Channel> table;
    table.reserve(specs.size());
    for (const ChannelSpec& spec : specs) {
        Channel c;
        c.name = spec.name;
        c.type = spec.type;
        const auto [layer, base] = split_layer(spec.name);
        if (spec.name == "Z")
            c.role = ChannelRole::Z;
        else if (spec.name == "ZBack")
            c.role = ChannelRole::ZBack;
        else if (spec.type == PixelType::Uint)
            c.role = ChannelRole::Id;
        else if (is_alpha_name(base))
            c.role = ChannelRole::Alpha;
        else
            c.role = ChannelRole::Color;
        table.push_back(std::move(c));
    }
    for (size_t i = 0; i < table.size(); ++i) {
        Channel& c = table[i];
        if (c.role == ChannelRole::Alpha)
            c.alpha = int(i);
        else if (c.role == ChannelRole::Color)
            c.alpha = find_associated_alpha(table, c.name);
    }
    return table;
}

int find_alpha_stand_in(const std::vector<Channel>& channels, const std::string& alpha_name)
{
    const size_t dot = alpha_name.rfind('.');
    std::string prefix = dot == std::string::npos ? "" : alpha_name.substr(0, dot + 1);
    const std::string base = dot == std::string::npos ? alpha_name : alpha_name.substr(dot + 1);
    std::vector<std::string> bases = {base};
    if (base.size() == 2) {
        // AR <-> RA: one per-channel alpha in two spellings; then the layer's A.
        bases.push_back(std::string{base[1], base[0]});
        bases.push_back("A");
    }
    while (true) {
        for (const std::string& b : bases) {
            const int c = find_channel(channels, prefix + b);
            if (c >= 0 && channels[size_t(c)].role == ChannelRole::Alpha)
                return c;
        }
        if (prefix.empty())
            return -1;
        prefix.pop_back(); // the trailing dot
        const size_t outer = prefix.rfind('.');
        prefix = outer == std::string::npos ? "" : prefix.substr(0, outer + 1);
    }
}

FPC_NAMESPACE_END
