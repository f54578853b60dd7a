// validate_samples: every invalid value of SPEC.md section 7 is found, with the exact message,
// and the first one in row-major order wins whatever the thread timing.
#include <fpc/error.h>
#include <fpc/validate.h>

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <string>
#include <vector>

namespace {

using fpc::DeepImage;
using fpc::PixelType;

constexpr float k_nan = std::numeric_limits<float>::quiet_NaN();
constexpr float k_inf = std::numeric_limits<float>::infinity();

/// A valid image at (10, 20) of `width` x `height` pixels with `per_pixel` samples each and
/// channels R, G, B, A, Z, ZBack (float) and id (uint).
DeepImage make_image(int width, int height, uint32_t per_pixel)
{
    const fpc::Box2i window{10, 20, 10 + width - 1, 20 + height - 1};
    DeepImage image(window, window,
                    fpc::make_channel_table({{"R", PixelType::Half},
                                             {"G", PixelType::Half},
                                             {"B", PixelType::Half},
                                             {"A", PixelType::Half},
                                             {"Z", PixelType::Float},
                                             {"ZBack", PixelType::Float},
                                             {"id", PixelType::Uint}}));
    const std::vector<uint32_t> counts(size_t(image.pixel_count()), per_pixel);
    image.set_sample_counts(counts.data());
    for (uint64_t s = 0; s < image.sample_count(); ++s) {
        const float a = float(s % 7) / 6.0f;
        image.floats(0)[s] = 0.5f * a;
        image.floats(1)[s] = 0.25f * a;
        image.floats(2)[s] = 2.0f * a; // emissive colour above alpha is legal
        image.floats(3)[s] = a;
        image.floats(4)[s] = 1.0f + float(s % per_pixel);
        image.floats(5)[s] = 1.5f + float(s % per_pixel);
        image.uints(6)[s] = 0xffffffffu;
    }
    return image;
}

/// Index of sample `i` of pixel (x, y) in every channel array.
uint64_t sample_at(const DeepImage& image, int x, int y, uint32_t i)
{
    return image.offsets()[image.pixel_index(x, y)] + i;
}

/// The message validate_samples throws, or "" when it accepts the image.
std::string rejection(const DeepImage& image)
{
    try {
        fpc::validate_samples(image);
    } catch (const fpc::Error& e) {
        EXPECT_EQ(e.code(), fpc::ErrorCode::InvalidInput);
        return e.what();
    }
    return "";
}

int channel(const DeepImage& image, const char* name)
{
    return image.find_channel(name);
}

TEST(Validate, AcceptsValidImage)
{
    EXPECT_EQ(rejection(make_image(5, 4, 3)), "");
}

TEST(Validate, AcceptsEmptyImage)
{
    EXPECT_EQ(rejection(make_image(5, 4, 0)), "");
    EXPECT_EQ(rejection(DeepImage()), "");
}

TEST(Validate, AcceptsBoundaryValues)
{
    DeepImage image = make_image(2, 2, 2);
    image.floats(channel(image, "A"))[0] = 0.0f;
    image.floats(channel(image, "A"))[1] = 1.0f;
    image.floats(channel(image, "Z"))[0] = 0.0f;
    image.floats(channel(image, "Z"))[1] = -0.0f;
    image.floats(channel(image, "R"))[0] = -3.0f; // negative colour is legal data
    image.floats(channel(image, "G"))[0] = std::numeric_limits<float>::max();
    EXPECT_EQ(rejection(image), "");
}

TEST(Validate, AcceptsZBackInFrontOfZ)
{
    DeepImage image = make_image(3, 3, 2);
    const uint64_t s = sample_at(image, 11, 21, 1);
    image.floats(channel(image, "Z"))[s] = 5.0f;
    image.floats(channel(image, "ZBack"))[s] = 2.0f; // a point sample at Z = 5
    EXPECT_EQ(rejection(image), "");
}

TEST(Validate, RejectsAlphaAboveOne)
{
    DeepImage image = make_image(20, 50, 4);
    image.floats(channel(image, "A"))[sample_at(image, 12, 40, 3)] = 1.5f;
    EXPECT_EQ(rejection(image),
              "pixel (12, 40) sample 3 channel \"A\": alpha 1.5 is outside [0, 1]");
}

TEST(Validate, RejectsNegativeAlpha)
{
    DeepImage image = make_image(4, 4, 2);
    image.floats(channel(image, "A"))[sample_at(image, 13, 22, 0)] = -0.25f;
    EXPECT_EQ(rejection(image),
              "pixel (13, 22) sample 0 channel \"A\": alpha -0.25 is outside [0, 1]");
}

TEST(Validate, RejectsNanAlpha)
{
    DeepImage image = make_image(4, 4, 2);
    image.floats(channel(image, "A"))[sample_at(image, 10, 23, 1)] = k_nan;
    EXPECT_EQ(rejection(image), "pixel (10, 23) sample 1 channel \"A\": value is NaN");
}

TEST(Validate, RejectsNanColour)
{
    DeepImage image = make_image(4, 4, 2);
    image.floats(channel(image, "G"))[sample_at(image, 11, 20, 1)] = k_nan;
    EXPECT_EQ(rejection(image), "pixel (11, 20) sample 1 channel \"G\": value is NaN");
}

TEST(Validate, RejectsInfiniteColour)
{
    DeepImage image = make_image(4, 4, 2);
    image.floats(channel(image, "B"))[sample_at(image, 12, 21, 0)] = k_inf;
    EXPECT_EQ(rejection(image), "pixel (12, 21) sample 0 channel \"B\": value inf is infinite");
    image.floats(channel(image, "B"))[sample_at(image, 12, 21, 0)] = -k_inf;
    EXPECT_EQ(rejection(image), "pixel (12, 21) sample 0 channel \"B\": value -inf is infinite");
}

TEST(Validate, RejectsNegativeZ)
{
    DeepImage image = make_image(4, 4, 2);
    image.floats(channel(image, "Z"))[sample_at(image, 13, 23, 1)] = -2.0f;
    EXPECT_EQ(rejection(image), "pixel (13, 23) sample 1 channel \"Z\": depth -2 is negative");
}

TEST(Validate, RejectsNegativeZBack)
{
    DeepImage image = make_image(4, 4, 2);
    image.floats(channel(image, "ZBack"))[sample_at(image, 10, 21, 0)] = -0.5f;
    EXPECT_EQ(rejection(image),
              "pixel (10, 21) sample 0 channel \"ZBack\": back depth -0.5 is negative");
}

TEST(Validate, RejectsInfiniteAndNanDepth)
{
    DeepImage image = make_image(4, 4, 2);
    image.floats(channel(image, "Z"))[sample_at(image, 11, 22, 0)] = k_inf;
    EXPECT_EQ(rejection(image), "pixel (11, 22) sample 0 channel \"Z\": value inf is infinite");
    image.floats(channel(image, "Z"))[sample_at(image, 11, 22, 0)] = k_nan;
    EXPECT_EQ(rejection(image), "pixel (11, 22) sample 0 channel \"Z\": value is NaN");
}

TEST(Validate, IgnoresUintChannels)
{
    DeepImage image = make_image(4, 4, 2);
    image.uints(channel(image, "id"))[3] = 0x7fc00000u; // NaN's bit pattern is a legal id
    EXPECT_EQ(rejection(image), "");
}

TEST(Validate, LayeredZIsCheckedAsData)
{
    const fpc::Box2i window{0, 0, 1, 0};
    DeepImage image(
        window, window,
        fpc::make_channel_table(
            {{"A", PixelType::Float}, {"Z", PixelType::Float}, {"P.Z", PixelType::Float}}));
    const uint32_t counts[] = {1, 1};
    image.set_sample_counts(counts);
    image.floats(2)[1] = -4.0f; // P.Z is auxiliary data, not depth: negative is legal
    EXPECT_EQ(rejection(image), "");
    image.floats(2)[1] = k_inf;
    EXPECT_EQ(rejection(image), "pixel (1, 0) sample 0 channel \"P.Z\": value inf is infinite");
}

TEST(Validate, ReportsFirstChannelOfFirstSample)
{
    DeepImage image = make_image(4, 4, 3);
    const uint64_t s = sample_at(image, 12, 22, 2);
    image.floats(channel(image, "Z"))[s] = -1.0f;
    image.floats(channel(image, "A"))[s] = 2.0f;
    image.floats(channel(image, "R"))[s + 1] = k_nan; // later sample, earlier channel
    EXPECT_EQ(rejection(image), "pixel (12, 22) sample 2 channel \"A\": alpha 2 is outside [0, 1]");
}

TEST(Validate, SkipsEmptyPixelsWhenLocating)
{
    DeepImage image = make_image(6, 2, 0);
    std::vector<uint32_t> counts(12, 0);
    counts[9] = 2; // pixel (13, 21) is the only non-empty one
    image.set_sample_counts(counts.data());
    image.floats(channel(image, "A"))[1] = 1.25f;
    EXPECT_EQ(rejection(image),
              "pixel (13, 21) sample 1 channel \"A\": alpha 1.25 is outside [0, 1]");
}

TEST(Validate, FirstInvalidValueInRowMajorOrderIsDeterministic)
{
    // Many blocks of work (about 4M samples); invalid values are planted late to early so
    // that threads finding a later one first must not win.
    DeepImage image = make_image(1000, 400, 10);
    const int a = channel(image, "A");
    const int z = channel(image, "Z");
    image.floats(a)[sample_at(image, 900, 410, 5)] = 3.0f;
    image.floats(z)[sample_at(image, 500, 300, 1)] = -1.0f;
    image.floats(channel(image, "R"))[sample_at(image, 20, 150, 9)] = k_nan;
    image.floats(a)[sample_at(image, 700, 149, 4)] = k_nan;
    for (int run = 0; run < 20; ++run)
        ASSERT_EQ(rejection(image), "pixel (700, 149) sample 4 channel \"A\": value is NaN");
}

TEST(Validate, FindsInvalidValueInLastSample)
{
    DeepImage image = make_image(300, 300, 3);
    image.floats(channel(image, "G"))[image.sample_count() - 1] = -k_inf;
    EXPECT_EQ(rejection(image), "pixel (309, 319) sample 2 channel \"G\": value -inf is infinite");
}

} // namespace
