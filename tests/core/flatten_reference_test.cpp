// The reference flatten on cases whose answers are worked out by hand (SPEC.md sections 2-4).
// Expected values are written as arithmetic in the test, never taken from fpc code; <cmath>
// only evaluates formulas written out here. Results are float, inputs are stored as float, so
// comparisons allow an absolute 1e-6.
#include "test_support.h"

#include <fpc/channel.h>
#include <fpc/deep_image.h>
#include <fpc/error.h>
#include <fpc/flat_image.h>
#include <fpc/flatten.h>
#include <fpc/flatten_reference.h>

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <numeric>
#include <random>
#include <string>
#include <vector>

using namespace fpc;

namespace {

constexpr double k_tol = 1e-6;
const double k_inf = std::numeric_limits<double>::infinity();
const double k_ln2 = std::log(2.0);

using fpc_test::make_deep;
using fpc_test::PixelSamples;
using fpc_test::SampleValues;

FlatImage flatten_ref(const DeepImage& src)
{
    FlatImage dst = make_flat_image(src);
    flatten_reference(dst, src);
    return dst;
}

/// Value of a flat channel at pixel x of row 0.
double at(const FlatImage& image, const char* name, int x = 0)
{
    const int c = image.find_channel(name);
    EXPECT_GE(c, 0) << "no channel \"" << name << "\"";
    if (c < 0)
        return std::nan("");
    const int64_t p = image.pixel_index(x, 0);
    if (image.channels()[c].type == PixelType::Uint)
        return double(image.uints(c)[p]);
    return double(image.floats(c)[p]);
}

/// Volume split (SPEC.md section 3): alpha of the fraction x of a sample of alpha a.
double split_a(double a, double x)
{
    return 1.0 - std::pow(1.0 - a, x);
}

const std::vector<ChannelSpec> k_rgbaz = {{"R"}, {"G"}, {"B"}, {"A"}, {"Z"}};
const std::vector<ChannelSpec> k_raz = {{"R"}, {"A"}, {"Z"}};
const std::vector<ChannelSpec> k_razb = {{"R"}, {"A"}, {"Z"}, {"ZBack"}};

} // namespace

TEST(ReferenceFlatten, SinglePoint)
{
    // One sample passes through: C = c, A = a, Z = its Z.
    const DeepImage src = make_deep(k_rgbaz, {{{0.4, 0.2, 0.1, 0.5, 3.0}}});
    const FlatImage out = flatten_ref(src);
    EXPECT_NEAR(at(out, "R"), 0.4, k_tol);
    EXPECT_NEAR(at(out, "G"), 0.2, k_tol);
    EXPECT_NEAR(at(out, "B"), 0.1, k_tol);
    EXPECT_NEAR(at(out, "A"), 0.5, k_tol);
    EXPECT_EQ(at(out, "Z"), 3.0);
}

TEST(ReferenceFlatten, TwoPointsSortedAndUnsorted)
{
    // front (Z=1): a = 0.5, R = 0.5; back (Z=2): a = 0.5, R = 0.25.
    // A = 0.5 + (1 - 0.5) * 0.5 = 0.75;  R = 0.5 + (1 - 0.5) * 0.25 = 0.625.
    const SampleValues front = {0.5, 0.5, 1.0};
    const SampleValues back = {0.25, 0.5, 2.0};
    const DeepImage src = make_deep(k_raz, {{front, back}, {back, front}});
    const FlatImage out = flatten_ref(src);
    for (int x = 0; x < 2; ++x) {
        EXPECT_NEAR(at(out, "A", x), 0.75, k_tol) << "pixel " << x;
        EXPECT_NEAR(at(out, "R", x), 0.625, k_tol) << "pixel " << x;
        EXPECT_EQ(at(out, "Z", x), 1.0) << "pixel " << x;
    }
    // Stored order does not matter once sorted: bit-identical.
    EXPECT_EQ(at(out, "R", 0), at(out, "R", 1));
    EXPECT_EQ(at(out, "A", 0), at(out, "A", 1));
}

TEST(ReferenceFlatten, PointBehindOpaquePointContributesNothing)
{
    // front (Z=1): a = 1, R = 0.3. Behind it a sample with a huge (finite) colour, stored first.
    // A = 1; R = 0.3 + (1 - 1) * 3e38 = 0.3 (and accumulation stops, so nothing is added).
    const DeepImage src = make_deep(k_raz, {{{3e38, 0.7, 2.0}, {0.3, 1.0, 1.0}}});
    const FlatImage out = flatten_ref(src);
    EXPECT_NEAR(at(out, "R"), 0.3, k_tol);
    EXPECT_EQ(at(out, "A"), 1.0);
    EXPECT_EQ(at(out, "Z"), 1.0);
}

