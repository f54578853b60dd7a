// deep_holdout(): hand-computed cases (working in comments), the identity for an empty holdout,
// and the law that defines it: flatten(deep_holdout(m, h)) equals, by the reference flatten,
// the main image's share of merge(m, h) (colour: h's colours set to 0; alpha: m's alpha
// carried as one more colour channel, which h lacks and so reads as 0; Gaffer's DeepHoldout).
#include "random_suites.h"
#include "test_support.h"

#include <fpc/deep_merge.h>
#include <fpc/error.h>
#include <fpc/flatten.h>
#include <fpc/holdout.h>

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

using namespace fpc;
using fpc_test::make_deep;

namespace {

constexpr double k_tol = 1e-6;

const std::vector<ChannelSpec> k_main = {{"R", PixelType::Float},
                                         {"A", PixelType::Float},
                                         {"Z", PixelType::Float},
                                         {"ZBack", PixelType::Float}};
const std::vector<ChannelSpec> k_hold = {
    {"A", PixelType::Float}, {"Z", PixelType::Float}, {"ZBack", PixelType::Float}};

/// The reference flatten of `deep`: alpha and R of pixel x.
std::pair<double, double> flat_ar(const DeepImage& deep, int x)
{
    const FlatImage flat = fpc_test::reference_of(deep);
    const int64_t p = flat.pixel_index(x, 0);
    return {flat.floats(flat.find_channel("A"))[p], flat.floats(flat.find_channel("R"))[p]};
}

} // namespace

TEST(Holdout, PointBehindAPoint)
{
    // Main point at 5 (alpha 0.5, R 0.4) behind a holdout point at 2 (alpha 0.5): T = 0.5, so
    // alpha 0.25, R 0.2. The holdout sample is not in the output.
    const DeepImage m = make_deep(k_main, {{{0.4, 0.5, 5, 5}}});
    const DeepImage h = make_deep(k_hold, {{{0.5, 2, 2}}});
    const DeepImage out = deep_holdout(m, h);
    ASSERT_EQ(out.samples_in_pixel(0), 1u);
    const auto [a, r] = flat_ar(out, 0);
    EXPECT_NEAR(a, 0.25, k_tol);
    EXPECT_NEAR(r, 0.2, k_tol);
}

TEST(Holdout, TwoMainSamplesAttenuateAsTheirComposite)
{
    // Main points at 5 (alpha 0.5, R 0.4) and 6 (alpha 0.5, R 0.2): flat A 0.75, R 0.5. A
    // holdout point at 2 of alpha 0.5 halves both: A 0.375, R 0.25. (Scaling each sample by
    // 0.5 instead would give A = 0.25 + 0.75 * 0.25 = 0.4375.) Held-out samples: the first
    // has alpha 0.5 * 0.5 = 0.25; the second 0.25 * 0.5 / (1 - 0.25) = 1/6.
    const DeepImage m = make_deep(k_main, {{{0.4, 0.5, 5, 5}, {0.2, 0.5, 6, 6}}});
    const DeepImage h = make_deep(k_hold, {{{0.5, 2, 2}}});
    const DeepImage out = deep_holdout(m, h);
    ASSERT_EQ(out.samples_in_pixel(0), 2u);
    EXPECT_NEAR(out.floats(1)[0], 0.25, k_tol);
    EXPECT_NEAR(out.floats(1)[1], 1.0 / 6.0, k_tol);
    const auto [a, r] = flat_ar(out, 0);
    EXPECT_NEAR(a, 0.375, k_tol);
    EXPECT_NEAR(r, 0.25, k_tol);
}

TEST(Holdout, VolumePartlyInFrontAttenuatesPartly)
{
    // An opaque main point at 5 (R 1) inside a holdout volume [0, 10) of alpha 0.75: the part
    // in front, [0, 5), has alpha 1 - 0.25^0.5 = 0.5, so A = R = 0.5.
    const DeepImage m = make_deep(k_main, {{{1.0, 1.0, 5, 5}}});
    const DeepImage h = make_deep(k_hold, {{{0.75, 0, 10}}});
    const auto [a, r] = flat_ar(deep_holdout(m, h), 0);
    EXPECT_NEAR(a, 0.5, k_tol);
    EXPECT_NEAR(r, 0.5, k_tol);
}

