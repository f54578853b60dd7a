// OpenDCX subpixel masks: hand-computed pixels, the mask layout, and a per-subpixel reference
// (fpc's reference flatten of each subpixel's samples, averaged as OpenDCX's flattener does).
#include "subpixel_samples.h"
#include "test_support.h"

#include <fpc/error.h>
#include <fpc/flatten_reference.h>
#include <fpc/holdout.h>
#include <fpc/subpixel_mask.h>
#include <fpc/tidy.h>
#include <fpc/validate.h>

#include <cmath>
#include <random>
#include <string>
#include <vector>

namespace {

using fpc::Box2i;
using fpc::DeepImage;
using fpc::FlatImage;

using Sample = fpc_test::MaskedSample;
using fpc_test::flatten_reference_per_subpixel;
using fpc_test::masked_image;
using fpc_test::masked_volume_and_point;

constexpr uint64_t k_left_half = 0x0f0f0f0f0f0f0f0full; // columns 0..3 of every row
constexpr uint64_t k_bottom_row = 0xffull;              // OpenDCX row 0: the pixel's bottom

TEST(SubpixelMask, HalfCoveredFrontSampleGivesHalfItsColour)
{
    // An opaque red sample in front over the left half, an opaque blue legacy sample (mask 0,
    // whole pixel) behind: 32 subpixels see red, 32 blue.
    const DeepImage image = masked_image(
        {{{1.0f, 0.0f, 0.0f, 1.0f, 1.0f, k_left_half}, {0.0f, 0.0f, 1.0f, 1.0f, 2.0f, 0}}});
    ASSERT_TRUE(fpc::has_subpixel_masks(image.channels()));
    const FlatImage flat = fpc::flatten_subpixel_masks(image);
    ASSERT_EQ(flat.data_window(), image.data_window());
    EXPECT_FLOAT_EQ(flat.floats(flat.find_channel("R"))[0], 0.5f);
    EXPECT_FLOAT_EQ(flat.floats(flat.find_channel("B"))[0], 0.5f);
    EXPECT_FLOAT_EQ(flat.floats(flat.find_channel("A"))[0], 1.0f);
    EXPECT_EQ(flat.find_channel("deepabuf.sp1"), -1);
    EXPECT_EQ(flat.find_channel("deepmeta.flags"), -1);
}

TEST(SubpixelMask, SemiTransparentCoverageByHand)
{
    // A 0.5-alpha sample over the bottom row only (8 of 64 subpixels), nothing behind:
    // alpha = 8/64 * 0.5, colour the same fraction of its premultiplied 0.4.
    const DeepImage image = masked_image({{{0.4f, 0.0f, 0.0f, 0.5f, 1.0f, k_bottom_row}}});
    const FlatImage flat = fpc::flatten_subpixel_masks(image);
    EXPECT_FLOAT_EQ(flat.floats(flat.find_channel("A"))[0], 0.5f / 8.0f);
    EXPECT_FLOAT_EQ(flat.floats(flat.find_channel("R"))[0], 0.4f / 8.0f);
}

TEST(SubpixelMask, MaskBitsAreYUpAndSplitLowHigh)
{
    // Bit 0: bottom-left subpixel, which is EXR row 7 of the pixel. Bit 40 (sy 5, sx 0, in the
    // high word): EXR row 2, column 0. Bit 63: top-right, EXR row 0, column 7.
    const DeepImage image = masked_image({{{0.1f, 0.0f, 0.0f, 0.5f, 1.0f, 1ull << 0},
                                           {0.2f, 0.0f, 0.0f, 0.5f, 2.0f, 1ull << 40},
                                           {0.3f, 0.0f, 0.0f, 0.5f, 3.0f, 1ull << 63}},
                                          {}});
    const DeepImage sub = fpc::expand_subpixel_masks(image);
    EXPECT_EQ(sub.data_window(), (Box2i{0, 0, 15, 7}));
    EXPECT_EQ(sub.display_window(), (Box2i{0, 0, 15, 7}));
    EXPECT_EQ(sub.sample_count(), 3u);
    const int r = sub.find_channel("R");
    const auto only_sample = [&](int x, int y) {
        const int64_t p = sub.pixel_index(x, y);
        EXPECT_EQ(sub.samples_in_pixel(p), 1u) << x << "," << y;
        return sub.floats(r)[sub.offsets()[p]];
    };
    EXPECT_FLOAT_EQ(only_sample(0, 7), 0.1f);
    EXPECT_FLOAT_EQ(only_sample(0, 2), 0.2f);
    EXPECT_FLOAT_EQ(only_sample(7, 0), 0.3f);
    EXPECT_EQ(sub.channel_count(), 5);
}

TEST(SubpixelMask, MaskBitsThatReadAsNaNOrInfPassValidation)
{
    // High word 0x7f800000 reads as +Inf, 0xffc00001 as a NaN: valid masks (rows 6 and 7).
    DeepImage image = masked_image({{{0.1f, 0.0f, 0.0f, 0.5f, 1.0f, 0x7f80000000000000ull},
                                     {0.1f, 0.0f, 0.0f, 0.5f, 2.0f, 0xffc0000100000000ull}}});
    EXPECT_NO_THROW(fpc::validate_samples(image));
    EXPECT_TRUE(fpc::is_subpixel_mask_channel("deepmeta.flags"));
    EXPECT_FALSE(fpc::is_subpixel_mask_channel("R"));
    image.floats(0)[1] = NAN; // a NaN colour is still invalid input
    EXPECT_THROW(fpc::validate_samples(image), fpc::Error);
}

TEST(SubpixelMask, OldChannelNamesAreRead)
{
    const auto channels = fpc::make_channel_table({{"A"}, {"spmask.1"}, {"spmask.2"}});
    EXPECT_TRUE(fpc::has_subpixel_masks(channels));
    EXPECT_FALSE(fpc::has_subpixel_masks(fpc::make_channel_table({{"A"}, {"deepabuf.sp1"}})));
}

TEST(SubpixelMask, HalfMaskChannelsAndMissingMasksAreRejected)
{
    const Box2i w{0, 0, 0, 0};
    DeepImage half(w, w,
                   fpc::make_channel_table({{"A"},
                                            {"deepabuf.sp1", fpc::PixelType::Half},
                                            {"deepabuf.sp2", fpc::PixelType::Half}}));
    const uint32_t none = 0;
    half.set_sample_counts(&none);
    EXPECT_THROW(fpc::expand_subpixel_masks(half), fpc::Error);
    DeepImage plain(w, w, fpc::make_channel_table({{"A"}}));
    plain.set_sample_counts(&none);
    try {
        fpc::expand_subpixel_masks(plain);
        FAIL() << "no error";
    } catch (const fpc::Error& e) {
        EXPECT_EQ(e.code(), fpc::ErrorCode::MissingChannel);
    }
}

TEST(SubpixelMask, PlainFlattenLeavesTheMaskChannelsOut)
{
    // A mask whose halves read as NaN (0x7fc00000) and +inf (0x7f800000), and a half mask. The
    // plain flatten neither reads nor writes the mask channels: each sample covers its pixel.
    const uint64_t nan_inf = uint64_t(0x7f800000u) << 32 | 0x7fc00000u;
    const DeepImage image = masked_image(
        {{{0.25f, 0.0f, 0.0f, 0.5f, 3.0f, nan_inf}, {0.0f, 0.0f, 0.5f, 1.0f, 4.0f, k_left_half}}});
    std::vector<std::string> names;
    for (const fpc::Channel& c : fpc::flatten_channels(image.channels()))
        names.push_back(c.name);
    EXPECT_EQ(names, (std::vector<std::string>{"R", "G", "B", "A", "Z"}));
    // Front to back: R = 0.25, B = (1 - 0.5) * 0.5 = 0.25, A = 0.5 + (1 - 0.5) * 1 = 1, Z = 3.
    const auto check = [](const FlatImage& flat) {
        ASSERT_EQ(flat.channel_count(), 5);
        EXPECT_FLOAT_EQ(flat.floats(flat.find_channel("R"))[0], 0.25f);
        EXPECT_EQ(flat.floats(flat.find_channel("G"))[0], 0.0f);
        EXPECT_FLOAT_EQ(flat.floats(flat.find_channel("B"))[0], 0.25f);
        EXPECT_FLOAT_EQ(flat.floats(flat.find_channel("A"))[0], 1.0f);
        EXPECT_EQ(flat.floats(flat.find_channel("Z"))[0], 3.0f);
    };
    FlatImage ref = fpc::make_flat_image(image);
    fpc::flatten_reference(ref, image);
    {
        SCOPED_TRACE("reference");
        check(ref);
    }
    for (fpc::Schedule schedule : {fpc::Schedule::Pixel, fpc::Schedule::Fragment}) {
        SCOPED_TRACE(fpc::to_string(schedule));
        FlatImage flat = fpc::make_flat_image(image);
        fpc::FlattenOptions options;
        options.schedule = schedule;
        fpc::flatten(flat, image, options, {fpc::Backend::Cpu});
        check(flat);
    }
}

TEST(SubpixelMask, BoxFlattenEqualsFlattenReferencePerSubpixel)
{
    std::mt19937_64 rng(3);
    std::uniform_real_distribution<float> unit(0.0f, 1.0f);
    std::vector<std::vector<Sample>> pixels(12);
    for (auto& p : pixels) {
        const int n = int(rng() % 5);
        for (int k = 0; k < n; ++k) {
            const float a = unit(rng) < 0.2f ? 1.0f : unit(rng);
            // Random masks, some legacy (0), some full, some a few bits.
            const uint64_t r = rng();
            const uint64_t mask = k == 0 && unit(rng) < 0.3f ? 0 : unit(rng) < 0.3f ? r & rng() : r;
            p.push_back({a * unit(rng), a * unit(rng), a * unit(rng), a, 10.0f * unit(rng), mask});
        }
    }
    const DeepImage image = masked_image(pixels);
    const FlatImage got = fpc::flatten_subpixel_masks(image, {}, {}, {fpc::Backend::Cpu});
    EXPECT_TRUE(fpc_test::flat_near(got, flatten_reference_per_subpixel(image), {2e-6, 1e-6},
                                    {"R", "G", "B", "A"}));
}

TEST(SubpixelMask, OtherFiltersReconstructFromTheSubpixels)
{
    // Pixel 0: a red sample over its 2x2 centre subpixels (columns and rows 3 and 4); pixel 1:
    // a legacy (full) green one. A gaussian one output pixel wide spans the 8 subpixels of its
    // pixel on each axis: subpixel i, centred at i + 0.5, is (i + 0.5 - 4) / 8 output pixels
    // from the pixel's centre, t = that / 0.5 of the half-width, weight exp(-2 t^2)
    // (OpenImageIO's gaussian). Per axis the weights are divided by their sum, so red and
    // alpha in pixel 0 are ((w3 + w4) / sum)^2; pixel 1 is fully covered, so 1.
    const uint64_t centre = (1ull << 27) | (1ull << 28) | (1ull << 35) | (1ull << 36);
    const DeepImage image = masked_image(
        {{{1.0f, 0.0f, 0.0f, 1.0f, 1.0f, centre}}, {{0.0f, 1.0f, 0.0f, 1.0f, 1.0f, 0}}});
    fpc::ResampleOptions options;
    options.filter = fpc::make_filter("gaussian", 1.0f); // one output pixel wide
    const FlatImage got = fpc::flatten_subpixel_masks(image, options);
    double w[8], sum = 0.0;
    for (int i = 0; i < 8; ++i) {
        const double t = (i + 0.5 - 4.0) / 8.0 / 0.5;
        w[i] = std::exp(-2.0 * t * t);
        sum += w[i];
    }
    const double axis = (w[3] + w[4]) / sum; // about 0.404
    const int r = got.find_channel("R"), g = got.find_channel("G"), a = got.find_channel("A");
    // 1e-5: OpenImageIO's (and fpc's) gaussian uses a fast exp, about 1e-5 relative off std::exp.
    EXPECT_NEAR(got.floats(r)[0], axis * axis, 1e-5);
    EXPECT_NEAR(got.floats(a)[0], axis * axis, 1e-5);
    EXPECT_EQ(got.floats(g)[0], 0.0f);
    EXPECT_NEAR(got.floats(g)[1], 1.0, 1e-6);
    EXPECT_NEAR(got.floats(a)[1], 1.0, 1e-6);
    // The box gives the centre sample 4/64 of the pixel; the gaussian, heavier there, more.
    const FlatImage box = fpc::flatten_subpixel_masks(image);
    EXPECT_FLOAT_EQ(box.floats(r)[0], 4.0f / 64.0f);
}

constexpr float k_matte = 2.0f;    // DeepFlags::MATTE_OBJECT
constexpr float k_additive = 4.0f; // DeepFlags::ADDITIVE
// Partial subpixel-coverage weight bits (0x4000, 0x8000: 0.25, 0.5) beside a flag: not read.
constexpr float k_matte_quarter = 2.0f + 16384.0f;
constexpr float k_additive_half = 4.0f + 32768.0f;

TEST(SubpixelMask, MatteSamplesCutOutWhatIsBehindThem)
{
    const DeepImage image = masked_image({
        // A 0.5 matte (its own red is never added) in front of red 0.8 / alpha 0.8: the red
        // shows through the matte's transmittance, R = A = 0.5 * 0.8 = 0.4; Z is the red's.
        {{0.3f, 0.0f, 0.0f, 0.5f, 1.0f, 0, k_matte}, {0.8f, 0.0f, 0.0f, 0.8f, 2.0f, 0}},
        // An opaque matte behind red 0.4 / alpha 0.5 takes nothing away: R = 0.4, A = 0.5.
        {{0.4f, 0.0f, 0.0f, 0.5f, 1.0f, 0}, {0.0f, 0.0f, 0.0f, 1.0f, 2.0f, 0, k_matte_quarter}},
        // An opaque matte over the left half in front of opaque green over the whole pixel:
        // green in the 32 right subpixels only, G = A = 0.5.
        {{0.0f, 0.0f, 0.0f, 1.0f, 1.0f, k_left_half, k_matte}, {0.0f, 1.0f, 0.0f, 1.0f, 2.0f, 0}},
    });
    const FlatImage flat = fpc::flatten_subpixel_masks(image, {}, {}, {fpc::Backend::Cpu});
    const int r = flat.find_channel("R"), g = flat.find_channel("G"), a = flat.find_channel("A"),
              z = flat.find_channel("Z");
    EXPECT_NEAR(flat.floats(r)[0], 0.4, 1e-6);
    EXPECT_NEAR(flat.floats(a)[0], 0.4, 1e-6);
    EXPECT_EQ(flat.floats(z)[0], 2.0f);
    EXPECT_NEAR(flat.floats(r)[1], 0.4, 1e-6);
    EXPECT_NEAR(flat.floats(a)[1], 0.5, 1e-6);
    EXPECT_EQ(flat.floats(z)[1], 1.0f);
    EXPECT_NEAR(flat.floats(g)[2], 0.5, 1e-6);
    EXPECT_NEAR(flat.floats(a)[2], 0.5, 1e-6);
    EXPECT_EQ(flat.floats(r)[2], 0.0f);
}

TEST(SubpixelMask, AdjacentAdditiveSamplesAddUp)
{
    const DeepImage image = masked_image({
        // Additive red 0.3 / 0.3 and blue 0.4 / 0.4 add to one sample of alpha 0.7 (laid over
        // each other they would give B = 0.7 * 0.4), then opaque white behind shows through
        // 0.3: R = 0.3 + 0.3 = 0.6, G = 0.3, B = 0.4 + 0.3 = 0.7, A = 1.
        {{0.3f, 0.0f, 0.0f, 0.3f, 1.0f, 0, k_additive},
         {0.0f, 0.0f, 0.4f, 0.4f, 1.5f, 0, k_additive},
         {1.0f, 1.0f, 1.0f, 1.0f, 3.0f, 0}},
        // Alphas 0.8 + 0.6 = 1.4 > 1: both scaled by 1 / 1.4, R = 0.8 / 1.4, G = 0.6 / 1.4.
        {{0.8f, 0.0f, 0.0f, 0.8f, 1.0f, 0, k_additive},
         {0.0f, 0.6f, 0.0f, 0.6f, 2.0f, 0, k_additive_half}},
        // Stored out of depth order: plain red 0.5 / 0.5 at Z 1 in front of the additive blue
        // 0.3 (Z 3) and green 0.2 (Z 5), which add to alpha 0.5 behind the red's 0.5
        // transmittance: B = 0.15, G = 0.1, A = 0.5 + 0.25 = 0.75.
        {{0.0f, 0.2f, 0.0f, 0.2f, 5.0f, 0, k_additive},
         {0.5f, 0.0f, 0.0f, 0.5f, 1.0f, 0},
         {0.0f, 0.0f, 0.3f, 0.3f, 3.0f, 0, k_additive}},
    });
    const FlatImage flat = fpc::flatten_subpixel_masks(image, {}, {}, {fpc::Backend::Cpu});
    const int r = flat.find_channel("R"), g = flat.find_channel("G"), b = flat.find_channel("B"),
              a = flat.find_channel("A");
    EXPECT_NEAR(flat.floats(r)[0], 0.6, 1e-6);
    EXPECT_NEAR(flat.floats(g)[0], 0.3, 1e-6);
    EXPECT_NEAR(flat.floats(b)[0], 0.7, 1e-6);
    EXPECT_NEAR(flat.floats(a)[0], 1.0, 1e-6);
    EXPECT_NEAR(flat.floats(r)[1], 0.8 / 1.4, 1e-6);
    EXPECT_NEAR(flat.floats(g)[1], 0.6 / 1.4, 1e-6);
    EXPECT_NEAR(flat.floats(a)[1], 1.0, 1e-6);
    EXPECT_NEAR(flat.floats(r)[2], 0.5, 1e-6);
    EXPECT_NEAR(flat.floats(b)[2], 0.15, 1e-6);
    EXPECT_NEAR(flat.floats(g)[2], 0.1, 1e-6);
    EXPECT_NEAR(flat.floats(a)[2], 0.75, 1e-6);
}

TEST(SubpixelMask, FlagValuesThatAreNotFlagsAreIgnored)
{
    // Negative, NaN and huge values carry no flags: a plain over of the two samples.
    // R = 0.5 + 0.5 * 0.4 = 0.7, A = 0.5 + 0.5 * 0.5 = 0.75.
    for (float bad : {-2.0f, std::nanf(""), 3.0e7f}) {
        const DeepImage image = masked_image(
            {{{0.5f, 0.0f, 0.0f, 0.5f, 1.0f, 0, bad}, {0.4f, 0.0f, 0.0f, 0.5f, 2.0f, 0, bad}}});
        const FlatImage flat = fpc::flatten_subpixel_masks(image, {}, {}, {fpc::Backend::Cpu});
        EXPECT_NEAR(flat.floats(flat.find_channel("R"))[0], 0.7, 1e-6) << bad;
        EXPECT_NEAR(flat.floats(flat.find_channel("A"))[0], 0.75, 1e-6) << bad;
    }
}

TEST(SubpixelMask, TidyCopiesMaskBitsFromTheSourceSample)
{
    const DeepImage src = masked_volume_and_point();
    const DeepImage out = fpc::tidy(src);
    ASSERT_EQ(out.sample_count(), 3u); // volume 1..2, point at 2, volume 2..3
    const float* z = out.floats(out.find_channel("Z"));
    const float* zback = out.floats(out.find_channel("ZBack"));
    for (uint64_t i = 0; i < out.sample_count(); ++i) {
        const uint64_t from = z[i] == zback[i] ? 1 : 0; // the point is the only zero-length one
        EXPECT_TRUE(fpc_test::same_mask_bits(out, i, src, from));
    }
    // The split volume pieces carry alpha 1 - sqrt(0.5) each (half the extent of alpha 0.5).
    const float* a = out.floats(out.find_channel("A"));
    EXPECT_NEAR(a[0], 1.0 - std::sqrt(0.5), 1e-6);
}

TEST(SubpixelMask, FlattenOfTidyEqualsFlattenOfMaskedImage)
{
    const DeepImage src = masked_volume_and_point();
    const FlatImage direct = fpc::flatten_subpixel_masks(src);
    const FlatImage tidied = fpc::flatten_subpixel_masks(fpc::tidy(src));
    for (const char* name : {"R", "G", "B", "A"}) {
        const int c = direct.find_channel(name);
        ASSERT_GE(c, 0) << name;
        EXPECT_NEAR(tidied.floats(tidied.find_channel(name))[0], direct.floats(c)[0], 1e-6) << name;
    }
}

TEST(SubpixelMask, HoldoutLeavesMaskBitsUnchanged)
{
    const DeepImage src = masked_volume_and_point();
    const Box2i w{0, 0, 0, 0};
    DeepImage holdout(w, w, fpc::make_channel_table({{"A"}, {"Z"}}));
    const uint32_t count = 1;
    holdout.set_sample_counts(&count);
    holdout.floats(0)[0] = 0.5f; // in front of both samples: transmittance 0.5
    holdout.floats(1)[0] = 0.5f;
    const DeepImage out = fpc::deep_holdout(src, holdout);
    ASSERT_EQ(out.sample_count(), 3u); // the volume is split at the point, as by tidy
    const float* z = out.floats(out.find_channel("Z"));
    const float* zback = out.floats(out.find_channel("ZBack"));
    for (uint64_t i = 0; i < out.sample_count(); ++i) {
        const bool point = z[i] == zback[i];
        EXPECT_TRUE(fpc_test::same_mask_bits(out, i, src, point ? 1 : 0));
        if (point) {
            // The holdout does act. Behind the holdout (0.5) and the front volume piece
            // (alpha v = 1 - sqrt(0.5)) the point is seen through t = 0.5 * sqrt(0.5); the
            // held-out samples in front keep alpha 0.5 * v, so its blue is
            // t / (1 - 0.5 * v) = sqrt(2) - 1 (laid under them, it adds t).
            EXPECT_NEAR(out.floats(out.find_channel("B"))[i], std::sqrt(2.0) - 1.0, 1e-6);
        }
    }
}

TEST(SubpixelMask, UintFlagsChannelIsRejected)
{
    const Box2i w{0, 0, 0, 0};
    DeepImage image(
        w, w,
        fpc::make_channel_table(
            {{"A"}, {"deepabuf.sp1"}, {"deepabuf.sp2"}, {"deepmeta.flags", fpc::PixelType::Uint}}));
    const uint32_t count = 1;
    image.set_sample_counts(&count);
    image.floats(0)[0] = 1.0f;
    image.floats(1)[0] = 0.0f;
    image.floats(2)[0] = 0.0f;
    image.uints(3)[0] = 2u; // matte
    try {
        fpc::flatten_subpixel_masks(image);
        FAIL() << "no error";
    } catch (const fpc::Error& e) {
        EXPECT_EQ(e.code(), fpc::ErrorCode::InvalidArgument);
        EXPECT_NE(std::string(e.what()).find("\"deepmeta.flags\""), std::string::npos) << e.what();
    }
}

} // namespace