TEST(ReferenceFlatten, AlphaExactlyZeroAndOne)
{
    // pixel 0: Z=1 a = 0, R = 0 (transparent), then Z=2 a = 1, R = 0.6.
    //   A = 0 + 1 * 1 = 1;  R = 0 + 1 * 0.6 = 0.6;  Z = 2 (the first sample with non-zero alpha).
    // pixel 1: a lone opaque sample: A = 1 exactly, R = 0.6.
    const DeepImage src = make_deep(k_raz, {{{0.0, 0.0, 1.0}, {0.6, 1.0, 2.0}}, {{0.6, 1.0, 5.0}}});
    const FlatImage out = flatten_ref(src);
    EXPECT_EQ(at(out, "A", 0), 1.0);
    EXPECT_NEAR(at(out, "R", 0), 0.6, k_tol);
    EXPECT_EQ(at(out, "Z", 0), 2.0);
    EXPECT_EQ(at(out, "A", 1), 1.0);
    EXPECT_NEAR(at(out, "R", 1), 0.6, k_tol);
    EXPECT_EQ(at(out, "Z", 1), 5.0);
}

TEST(ReferenceFlatten, EmptyPixel)
{
    // pixel 0 has no samples: colour 0, alpha 0, Z = +inf, id 0. pixel 1 has one sample.
    const std::vector<ChannelSpec> specs = {{"R"}, {"A"}, {"Z"}, {"id", PixelType::Uint}};
    const DeepImage src = make_deep(specs, {{}, {{0.5, 0.5, 1.0, 7.0}}});
    const FlatImage out = flatten_ref(src);
    EXPECT_EQ(at(out, "R", 0), 0.0);
    EXPECT_EQ(at(out, "A", 0), 0.0);
    EXPECT_EQ(at(out, "Z", 0), k_inf);
    EXPECT_EQ(at(out, "id", 0), 0.0);
    EXPECT_NEAR(at(out, "R", 1), 0.5, k_tol);
    EXPECT_EQ(at(out, "id", 1), 7.0);
}

TEST(ReferenceFlatten, CoincidentPointsMerge)
{
    // Two points at Z=1: a1 = a2 = 0.5, c1 = 0.5, c2 = 0.
    // a = a1 + a2 - a1*a2 = 0.75. u1 = u2 = -log(0.5) = ln2, v1 = v2 = ln2/0.5 = 2 ln2,
    // w = a / (u1 + u2) = 0.75 / (2 ln2); c = w * (0.5 * 2 ln2 + 0) = 0.75 * 0.5 = 0.375.
    const DeepImage src = make_deep(k_raz, {{{0.5, 0.5, 1.0}, {0.0, 0.5, 1.0}}});
    const FlatImage out = flatten_ref(src);
    EXPECT_NEAR(at(out, "A"), 0.75, k_tol);
    EXPECT_NEAR(at(out, "R"), 0.375, k_tol);
    // Not the plain over of the two (0.5 + 0.5 * 0 = 0.5), nor its reverse (0 + 0.5 * 0.5 = 0.25).
}

TEST(ReferenceFlatten, ThreeCoincidentPointsMerge)
{
    // Three points at Z=1, a = 0.5 each, c = 0.3, 0.1, 0.2. Fold: a = 1 - 0.5^3 = 0.875;
    // U = 3 ln2, every v = 2 ln2, w = 0.875 / (3 ln2);
    // c = w * 2 ln2 * (0.3 + 0.1 + 0.2) = 0.875 * (2/3) * 0.6 = 0.35. Any stored order.
    const SampleValues s1 = {0.3, 0.5, 1.0}, s2 = {0.1, 0.5, 1.0}, s3 = {0.2, 0.5, 1.0};
    const DeepImage src = make_deep(k_raz, {{s1, s2, s3}, {s3, s1, s2}, {s2, s3, s1}});
    const FlatImage out = flatten_ref(src);
    for (int x = 0; x < 3; ++x) {
        EXPECT_NEAR(at(out, "A", x), 0.875, k_tol) << "pixel " << x;
        EXPECT_NEAR(at(out, "R", x), 0.35, k_tol) << "pixel " << x;
    }
}

TEST(ReferenceFlatten, ThreeCoincidentPointsUnequalAlphas)
{
    // a = 0.5, 0.75, 0.2 with c = 0.25, 0.6, 0.1 at Z=2, stored in two orders.
    // a = 1 - 0.5 * 0.25 * 0.8 = 0.9. u_k = -log1p(-a_k); c = a / (sum u) * sum(c_k * u_k / a_k).
    const double a[3] = {0.5, 0.75, 0.2}, c[3] = {0.25, 0.6, 0.1};
    double u_sum = 0.0, cv_sum = 0.0;
    for (int k = 0; k < 3; ++k) {
        const double u = -std::log1p(-a[k]);
        u_sum += u;
        cv_sum += c[k] * u / a[k];
    }
    const double expected_c = 0.9 / u_sum * cv_sum;
    const SampleValues s1 = {c[0], a[0], 2.0}, s2 = {c[1], a[1], 2.0}, s3 = {c[2], a[2], 2.0};
    const DeepImage src = make_deep(k_raz, {{s1, s2, s3}, {s3, s2, s1}});
    const FlatImage out = flatten_ref(src);
    for (int x = 0; x < 2; ++x) {
        EXPECT_NEAR(at(out, "A", x), 0.9, k_tol) << "pixel " << x;
        EXPECT_NEAR(at(out, "R", x), expected_c, k_tol) << "pixel " << x;
    }
}