TEST(Holdout, SeveralSemiTransparentHoldoutSamplesAccumulate)
{
    // Holdout points at 1, 2, 3 of alpha 0.5 each in front of an opaque main point (R 1): the
    // transmittance is 0.5^3 = 0.125. (OIIO's holdout cuts at the first holdout sample that is
    // opaque on its own; there is none, so it would leave the main image as it is.)
    const DeepImage m = make_deep(k_main, {{{1.0, 1.0, 5, 5}}});
    const DeepImage h = make_deep(k_hold, {{{0.5, 3, 3}, {0.5, 1, 1}, {0.5, 2, 2}}});
    const auto [a, r] = flat_ar(deep_holdout(m, h), 0);
    EXPECT_NEAR(a, 0.125, k_tol);
    EXPECT_NEAR(r, 0.125, k_tol);
}

TEST(Holdout, CoincidentHoldoutTakesItsShare)
{
    // Main point (alpha 0.5, R 0.4) and holdout point (alpha 0.5) at the same depth merge to
    // alpha 0.75; u = ln 2 each, so the main share of alpha is 0.75 * ln 2 / (2 ln 2) = 0.375
    // and of R: w * R * v = 0.75 / (2 ln 2) * 0.4 * (ln 2 / 0.5) = 0.3.
    const DeepImage m = make_deep(k_main, {{{0.4, 0.5, 5, 5}}});
    const DeepImage h = make_deep(k_hold, {{{0.5, 5, 5}}});
    const auto [a, r] = flat_ar(deep_holdout(m, h), 0);
    EXPECT_NEAR(a, 0.375, k_tol);
    EXPECT_NEAR(r, 0.3, k_tol);
}

TEST(Holdout, BehindTheMainImageChangesNothing)
{
    const DeepImage m = make_deep(k_main, {{{0.4, 0.5, 5, 5}, {0.1, 0.25, 1, 3}}});
    const DeepImage h = make_deep(k_hold, {{{0.9, 7, 9}}});
    const auto [a0, r0] = flat_ar(m, 0);
    const auto [a1, r1] = flat_ar(deep_holdout(m, h), 0);
    EXPECT_NEAR(a1, a0, k_tol);
    EXPECT_NEAR(r1, r0, k_tol);
}

TEST(Holdout, Errors)
{
    const DeepImage m = make_deep(k_main, {{{0.4, 0.5, 5, 5}}});
    const DeepImage no_alpha = make_deep({{"Z", PixelType::Float}}, {{{1}}});
    try {
        deep_holdout(m, no_alpha);
        FAIL() << "expected an error";
    } catch (const Error& e) {
        EXPECT_EQ(e.code(), ErrorCode::MissingChannel);
        EXPECT_NE(std::string(e.what()).find("holdout"), std::string::npos) << e.what();
    }
    EXPECT_THROW(deep_holdout(no_alpha, m), Error);
}

namespace {

class HoldoutSuite : public ::testing::TestWithParam<fpc_test::RandomSuite> {};

constexpr fpc_test::Tolerance k_tolerance{1e-5, 1e-5};

/// A copy of `src` with every colour channel 0 (alphas and depths kept).
DeepImage without_colour(const DeepImage& src)
{
    const std::vector<const DeepImage*> one = {&src};
    DeepImage out = deep_merge(one);
    for (int c = 0; c < out.channel_count(); ++c)
        if (out.channels()[size_t(c)].role == ChannelRole::Color)
            std::fill_n(out.floats(c), out.sample_count(), 0.0f);
    return out;
}

/// `src` with one more colour channel, "main_alpha", holding a copy of A.
DeepImage with_alpha_copy(const DeepImage& src)
{
    std::vector<ChannelSpec> specs;
    for (const Channel& c : src.channels())
        specs.push_back({c.name, c.type});
    specs.push_back({"main_alpha", PixelType::Float});
    const DeepImage shell(src.data_window(), src.display_window(), make_channel_table(specs));
    DeepImage out = deep_merge({&src, &shell});
    std::copy_n(out.floats(out.find_channel("A")), out.sample_count(),
                out.floats(out.find_channel("main_alpha")));
    return out;
}

} // namespace

