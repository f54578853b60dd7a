// Channel policies and z modes: parsing, globs, defaults, and the rules that cannot apply.
#include <fpc/channel_policy.h>
#include <fpc/error.h>

#include <gtest/gtest.h>

#include <string>

using namespace fpc;

namespace {

/// The message of the Error(InvalidArgument) that `f` throws, or "" when it does not throw.
template <class F> std::string invalid_argument(F f)
{
    try {
        f();
    } catch (const Error& e) {
        EXPECT_EQ(e.code(), ErrorCode::InvalidArgument);
        return e.what();
    }
    return "";
}

Channel channel(const std::string& name, ChannelRole role, PixelType type = PixelType::Float)
{
    return {name, type, role, -1};
}

} // namespace

TEST(ChannelPolicy, ParsesEveryPolicyAndMode)
{
    EXPECT_EQ(parse_channel_policy("composite"), ChannelPolicy::Composite);
    EXPECT_EQ(parse_channel_policy("front"), ChannelPolicy::Front);
    EXPECT_EQ(parse_channel_policy("min"), ChannelPolicy::Min);
    EXPECT_EQ(parse_channel_policy("max"), ChannelPolicy::Max);
    EXPECT_EQ(parse_channel_policy("depth"), ChannelPolicy::Depth);
    EXPECT_EQ(parse_z_mode("front"), ZMode::Front);
    EXPECT_EQ(parse_z_mode("opaque"), ZMode::Opaque);
    EXPECT_EQ(parse_z_mode("filtered"), ZMode::Filtered);
    EXPECT_EQ(parse_z_mode("range"), ZMode::Range);
    for (ZMode m : {ZMode::Front, ZMode::Opaque, ZMode::Filtered, ZMode::Range})
        EXPECT_EQ(parse_z_mode(to_string(m)), m);
}

TEST(ChannelPolicy, BadWordsNameTheWordAndTheValidOnes)
{
    EXPECT_EQ(invalid_argument([] { parse_z_mode("nearest"); }),
              "unknown z mode \"nearest\" (expected front, opaque, filtered or range)");
    EXPECT_EQ(invalid_argument([] { parse_channel_policy("mean"); }),
              "unknown channel policy \"mean\" (expected composite, front, min, max or depth)");
    EXPECT_EQ(invalid_argument([] { parse_policy_rules("P.*=front,N.*=avg"); }),
              "unknown channel policy \"avg\" (expected composite, front, min, max or depth)");
    EXPECT_EQ(invalid_argument([] { parse_policy_rules("P.*"); }),
              "channel policy rule \"P.*\" is not glob=policy (for example P.*=front)");
    EXPECT_EQ(invalid_argument([] { parse_policy_rules("=front"); }),
              "channel policy rule \"=front\" is not glob=policy (for example P.*=front)");
    EXPECT_NE(invalid_argument([] { parse_policy_rules("P.*=front,"); }), "");
}

TEST(ChannelPolicy, ParsesRulesInOrder)
{
    const std::vector<PolicyRule> rules = parse_policy_rules("P.*=front, N.*=min,id=max");
    ASSERT_EQ(rules.size(), 3u);
    EXPECT_EQ(rules[0], (PolicyRule{"P.*", ChannelPolicy::Front}));
    EXPECT_EQ(rules[1], (PolicyRule{"N.*", ChannelPolicy::Min}));
    EXPECT_EQ(rules[2], (PolicyRule{"id", ChannelPolicy::Max}));
    EXPECT_TRUE(parse_policy_rules("").empty());
}

TEST(ChannelPolicy, GlobsMatchWholeNames)
{
    EXPECT_TRUE(glob_match("P.*", "P.x"));
    EXPECT_TRUE(glob_match("P.*", "P."));
    EXPECT_FALSE(glob_match("P.*", "xP.x"));
    EXPECT_FALSE(glob_match("P.*", "P"));
    EXPECT_TRUE(glob_match("*.R", "diffuse.R"));
    EXPECT_TRUE(glob_match("*.R", "a.b.R"));
    EXPECT_FALSE(glob_match("*.R", "diffuse.RA"));
    EXPECT_TRUE(glob_match("?", "R"));
    EXPECT_FALSE(glob_match("?", "RG"));
    EXPECT_TRUE(glob_match("*", ""));
    EXPECT_TRUE(glob_match("a*b*c", "axxbyyc"));
    EXPECT_FALSE(glob_match("a*b*c", "axxbyy"));
    EXPECT_TRUE(glob_match("id", "id"));
    EXPECT_FALSE(glob_match("id", "ID"));
}

TEST(ChannelPolicy, DefaultsByRole)
{
    EXPECT_EQ(default_policy(channel("R", ChannelRole::Color)), ChannelPolicy::Composite);
    EXPECT_EQ(default_policy(channel("A", ChannelRole::Alpha)), ChannelPolicy::Composite);
    EXPECT_EQ(default_policy(channel("Z", ChannelRole::Z)), ChannelPolicy::Depth);
    EXPECT_EQ(default_policy(channel("ZBack", ChannelRole::ZBack)), ChannelPolicy::Depth);
    EXPECT_EQ(default_policy(channel("id", ChannelRole::Id, PixelType::Uint)),
              ChannelPolicy::Front);
}

TEST(ChannelPolicy, LastMatchingRuleWins)
{
    const auto rules = parse_policy_rules("P.*=front,P.x=max");
    EXPECT_EQ(channel_policy(channel("P.x", ChannelRole::Color), rules), ChannelPolicy::Max);
    EXPECT_EQ(channel_policy(channel("P.y", ChannelRole::Color), rules), ChannelPolicy::Front);
    EXPECT_EQ(channel_policy(channel("R", ChannelRole::Color), rules), ChannelPolicy::Composite);
}

TEST(ChannelPolicy, RulesThatCannotApplyAreRejected)
{
    const Channel id = channel("id", ChannelRole::Id, PixelType::Uint);
    EXPECT_EQ(invalid_argument([&] { channel_policy(id, parse_policy_rules("*=composite")); }),
              "channel \"id\" is a UINT identifier: policy composite would blend it (use front, "
              "min or max)");
    EXPECT_NE(invalid_argument([&] {
                  channel_policy(channel("Z", ChannelRole::Z), parse_policy_rules("Z=composite"));
              }),
              "");
    EXPECT_EQ(invalid_argument([&] {
                  channel_policy(channel("R", ChannelRole::Color), parse_policy_rules("R=depth"));
              }),
              "policy depth applies to the base-layer Z and ZBack only, not to channel \"R\" (use "
              "front, min or max)");
    EXPECT_EQ(channel_policy(id, parse_policy_rules("id=max")), ChannelPolicy::Max);
    EXPECT_EQ(channel_policy(channel("Z", ChannelRole::Z), parse_policy_rules("Z=min")),
              ChannelPolicy::Min);
}