TEST(ReferenceFlatten, CoincidentNearOpaquePointsKeepTheirOpticalDepth)
{
    // Three points at Z=1 with a = 1 - 2^-23 (exact in float; not opaque), c = 0.3, 0.6, 0.9.
    // Each u = -log(2^-23) = 23 ln2, U = 69 ln2, and the merged a = 1 - 2^-69 (1.0 in double).
    // c = a / U * sum(c_k * u / a_k) = (a / a_k) * (0.3 + 0.6 + 0.9) / 3 = 0.6 / (1 - 2^-23).
    // The fold must carry U = u1 + u2 + u3: recomputing u from the merged alpha after two
    // samples would give -log1p(-1.0) = inf at the third, w = 0 and c = 0.
    const double a = 1.0 - std::ldexp(1.0, -23);
    const DeepImage src = make_deep(k_raz, {{{0.3, a, 1.0}, {0.6, a, 1.0}, {0.9, a, 1.0}}});
    const FlatImage out = flatten_ref(src);
    EXPECT_EQ(at(out, "A"), 1.0);
    EXPECT_NEAR(at(out, "R"), 0.6 / a, k_tol);
}

TEST(ReferenceFlatten, CoincidentPointsWithOpaqueTakeMeanOfOpaque)
{
    // pixel 0: at Z=1 (a=1, c=0.2), (a=0.5, c=0.4), (a=1, c=0.6); behind at Z=2 (a=0.5, c=0.9).
    //   Merged: a = 1 exactly, c = mean of the opaque colours = (0.2 + 0.6) / 2 = 0.4.
    //   The sample behind adds nothing: A = 1, R = 0.4.
    // pixel 1: one opaque and one not at Z=1: c = the opaque one's, 0.7.
    const DeepImage src =
        make_deep(k_raz, {{{0.2, 1.0, 1.0}, {0.9, 0.5, 2.0}, {0.4, 0.5, 1.0}, {0.6, 1.0, 1.0}},
                          {{0.3, 0.5, 1.0}, {0.7, 1.0, 1.0}}});
    const FlatImage out = flatten_ref(src);
    EXPECT_EQ(at(out, "A", 0), 1.0);
    EXPECT_NEAR(at(out, "R", 0), 0.4, k_tol);
    EXPECT_EQ(at(out, "A", 1), 1.0);
    EXPECT_NEAR(at(out, "R", 1), 0.7, k_tol);
}

TEST(ReferenceFlatten, VolumeSplitByPoint)
{
    // Volume [0, 4): a = 0.75, R = 0.6; point at Z=1: a = 0.5, R = 0.5. The point cuts the volume
    // at x = 1/4:
    //   front [0,1): a_f = 1 - 0.25^0.25 = 1 - 1/sqrt(2);  c_f = 0.6 * a_f / 0.75 = 0.8 a_f
    //   back  [1,4): a_b = 1 - 0.25^0.75 = 1 - 1/(2 sqrt(2));  c_b = 0.8 a_b
    // Sorted (Z, ZBack): front (0,4->1), point (1,1), back (1,4).
    //   A = 1 - (1 - a_f) * 0.5 * (1 - a_b) = 1 - (1/sqrt2) * 0.5 * (1/(2 sqrt2)) = 1 - 0.125
    //   R = c_f + (1 - a_f) * 0.5 + (1 - a_f) * 0.5 * c_b
    const double a_f = split_a(0.75, 0.25), a_b = split_a(0.75, 0.75);
    const double c_f = 0.8 * a_f, c_b = 0.8 * a_b;
    const double expected_r = c_f + (1 - a_f) * 0.5 + (1 - a_f) * 0.5 * c_b;
    EXPECT_NEAR(a_f, 1.0 - 1.0 / std::sqrt(2.0), 1e-15); // the arithmetic above, checked
    // Stored in both orders.
    const SampleValues volume = {0.6, 0.75, 0.0, 4.0}, point = {0.5, 0.5, 1.0, 1.0};
    const DeepImage src = make_deep(k_razb, {{volume, point}, {point, volume}});
    const FlatImage out = flatten_ref(src);
    for (int x = 0; x < 2; ++x) {
        EXPECT_NEAR(at(out, "A", x), 0.875, k_tol) << "pixel " << x;
        EXPECT_NEAR(at(out, "R", x), expected_r, k_tol) << "pixel " << x;
        EXPECT_EQ(at(out, "Z", x), 0.0) << "pixel " << x;
    }
    EXPECT_EQ(out.find_channel("ZBack"), -1); // ZBack is not written
    // Without the split, over in (Z, ZBack) order would give 0.6 + 0.25 * 0.5 = 0.725.
    EXPECT_GT(std::fabs(expected_r - 0.725), 0.01);
}