TEST_P(HoldoutSuite, FlattenIsTheMainShareOfTheMerge)
{
    const fpc_test::RandomDeepOptions o = GetParam().options;
    if (o.alphas != fpc_test::Alphas::Single)
        GTEST_SKIP() << "the alpha-as-colour expectation needs a single alpha group";
    const DeepImage m = fpc_test::random_deep(o);
    fpc_test::RandomDeepOptions ho = o;
    ho.seed = o.seed + 500;
    const DeepImage h = fpc_test::random_deep(ho);

    const DeepImage held = deep_holdout(m, h, Exec{Backend::Cpu, 2});
    FlatImage got = make_flat_image(held);
    flatten(got, held, {}, Exec{Backend::Cpu, 2});

    const DeepImage tagged = with_alpha_copy(m);
    const DeepImage black = without_colour(h);
    FlatImage expected = fpc_test::reference_of(deep_merge({&tagged, &black}));
    // Where nothing of the main image's coverage gets through (its share of alpha is 0), every
    // held-out sample has alpha 0 and the pixel flattens as empty (SPEC.md section 4), so the
    // emission of zero-alpha main samples is not seen either.
    const int share = expected.find_channel("main_alpha");
    for (int64_t p = 0; p < expected.pixel_count(); ++p)
        if (expected.floats(share)[p] == 0.0f)
            for (int c = 0; c < expected.channel_count(); ++c)
                if (expected.channels()[size_t(c)].role == ChannelRole::Color)
                    expected.floats(c)[p] = 0.0f;
    // Colours: the same channels; alpha: the composited copy of the main alpha.
    std::vector<std::string> colours;
    for (const Channel& c : got.channels())
        if (c.role == ChannelRole::Color)
            colours.push_back(c.name);
    EXPECT_TRUE(fpc_test::flat_near(got, expected, k_tolerance, colours));
    const Box2i& w = m.data_window();
    int64_t bad = 0;
    for (int y = w.ymin; y <= w.ymax; ++y)
        for (int x = w.xmin; x <= w.xmax; ++x) {
            const double g = got.floats(got.find_channel("A"))[got.pixel_index(x, y)];
            const double e =
                expected.floats(expected.find_channel("main_alpha"))[expected.pixel_index(x, y)];
            bad += std::fabs(g - e) <= 1e-5 + 1e-5 * std::fabs(e) ? 0 : 1;
        }
    EXPECT_EQ(bad, 0);
}

TEST_P(HoldoutSuite, EmptyHoldoutIsTheIdentity)
{
    const DeepImage m = fpc_test::random_deep(GetParam().options);
    DeepImage empty(m.data_window(), m.display_window(),
                    make_channel_table({{"A", PixelType::Float}, {"Z", PixelType::Float}}));
    const std::vector<uint32_t> none(size_t(m.pixel_count()), 0);
    empty.set_sample_counts(none.data());
    EXPECT_TRUE(fpc_test::deep_near(deep_holdout(m, empty), m, {}));
}

TEST_P(HoldoutSuite, NoHoldoutSampleReachesTheOutput)
{
    // Every output sample lies in the depth range of some main sample of its pixel.
    const DeepImage m = fpc_test::random_deep(GetParam().options);
    fpc_test::RandomDeepOptions ho = GetParam().options;
    ho.seed += 700;
    const DeepImage h = fpc_test::random_deep(ho);
    const DeepImage out = deep_holdout(m, h);
    const int z = m.find_channel("Z"), zback = m.find_channel("ZBack");
    int64_t strays = 0;
    for (int64_t p = 0; p < m.pixel_count(); ++p) {
        for (uint64_t i = out.offsets()[p]; i < out.offsets()[p + 1]; ++i) {
            bool inside = false;
            for (uint64_t k = m.offsets()[p]; k < m.offsets()[p + 1] && !inside; ++k) {
                const float front = m.floats(z)[k];
                const float back = zback >= 0 ? std::max(front, m.floats(zback)[k]) : front;
                inside = out.floats(z)[i] >= front && out.floats(z)[i] <= back;
            }
            strays += inside ? 0 : 1;
        }
    }
    EXPECT_EQ(strays, 0);
}

INSTANTIATE_TEST_SUITE_P(Random, HoldoutSuite, ::testing::ValuesIn(fpc_test::random_suites()),
                         [](const ::testing::TestParamInfo<fpc_test::RandomSuite>& suite) {
                             return std::string(suite.param.name);
                         });
