#include <fpc/channel_policy.h>
#include <fpc/error.h>

#include <string>

FPC_NAMESPACE_BEGIN

namespace {

std::string_view trim(std::string_view s)
{
    while (!s.empty() && s.front() == ' ')
        s.remove_prefix(1);
    while (!s.empty() && s.back() == ' ')
        s.remove_suffix(1);
    return s;
}

} // namespace

const char* to_string(ChannelPolicy policy) noexcept
{
    switch (policy) {
    case ChannelPolicy::Composite: return "composite";
    case ChannelPolicy::Front: return "front";
    case ChannelPolicy::Min: return "min";
    case ChannelPolicy::Max: return "max";
    case ChannelPolicy::Depth: return "depth";
    }
    return "?";
}

const char* to_string(ZMode mode) noexcept
{
    switch (mode) {
    case ZMode::Front: return "front";
    case ZMode::Opaque: return "opaque";
    case ZMode::Filtered: return "filtered";
    case ZMode::Range: return "range";
    }
    return "?";
}

ChannelPolicy parse_channel_policy(std::string_view word)
{
    for (ChannelPolicy p : {ChannelPolicy::Composite, ChannelPolicy::Front, ChannelPolicy::Min,
                            ChannelPolicy::Max, ChannelPolicy::Depth})
        if (word == to_string(p))
            return p;
    throw Error(ErrorCode::InvalidArgument, "unknown channel policy \"" + std::string(word) +
                                                "\" (expected composite, front, min, max or "
                                                "depth)");
}

ZMode parse_z_mode(std::string_view word)
{
    for (ZMode m : {ZMode::Front, ZMode::Opaque, ZMode::Filtered, ZMode::Range})
        if (word == to_string(m))
            return m;
    throw Error(ErrorCode::InvalidArgument, "unknown z mode \"" + std::string(word) +
                                                "\" (expected front, opaque, filtered or range)");
}

std::vector<PolicyRule> parse_policy_rules(std::string_view text)
{
    std::vector<PolicyRule> rules;
    if (trim(text).empty())
        return rules;
    while (true) {
        const size_t comma = text.find(',');
        const std::string_view rule = trim(text.substr(0, comma));
        const size_t equals = rule.find('=');
        if (equals == std::string_view::npos || trim(rule.substr(0, equals)).empty())
            throw Error(ErrorCode::InvalidArgument,
                        "channel policy rule \"" + std::string(rule) +
                            "\" is not glob=policy (for example P.*=front)");
        rules.push_back({std::string(trim(rule.substr(0, equals))),
                         parse_channel_policy(trim(rule.substr(equals + 1)))});
        if (comma == std::string_view::npos)
            return rules;
        text.remove_prefix(comma + 1);
    }
}

bool glob_match(std::string_view glob, std::string_view name) noexcept
{
    // Iterative wildcard match with one backtrack point (the last '*').
    size_t g = 0, n = 0, star = std::string_view::npos, resume = 0;
    while (n < name.size()) {
        if (g < glob.size() && (glob[g] == '?' || glob[g] == name[n])) {
            ++g;
            ++n;
        } else if (g < glob.size() && glob[g] == '*') {
            star = g++;
            resume = n;
        } else if (star != std::string_view::npos) {
            g = star + 1;
            n = ++resume;
        } else {
            return false;
        }
    }
    while (g < glob.size() && glob[g] == '*')
        ++g;
    return g == glob.size();
}

ChannelPolicy default_policy(const Channel& channel) noexcept
{
    switch (channel.role) {
    case ChannelRole::Z:
    case ChannelRole::ZBack: return ChannelPolicy::Depth;
    case ChannelRole::Id: return ChannelPolicy::Front;
    case ChannelRole::Color:
    case ChannelRole::Alpha: break;
    }
    return ChannelPolicy::Composite;
}

ChannelPolicy channel_policy(const Channel& channel, const std::vector<PolicyRule>& rules)
{
    ChannelPolicy policy = default_policy(channel);
    for (const PolicyRule& rule : rules)
        if (glob_match(rule.glob, channel.name))
            policy = rule.policy;
    const bool depth = channel.role == ChannelRole::Z || channel.role == ChannelRole::ZBack;
    if (policy == ChannelPolicy::Composite && channel.role == ChannelRole::Id)
        throw Error(ErrorCode::InvalidArgument,
                    "channel \"" + channel.name +
                        "\" is a UINT identifier: policy composite would blend it (use front, "
                        "min or max)");
    if (policy == ChannelPolicy::Composite && depth)
        throw Error(ErrorCode::InvalidArgument,
                    "channel \"" + channel.name +
                        "\" is a depth: policy composite does not apply (use depth with a z mode, "
                        "or front, min or max)");
    if (policy == ChannelPolicy::Depth && !depth)
        throw Error(ErrorCode::InvalidArgument,
                    "policy depth applies to the base-layer Z and ZBack only, not to channel \"" +
                        channel.name + "\" (use front, min or max)");
    return policy;
}

FPC_NAMESPACE_END