TEST(ReferenceFlatten, LoneVolumeIsUnchanged)
{
    // Nothing cuts [1, 3): it composites as one sample: A = 0.6, R = 0.3, Z = 1.
    const DeepImage src = make_deep(k_razb, {{{0.3, 0.6, 1.0, 3.0}}});
    const FlatImage out = flatten_ref(src);
    EXPECT_NEAR(at(out, "A"), 0.6, k_tol);
    EXPECT_NEAR(at(out, "R"), 0.3, k_tol);
    EXPECT_EQ(at(out, "Z"), 1.0);
}

TEST(ReferenceFlatten, PartiallyOverlappingVolumes)
{
    // V1 [0, 2): a = 0.5, R = 0.25.  V2 [1, 3): a = 0.75, R = 0.6. Boundaries 0, 1, 2, 3.
    // Splits (x = 1/2 everywhere):
    //   V1 -> [0,1) and [1,2): a1 = 1 - 0.5^0.5 = 1 - 1/sqrt2, c1 = 0.25 * a1 / 0.5 = 0.5 a1
    //   V2 -> [1,2) and [2,3): a2 = 1 - 0.25^0.5 = 0.5,        c2 = 0.6 * 0.5 / 0.75 = 0.4
    // Merge at [1,2): a_m = a1 + a2 - a1 a2; u1 = -log1p(-a1) = ln2 / 2, u2 = ln2;
    //   v1 = u1 / a1, v2 = u2 / a2; w = a_m / (u1 + u2); c_m = w (c1 v1 + c2 v2)
    //   (by hand: c1 v1 = 0.5 u1 = ln2/4, c2 v2 = 0.4 * 2 ln2 = 0.8 ln2, so
    //    c_m = a_m / (1.5 ln2) * 1.05 ln2 = 0.7 a_m)
    // Composite [0,1) (a1, c1), [1,2) (a_m, c_m), [2,3) (a2, c2):
    //   A = 1 - (1 - a1)(1 - a_m)(1 - a2) = 1 - (1/sqrt2)(1/(2 sqrt2))(1/2) = 0.875
    //   R = c1 + (1 - a1) c_m + (1 - a1)(1 - a_m) c2
    const double a1 = -std::expm1(0.5 * std::log1p(-0.5));
    const double c1 = 0.25 * a1 / 0.5;
    const double a2 = -std::expm1(0.5 * std::log1p(-0.75));
    const double c2 = 0.6 * a2 / 0.75;
    const double a_m = a1 + a2 - a1 * a2;
    const double u1 = -std::log1p(-a1), u2 = -std::log1p(-a2);
    const double c_m = a_m / (u1 + u2) * (c1 * u1 / a1 + c2 * u2 / a2);
    const double expected_r = c1 + (1 - a1) * c_m + (1 - a1) * (1 - a_m) * c2;
    EXPECT_NEAR(a2, 0.5, 1e-15);
    EXPECT_NEAR(c2, 0.4, 1e-15);
    EXPECT_NEAR(c_m, 0.7 * a_m, 1e-15);
    // The continuous view (SPEC.md section 3) agrees on alpha: V1 has u = ln2 over length 2
    // (density ln2/2), V2 has u = 2 ln2 over length 2 (density ln2), so the intervals have
    // [0,1) u = ln2/2, [1,2) u = ln2/2 + ln2, [2,3) u = ln2; in all 3 ln2: A = 1 - 1/8.
    EXPECT_NEAR(1 - std::exp(-(0.5 * k_ln2 + 1.5 * k_ln2 + k_ln2)), 0.875, 1e-15);

    const SampleValues v1 = {0.25, 0.5, 0.0, 2.0}, v2 = {0.6, 0.75, 1.0, 3.0};
    const DeepImage src = make_deep(k_razb, {{v1, v2}, {v2, v1}});
    const FlatImage out = flatten_ref(src);
    for (int x = 0; x < 2; ++x) {
        EXPECT_NEAR(at(out, "A", x), 0.875, k_tol) << "pixel " << x;
        EXPECT_NEAR(at(out, "R", x), expected_r, k_tol) << "pixel " << x;
        EXPECT_EQ(at(out, "Z", x), 0.0) << "pixel " << x;
    }
}

