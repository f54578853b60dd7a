// How a flatten turns each channel's samples into one value (SPEC.md sections 4 and 5).
//
// Every output channel has one policy. Defaults, by channel role (channel.h):
//   colour and auxiliary floats, alpha channels -> composite
//   Z and ZBack                                 -> depth (the flatten's ZMode decides)
//   UINT identifiers                            -> front (never blended)
// Users override the defaults with rules, "glob=policy" words separated by commas
// ("P.*=front,N.*=front"). A glob matches a whole channel name; '*' matches any run of
// characters (dots included) and '?' any one character. Rules are applied in order and the last
// rule that matches a channel wins. A rule that matches no channel is allowed (the same rules
// can serve files with different channels).
//
// What each policy computes, per pixel. "Visible" samples are those with non-zero alpha in any
// alpha group; a pixel without visible samples is empty (colour, alpha and ids 0, depths the
// fill value of FlattenOptions::empty_depth).
//   composite  premultiplied front-to-back over with the channel's associated alpha (the alpha
//              channel itself accumulates). Not allowed for UINT ids, Z or ZBack.
//   front      the value of the first visible sample in sorted order (Z, then ZBack, then stored
//              order), before any split or merge.
//   min, max   the least / greatest value over the visible samples (for ZBack, the back depth
//              with OpenEXR's rule: a ZBack below Z reads as Z).
//   depth      the flatten's ZMode; only for Z and ZBack.
#pragma once

#include <fpc/channel.h>
#include <fpc/config.h>

#include <string>
#include <string_view>
#include <vector>

FPC_NAMESPACE_BEGIN

/// The policy of one output channel (rules at the top of this header).
enum class ChannelPolicy { Composite, Front, Min, Max, Depth };

/// How a flatten computes Z (and ZBack) under the depth policy (SPEC.md section 4).
/// The coverage alpha below is the base-layer "A" when the image has it, else its first alpha
/// channel in channel order.
enum class ZMode {
    Front,    ///< Z of the first visible sample in sorted order (the default)
    Opaque,   ///< the depth where the accumulated coverage alpha first reaches 1: the Z of the
              ///< nearest sample whose coverage alpha is exactly 1 (a volume is opaque from its
              ///< front); the fill value when none is
    Filtered, ///< Z composited like a colour over the tidy samples: each tidy sample's
              ///< midpoint (Z + ZBack) / 2 times its coverage alpha, composited front to back,
              ///< then divided by the flattened coverage alpha (OpenEXR's option (a); Gaffer's
              ///< "Filtered" takes the midpoints of the unsplit samples instead, which tidying
              ///< would change); the fill value where that alpha is 0
    Range,    ///< Z = least Z and ZBack = greatest back depth over the visible samples; the only
              ///< mode that writes ZBack
};

const char* to_string(ChannelPolicy policy) noexcept;
const char* to_string(ZMode mode) noexcept;

/// Parses "composite", "front", "min", "max" or "depth"; throws Error(InvalidArgument) naming
/// the bad word and the valid ones.
ChannelPolicy parse_channel_policy(std::string_view word);
/// Parses "front", "opaque", "filtered" or "range"; throws Error(InvalidArgument) naming the bad
/// word and the valid ones.
ZMode parse_z_mode(std::string_view word);

/// One user rule: channels whose names match `glob` take `policy`.
struct PolicyRule {
    std::string glob;
    ChannelPolicy policy = ChannelPolicy::Composite;

    friend bool operator==(const PolicyRule& a, const PolicyRule& b)
    {
        return a.glob == b.glob && a.policy == b.policy;
    }
};

/// Parses "glob=policy[,glob=policy...]" (spaces around words are ignored; "" gives no rules).
/// Throws Error(InvalidArgument) naming the bad rule or word and the valid policies.
std::vector<PolicyRule> parse_policy_rules(std::string_view text);

/// Whether `glob` ('*' and '?' wildcards) matches the whole of `name`.
bool glob_match(std::string_view glob, std::string_view name) noexcept;

/// The default policy of a channel (table at the top of this header).
ChannelPolicy default_policy(const Channel& channel) noexcept;

/// The policy of `channel` under `rules` (the last matching rule wins, else the default).
/// Throws Error(InvalidArgument) naming the channel when the result is not allowed for it:
/// composite for a UINT id, Z or ZBack; depth for anything but Z and ZBack.
ChannelPolicy channel_policy(const Channel& channel, const std::vector<PolicyRule>& rules);

FPC_NAMESPACE_END
