// Channel roles and alpha association (SPEC.md section 1).
#include <fpc/channel.h>

#include <gtest/gtest.h>

using namespace fpc;

namespace {

std::vector<Channel> table(std::initializer_list<const char*> names)
{
    std::vector<ChannelSpec> specs;
    for (const char* n : names)
        specs.push_back({n, PixelType::Half});
    return make_channel_table(specs);
}

std::string alpha_of(const std::vector<Channel>& t, const char* name)
{
    const int c = find_channel(t, name);
    EXPECT_GE(c, 0) << name;
    return t[c].alpha < 0 ? std::string("(none)") : t[t[c].alpha].name;
}

} // namespace

TEST(ChannelTable, BaseLayerRgbaZ)
{
    auto t = table({"R", "G", "B", "A", "Z", "ZBack"});
    EXPECT_EQ(t[find_channel(t, "Z")].role, ChannelRole::Z);
    EXPECT_EQ(t[find_channel(t, "ZBack")].role, ChannelRole::ZBack);
    EXPECT_EQ(t[find_channel(t, "A")].role, ChannelRole::Alpha);
    EXPECT_EQ(alpha_of(t, "R"), "A");
    EXPECT_EQ(alpha_of(t, "A"), "A");
    EXPECT_EQ(t[find_channel(t, "Z")].alpha, -1);
}

TEST(ChannelTable, PerChannelAlphaWinsOverA)
{
    auto t = table({"R", "G", "B", "A", "AR", "AG", "AB"});
    EXPECT_EQ(alpha_of(t, "R"), "AR");
    EXPECT_EQ(alpha_of(t, "G"), "AG");
    EXPECT_EQ(alpha_of(t, "B"), "AB");
}

TEST(ChannelTable, RenderManStyleAlphasMeanTheSame)
{
    auto t = table({"R", "G", "B", "A", "RA", "GA", "BA"});
    EXPECT_EQ(alpha_of(t, "R"), "RA");
    EXPECT_EQ(alpha_of(t, "G"), "GA");
    EXPECT_EQ(alpha_of(t, "B"), "BA");
    EXPECT_EQ(t[find_channel(t, "RA")].role, ChannelRole::Alpha);
}

TEST(ChannelTable, ArWinsWhereBothSpellingsExist)
{
    auto t = table({"R", "AR", "RA", "A"});
    EXPECT_EQ(alpha_of(t, "R"), "AR");
}

TEST(ChannelTable, LayerLookupWalksOutwards)
{
    // SPEC.md's example: L1.L2.G -> L1.L2.AG -> L1.L2.A -> L1.AG -> L1.A -> AG -> A.
    auto t = table({"L1.L2.G", "L1.A", "A", "AG"});
    EXPECT_EQ(alpha_of(t, "L1.L2.G"), "L1.A");
    auto t2 = table({"L1.L2.G", "AG", "A"});
    EXPECT_EQ(alpha_of(t2, "L1.L2.G"), "AG");
    auto t3 = table({"diffuse.R", "diffuse.A", "A"});
    EXPECT_EQ(alpha_of(t3, "diffuse.R"), "diffuse.A");
    auto t4 = table({"L1.L2.G", "L1.L2.AG", "L1.A"});
    EXPECT_EQ(alpha_of(t4, "L1.L2.G"), "L1.L2.AG");
}

TEST(ChannelTable, LayeredZIsAuxiliaryAndUintIsId)
{
    std::vector<ChannelSpec> specs = {
        {"depth.Z", PixelType::Float}, {"A", PixelType::Half}, {"id", PixelType::Uint}};
    auto t = make_channel_table(specs);
    EXPECT_EQ(t[0].role, ChannelRole::Color);
    EXPECT_EQ(alpha_of(t, "depth.Z"), "A");
    EXPECT_EQ(t[2].role, ChannelRole::Id);
    EXPECT_EQ(t[2].alpha, -1);
}

TEST(ChannelTable, NoAlphaMeansNone)
{
    auto t = table({"R", "G", "Z"});
    EXPECT_EQ(t[0].alpha, -1);
}