TEST(ReferenceFlatten, NestedVolumeAndPointAtItsBack)
{
    // V1 [0, 4): a = 0.75, R = 0.3; V2 [1, 2): a = 0.5, R = 0.2; point at Z=4 (V1's back):
    // a = 1, R = 0.9. The point touches V1's back, so it does not cut it (not strictly inside).
    // V1 pieces, x = 1/4 each: a1 = 1 - 0.25^0.25, c1 = 0.3 * a1 / 0.75 = 0.4 a1 for [0,1),
    //   [1,2) and the piece [2,4) has x = 1/2: a3 = 1 - 0.25^0.5 = 0.5, c3 = 0.4 * 0.5 = 0.2.
    // [1,2) merges V1's piece (a1, c1) with V2 (0.5, 0.2): a_m = a1 + 0.5 - 0.5 a1,
    //   c_m = a_m / (u1 + ln2) * (c1 u1 / a1 + 0.2 * 2 ln2), u1 = -log1p(-a1).
    // Composite [0,1), [1,2), [2,4), point at 4:
    //   T after each: t1 = 1 - a1, t2 = t1 (1 - a_m), t3 = t2 * 0.5
    //   R = c1 + t1 c_m + t2 * 0.2 + t3 * 0.9; A = 1 (the opaque point closes it).
    const double a1 = split_a(0.75, 0.25), c1 = 0.4 * a1;
    const double u1 = -std::log1p(-a1);
    const double a_m = a1 + 0.5 - 0.5 * a1;
    const double c_m = a_m / (u1 + k_ln2) * (c1 * u1 / a1 + 0.2 * 2 * k_ln2);
    const double t1 = 1 - a1, t2 = t1 * (1 - a_m), t3 = t2 * 0.5;
    const double expected_r = c1 + t1 * c_m + t2 * 0.2 + t3 * 0.9;
    const DeepImage src =
        make_deep(k_razb, {{{0.9, 1.0, 4.0, 4.0}, {0.2, 0.5, 1.0, 2.0}, {0.3, 0.75, 0.0, 4.0}}});
    const FlatImage out = flatten_ref(src);
    EXPECT_EQ(at(out, "A"), 1.0);
    EXPECT_NEAR(at(out, "R"), expected_r, k_tol);
}

TEST(ReferenceFlatten, OpaqueVolume)
{
    // pixel 0: opaque volume [0, 2) R = 0.7, point at Z=1 a = 0.5, R = 0.5. The split keeps
    //   a = 1 and c = 0.7 in both pieces; the front piece [0,1) closes the pixel: A = 1, R = 0.7.
    // pixel 1: opaque volume [0, 2) R = 0.7 coincides with [0, 2) a = 0.5, R = 0.4: merged
    //   a = 1 exactly and c = the opaque one's: A = 1, R = 0.7.
    // pixel 2: a point at Z=1 (a = 0.5, R = 0.2) in front of an opaque volume [1, 3) R = 0.7
    //   (the point touches its front): R = 0.2 + 0.5 * 0.7 = 0.55, A = 1.
    const DeepImage src = make_deep(k_razb, {{{0.7, 1.0, 0.0, 2.0}, {0.5, 0.5, 1.0, 1.0}},
                                             {{0.4, 0.5, 0.0, 2.0}, {0.7, 1.0, 0.0, 2.0}},
                                             {{0.7, 1.0, 1.0, 3.0}, {0.2, 0.5, 1.0, 1.0}}});
    const FlatImage out = flatten_ref(src);
    EXPECT_EQ(at(out, "A", 0), 1.0);
    EXPECT_NEAR(at(out, "R", 0), 0.7, k_tol);
    EXPECT_EQ(at(out, "A", 1), 1.0);
    EXPECT_NEAR(at(out, "R", 1), 0.7, k_tol);
    EXPECT_EQ(at(out, "A", 2), 1.0);
    EXPECT_NEAR(at(out, "R", 2), 0.55, k_tol);
    EXPECT_EQ(at(out, "Z", 2), 1.0);
}

TEST(ReferenceFlatten, ZBackBeforeZIsAPointSample)
{
    // (Z=2, ZBack=1) is a point at Z=2, so it coincides with the point (Z=2, ZBack=2) and they
    // merge: a1 = a2 = 0.5, c1 = 0.5, c2 = 0 -> A = 0.75, R = 0.375 (as in CoincidentPointsMerge).
    // Read as a volume [1, 2) it would come first instead: R = 0.5 + 0.5 * 0 = 0.5.
    const DeepImage src = make_deep(k_razb, {{{0.0, 0.5, 2.0, 2.0}, {0.5, 0.5, 2.0, 1.0}}});
    const FlatImage out = flatten_ref(src);
    EXPECT_NEAR(at(out, "A"), 0.75, k_tol);
    EXPECT_NEAR(at(out, "R"), 0.375, k_tol);
    EXPECT_EQ(at(out, "Z"), 2.0);
}

TEST(ReferenceFlatten, ZeroAlphaVolumeEmitsLinearly)
{
    // Volume [0, 4): a = 0, R = 0.8 (emissive); point at Z=1: a = 0.5, R = 0.1.
    // a <= FLT_MIN splits linearly: front [0,1) c = 0.8 * 1/4 = 0.2, back [1,4) c = 0.8 * 3/4 =
    // 0.6.
    //   R = 0.2 + 1 * 0.1 + (1 - 0.5) * 0.6 = 0.6;  A = 0.5.
    //   Z = 1: the volume has zero alpha, the point is the first with non-zero alpha.
    const DeepImage src = make_deep(k_razb, {{{0.8, 0.0, 0.0, 4.0}, {0.1, 0.5, 1.0, 1.0}}});
    const FlatImage out = flatten_ref(src);
    EXPECT_NEAR(at(out, "R"), 0.6, k_tol);
    EXPECT_NEAR(at(out, "A"), 0.5, k_tol);
    EXPECT_EQ(at(out, "Z"), 1.0);
}

TEST(ReferenceFlatten, ZeroAlphaVolumeMergesAdditively)
{
    // Two coincident zero-alpha volumes [0, 1) with R = 0.25 and 0.5: u1 = u2 = 0, v = 1,
    // w = 1 (u1 + u2 == 0): c = 0.25 + 0.5 = 0.75, a = 0. Then an opaque point at Z=1 with
    // R = 0.1: R = 0.75 + 1 * 0.1 = 0.85, A = 1.
    const DeepImage src =
        make_deep(k_razb, {{{0.25, 0.0, 0.0, 1.0}, {0.1, 1.0, 1.0, 1.0}, {0.5, 0.0, 0.0, 1.0}}});
    const FlatImage out = flatten_ref(src);
    EXPECT_NEAR(at(out, "R"), 0.85, k_tol);
    EXPECT_EQ(at(out, "A"), 1.0);
}

TEST(ReferenceFlatten, AllZeroAlphaPixelIsEmpty)
{
    // SPEC.md section 4: a pixel whose samples all have zero alpha flattens like an empty one,
    // even when they carry colour: R = 0, A = 0, Z = +inf. (The same zero-alpha samples next to
    // a visible one do add their colour: see ZeroAlphaVolumeMergesAdditively.)
    const DeepImage src = make_deep(k_razb, {{{0.25, 0.0, 0.0, 1.0}, {0.5, 0.0, 2.0, 2.0}}});
    const FlatImage out = flatten_ref(src);
    EXPECT_EQ(at(out, "R"), 0.0);
    EXPECT_EQ(at(out, "A"), 0.0);
    EXPECT_EQ(at(out, "Z"), k_inf);
}

TEST(ReferenceFlatten, PerChannelAlphaArAgAb)
{
    // front Z=1: AR = 0.5, AG = 0.25, AB = 1,   A = 0.5; R = 0.5, G = 0.25, B = 0.3
    // back  Z=2: AR = 0.5, AG = 0.5,  AB = 0.5, A = 0.5; R = 0.2, G = 0.4,  B = 0.9
    // R = 0.5 + 0.5 * 0.2 = 0.6;    AR = 0.5 + 0.5 * 0.5 = 0.75
    // G = 0.25 + 0.75 * 0.4 = 0.55; AG = 0.25 + 0.75 * 0.5 = 0.625
    // B = 0.3 + 0 * 0.9 = 0.3;      AB = 1
    // A = 0.75 (R, G, B do not use it)
    for (const char* style : {"exr", "renderman"}) {
        const bool exr = std::string(style) == "exr";
        const std::vector<ChannelSpec> specs = {
            {"R"}, {"G"}, {"B"}, {exr ? "AR" : "RA"}, {exr ? "AG" : "GA"}, {exr ? "AB" : "BA"},
            {"A"}, {"Z"}};
        const DeepImage src = make_deep(specs, {{{0.2, 0.4, 0.9, 0.5, 0.5, 0.5, 0.5, 2.0},
                                                 {0.5, 0.25, 0.3, 0.5, 0.25, 1.0, 0.5, 1.0}}});
        const FlatImage out = flatten_ref(src);
        EXPECT_NEAR(at(out, "R"), 0.6, k_tol) << style;
        EXPECT_NEAR(at(out, "G"), 0.55, k_tol) << style;
        EXPECT_NEAR(at(out, "B"), 0.3, k_tol) << style;
        EXPECT_NEAR(at(out, exr ? "AR" : "RA"), 0.75, k_tol) << style;
        EXPECT_NEAR(at(out, exr ? "AG" : "GA"), 0.625, k_tol) << style;
        EXPECT_EQ(at(out, exr ? "AB" : "BA"), 1.0) << style;
        EXPECT_NEAR(at(out, "A"), 0.75, k_tol) << style;
    }
}

TEST(ReferenceFlatten, PerChannelAlphaSplitsWithOwnAlpha)
{
    // Volume [0, 2): AR = 0.75, AG = 0, A = 0.5; R = 0.6, G = 0.4. Point at Z=1: AR = AG = A = 0.5,
    // R = G = 0. Cut at x = 1/2:
    //   R uses AR: a = 1 - 0.25^0.5 = 0.5 per piece, c = 0.6 * 0.5 / 0.75 = 0.4 per piece
    //     R = 0.4 + 0.5 * 0 + 0.5 * 0.5 * 0.4 = 0.5;  AR = 1 - 0.5^3 = 0.875
    //   G uses AG = 0: linear, c = 0.2 per piece, a = 0
    //     G = 0.2 + 1 * 0 + 0.5 * 0.2 = 0.3;  AG = 0.5
    //   (split with A = 0.5 instead, each piece would get c = 0.4 * (1 - 0.5^0.5) / 0.5 = 0.234,
    //    and G = 0.234 + 0.5 * 0.234 = 0.351)
    //   A: pieces 1 - 0.5^0.5 each: A = 1 - 0.5^0.5 * 0.5 * 0.5^0.5 = 0.75
    const std::vector<ChannelSpec> specs = {{"R"}, {"G"}, {"AR"}, {"AG"}, {"A"}, {"Z"}, {"ZBack"}};
    const DeepImage src = make_deep(
        specs, {{{0.6, 0.4, 0.75, 0.0, 0.5, 0.0, 2.0}, {0.0, 0.0, 0.5, 0.5, 0.5, 1.0, 1.0}}});
    const FlatImage out = flatten_ref(src);
    EXPECT_NEAR(at(out, "R"), 0.5, k_tol);
    EXPECT_NEAR(at(out, "AR"), 0.875, k_tol);
    EXPECT_NEAR(at(out, "G"), 0.3, k_tol);
    EXPECT_NEAR(at(out, "AG"), 0.5, k_tol);
    EXPECT_NEAR(at(out, "A"), 0.75, k_tol);
}

TEST(ReferenceFlatten, LayeredChannelsUseTheirLayersAlpha)
{
    // front Z=1: A = 0.5, R = 0.5; diffuse.A = 0.25, diffuse.R = 0.25; depth.Z = 1 (premult by A)
    // back  Z=2: A = 1,   R = 0.2; diffuse.A = 0.5,  diffuse.R = 0.4;  depth.Z = 4
    // R = 0.5 + 0.5 * 0.2 = 0.6; A = 0.5 + 0.5 * 1 = 1
    // diffuse.R = 0.25 + 0.75 * 0.4 = 0.55 (with A it would be 0.25 + 0.5 * 0.4 = 0.45)
    // diffuse.A = 0.25 + 0.75 * 0.5 = 0.625
    // depth.Z has no depth.A: it takes A. depth.Z = 1 + 0.5 * 4 = 3
    const std::vector<ChannelSpec> specs = {{"R"},         {"A"},       {"diffuse.R"},
                                            {"diffuse.A"}, {"depth.Z"}, {"Z"}};
    const DeepImage src =
        make_deep(specs, {{{0.5, 0.5, 0.25, 0.25, 1.0, 1.0}, {0.2, 1.0, 0.4, 0.5, 4.0, 2.0}}});
    const FlatImage out = flatten_ref(src);
    EXPECT_NEAR(at(out, "R"), 0.6, k_tol);
    EXPECT_EQ(at(out, "A"), 1.0);
    EXPECT_NEAR(at(out, "diffuse.R"), 0.55, k_tol);
    EXPECT_NEAR(at(out, "diffuse.A"), 0.625, k_tol);
    EXPECT_NEAR(at(out, "depth.Z"), 3.0, k_tol);
    EXPECT_EQ(at(out, "Z"), 1.0);
}

TEST(ReferenceFlatten, IdOfFirstSampleWithNonZeroAlpha)
{
    // pixel 0, stored unsorted: (Z=3, A=0.5, id 30), (Z=1, A=0, id 10), (Z=2, A=0.25, id 20).
    //   Sorted: 10 (zero alpha), 20, 30 -> id = 20, Z = 2; never a blend of ids.
    // pixel 1: all alphas 0 -> id 0, Z = +inf, A = 0.
    // pixel 2: per-channel alphas: (Z=1, AR=0, AG=0.1, id 5), (Z=2, AR=0.5, AG=0.5, id 6):
    //   the first sample counts (AG is non-zero): id 5, Z = 1.
    const std::vector<ChannelSpec> specs = {{"R"},  {"G"}, {"AR"},
                                            {"AG"}, {"Z"}, {"id", PixelType::Uint}};
    const DeepImage src =
        make_deep(specs, {{{0.1, 0.1, 0.5, 0.5, 3.0, 30.0},
                           {0.0, 0.0, 0.0, 0.0, 1.0, 10.0},
                           {0.1, 0.1, 0.25, 0.25, 2.0, 20.0}},
                          {{0.0, 0.0, 0.0, 0.0, 1.0, 11.0}, {0.0, 0.0, 0.0, 0.0, 2.0, 12.0}},
                          {{0.0, 0.05, 0.0, 0.1, 1.0, 5.0}, {0.2, 0.2, 0.5, 0.5, 2.0, 6.0}}});
    const FlatImage out = flatten_ref(src);
    EXPECT_EQ(at(out, "id", 0), 20.0);
    EXPECT_EQ(at(out, "Z", 0), 2.0);
    EXPECT_EQ(at(out, "id", 1), 0.0);
    EXPECT_EQ(at(out, "Z", 1), k_inf);
    EXPECT_EQ(at(out, "AR", 1), 0.0);
    EXPECT_EQ(at(out, "id", 2), 5.0);
    EXPECT_EQ(at(out, "Z", 2), 1.0);
}

TEST(ReferenceFlatten, ZIsFrontOfFirstVisibleSample)
{
    // pixel 0: volume [2, 5) a = 0.5, point at Z=3 a = 0.5, zero-alpha point at Z=1: Z = 2.
    // pixel 1: points at Z = 4 (a = 1) and Z = 0.5 (a = 0.1): Z = 0.5 (front, not opaque depth).
    const DeepImage src =
        make_deep(k_razb, {{{0.1, 0.5, 2.0, 5.0}, {0.1, 0.5, 3.0, 3.0}, {0.0, 0.0, 1.0, 1.0}},
                           {{0.5, 1.0, 4.0, 4.0}, {0.05, 0.1, 0.5, 0.5}}});
    const FlatImage out = flatten_ref(src);
    EXPECT_EQ(at(out, "Z", 0), 2.0);
    EXPECT_EQ(at(out, "Z", 1), 0.5);
}

TEST(ReferenceFlatten, WritesOnlyTheSourcePixels)
{
    // src covers x = 1..2; dst covers x = 0..3 and is pre-filled with 42: x = 0 and 3 keep it.
    const DeepImage src = make_deep(k_raz, {{{0.5, 0.5, 1.0}}, {}}, 1);
    FlatImage dst = make_flat_image(Box2i{0, 0, 3, 0}, Box2i{0, 0, 3, 0}, src.channels());
    for (int c = 0; c < dst.channel_count(); ++c)
        std::fill(dst.floats(c), dst.floats(c) + dst.pixel_count(), 42.0f);
    flatten_reference(dst, src);
    for (const char* ch : {"R", "A", "Z"}) {
        EXPECT_EQ(at(dst, ch, 0), 42.0) << ch;
        EXPECT_EQ(at(dst, ch, 3), 42.0) << ch;
    }
    EXPECT_NEAR(at(dst, "R", 1), 0.5, k_tol);
    EXPECT_EQ(at(dst, "Z", 1), 1.0);
    EXPECT_EQ(at(dst, "R", 2), 0.0);
    EXPECT_EQ(at(dst, "Z", 2), k_inf);
}

TEST(ReferenceFlatten, MissingAlphaThrows)
{
    const DeepImage src = make_deep({{"R"}, {"G"}, {"Z"}}, {{{0.5, 0.5, 1.0}}});
    FlatImage dst = make_flat_image(src);
    try {
        flatten_reference(dst, src);
        FAIL() << "expected Error(MissingChannel)";
    } catch (const Error& e) {
        EXPECT_EQ(e.code(), ErrorCode::MissingChannel);
        EXPECT_NE(std::string(e.what()).find("\"R\""), std::string::npos) << e.what();
    }
}

TEST(ReferenceFlatten, RandomPointsMatchPlainSortThenOver)
{
    // 2000 pixels of point samples at distinct depths (no volumes, no coincidences): the tidy
    // form is just the sorted form, so the reference must equal a plain sort-then-over loop.
    std::mt19937 rng(20100621);
    std::uniform_real_distribution<double> unit(0.0, 1.0);
    std::uniform_int_distribution<int> count(0, 12);
    const int n_pixels = 2000;
    std::vector<PixelSamples> pixels(n_pixels);
    for (PixelSamples& pixel : pixels) {
        const int n = count(rng);
        std::vector<int> depth_slots(64);
        std::iota(depth_slots.begin(), depth_slots.end(), 0);
        std::shuffle(depth_slots.begin(), depth_slots.end(), rng);
        for (int s = 0; s < n; ++s) {
            const double roll = unit(rng);
            const double a = roll < 0.1 ? 0.0 : roll < 0.2 ? 1.0 : unit(rng);
            const double z = 0.25 * depth_slots[s] + 0.1; // distinct, also as float
            pixel.push_back({a * unit(rng), a * unit(rng), a, z});
        }
    }
    const DeepImage src = make_deep({{"R"}, {"G"}, {"A"}, {"Z"}}, pixels);
    const FlatImage out = flatten_ref(src);

    int failures = 0;
    for (int p = 0; p < n_pixels && failures < 10; ++p) {
        // The plain loop, on the float values stored in the image.
        std::vector<uint64_t> order;
        for (uint64_t i = src.offsets()[p]; i < src.offsets()[p + 1]; ++i)
            order.push_back(i);
        const float* z = src.floats(3);
        std::sort(order.begin(), order.end(), [&](uint64_t i, uint64_t j) { return z[i] < z[j]; });
        double acc_a = 0.0, acc_r = 0.0, acc_g = 0.0, front = k_inf;
        for (uint64_t i : order) {
            const double a = src.floats(2)[i];
            if (front == k_inf && a != 0.0)
                front = z[i];
            if (acc_a >= 1.0)
                break;
            acc_r += (1.0 - acc_a) * src.floats(0)[i];
            acc_g += (1.0 - acc_a) * src.floats(1)[i];
            acc_a += (1.0 - acc_a) * a;
        }
        const bool ok = std::fabs(at(out, "R", p) - acc_r) <= k_tol &&
                        std::fabs(at(out, "G", p) - acc_g) <= k_tol &&
                        std::fabs(at(out, "A", p) - acc_a) <= k_tol && at(out, "Z", p) == front;
        if (!ok) {
            ++failures;
            ADD_FAILURE() << "pixel " << p << ": ref R " << at(out, "R", p) << " G "
                          << at(out, "G", p) << " A " << at(out, "A", p) << " Z " << at(out, "Z", p)
                          << "; plain R " << acc_r << " G " << acc_g << " A " << acc_a << " Z "
                          << front;
        }
    }
}
