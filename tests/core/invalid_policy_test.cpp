// The invalid-input policy (validate.h's table): every case of SPEC.md section 7 under error,
// clamp and drop, with the messages naming file, part, pixel, sample and channel.
#include "test_support.h"

#include <fpc/error.h>
#include <fpc/exr_reader.h>
#include <fpc/exr_writer.h>
#include <fpc/flat_image.h>
#include <fpc/flatten_file.h>
#include <fpc/validate.h>

#include <gtest/gtest.h>

#include <cfloat>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <string>
#include <vector>

using namespace fpc;
using fpc_test::make_deep;

namespace {

const float k_nan = std::numeric_limits<float>::quiet_NaN();
const float k_inf = std::numeric_limits<float>::infinity();

const std::vector<ChannelSpec> k_specs = {{"R", PixelType::Float},
                                          {"A", PixelType::Float},
                                          {"Z", PixelType::Float},
                                          {"ZBack", PixelType::Float},
                                          {"id", PixelType::Uint}};

/// Pixel 0 holds one valid sample; pixel 1 a valid sample, then one whose channel `channel`
/// is `bad` (sample 1, at (1, 0)), then a valid one.
DeepImage with_bad_value(int channel, float bad)
{
    DeepImage image =
        make_deep(k_specs, {{{0.1, 0.5, 1, 2, 7}},
                            {{0.1, 0.5, 1, 1, 1}, {0.2, 0.5, 2, 3, 2}, {0.3, 0.5, 4, 4, 3}}});
    image.floats(channel)[2] = bad;
    return image;
}

struct Case {
    const char* name;
    int channel;
    float bad;
    const char* message; ///< the end of the error policy's message
    float clamped;       ///< the value under clamp (NaN: the sample is dropped)
};

const std::vector<Case> k_cases = {
    {"NaN alpha", 1, k_nan, "channel \"A\": value is NaN", 0.0f},
    {"negative alpha", 1, -0.5f, "channel \"A\": alpha -0.5 is outside [0, 1]", 0.0f},
    {"-inf alpha", 1, -k_inf, "channel \"A\": value -inf is infinite", 0.0f},
    {"alpha above 1", 1, 1.5f, "channel \"A\": alpha 1.5 is outside [0, 1]", 1.0f},
    {"+inf alpha", 1, k_inf, "channel \"A\": value inf is infinite", 1.0f},
    {"NaN colour", 0, k_nan, "channel \"R\": value is NaN", 0.0f},
    {"+inf colour", 0, k_inf, "channel \"R\": value inf is infinite", FLT_MAX},
    {"-inf colour", 0, -k_inf, "channel \"R\": value -inf is infinite", -FLT_MAX},
    {"negative Z", 2, -1.0f, "channel \"Z\": depth -1 is negative", 0.0f},
    {"-inf Z", 2, -k_inf, "channel \"Z\": value -inf is infinite", 0.0f},
    {"+inf Z", 2, k_inf, "channel \"Z\": value inf is infinite", FLT_MAX},
    {"NaN Z", 2, k_nan, "channel \"Z\": value is NaN", k_nan},
    {"negative ZBack", 3, -2.0f, "channel \"ZBack\": back depth -2 is negative", 0.0f},
    {"+inf ZBack", 3, k_inf, "channel \"ZBack\": value inf is infinite", FLT_MAX},
    {"NaN ZBack", 3, k_nan, "channel \"ZBack\": value is NaN", k_nan},
};

const std::string k_source = "\"in.exr\" part 0";

} // namespace

TEST(InvalidPolicy, Parses)
{
    EXPECT_EQ(parse_invalid_policy("error"), InvalidPolicy::Error);
    EXPECT_EQ(parse_invalid_policy("clamp"), InvalidPolicy::Clamp);
    EXPECT_EQ(parse_invalid_policy("drop"), InvalidPolicy::Drop);
    try {
        parse_invalid_policy("fix");
        FAIL() << "expected an error";
    } catch (const Error& e) {
        EXPECT_EQ(e.code(), ErrorCode::InvalidArgument);
        EXPECT_EQ(std::string(e.what()),
                  "unknown invalid-input policy \"fix\" (expected error, clamp or drop)");
    }
}

TEST(InvalidPolicy, ErrorNamesFilePartPixelSampleAndChannel)
{
    for (const Case& c : k_cases) {
        DeepImage image = with_bad_value(c.channel, c.bad);
        try {
            apply_invalid_policy(image, InvalidPolicy::Error, k_source);
            ADD_FAILURE() << c.name << ": expected an error";
        } catch (const Error& e) {
            EXPECT_EQ(e.code(), ErrorCode::InvalidInput) << c.name;
            EXPECT_EQ(std::string(e.what()), k_source + ": pixel (1, 0) sample 1 " + c.message)
                << c.name;
        }
        EXPECT_EQ(image.sample_count(), 4u) << c.name; // unchanged
    }
}

TEST(InvalidPolicy, ClampRepairsTheValue)
{
    for (const Case& c : k_cases) {
        DeepImage image = with_bad_value(c.channel, c.bad);
        const InvalidReport report = apply_invalid_policy(image, InvalidPolicy::Clamp, k_source);
        if (std::isnan(c.clamped)) {
            // A NaN depth has no nearest valid depth: the sample goes.
            EXPECT_EQ(report.samples_dropped, 1u) << c.name;
            ASSERT_EQ(image.samples_in_pixel(1), 2u) << c.name;
            EXPECT_EQ(image.uints(4)[2], 3u) << c.name; // the third sample moved up
            continue;
        }
        EXPECT_EQ(report.values_clamped, 1u) << c.name;
        EXPECT_EQ(report.samples_dropped, 0u) << c.name;
        ASSERT_EQ(image.sample_count(), 4u) << c.name;
        EXPECT_EQ(image.floats(c.channel)[2], c.clamped) << c.name;
        EXPECT_NO_THROW(validate_samples(image)) << c.name;
    }
}

TEST(InvalidPolicy, DropRemovesTheWholeSample)
{
    for (const Case& c : k_cases) {
        DeepImage image = with_bad_value(c.channel, c.bad);
        image.set_state(DeepState::Sorted);
        const InvalidReport report = apply_invalid_policy(image, InvalidPolicy::Drop, k_source);
        EXPECT_EQ(report.samples_dropped, 1u) << c.name;
        EXPECT_EQ(report.values_clamped, 0u) << c.name;
        ASSERT_EQ(image.samples_in_pixel(0), 1u) << c.name;
        ASSERT_EQ(image.samples_in_pixel(1), 2u) << c.name;
        EXPECT_EQ(image.uints(4)[0], 7u) << c.name;
        EXPECT_EQ(image.uints(4)[1], 1u) << c.name;
        EXPECT_EQ(image.uints(4)[2], 3u) << c.name;
        EXPECT_EQ(image.floats(2)[2], 4.0f) << c.name;
        EXPECT_EQ(image.state(), DeepState::Sorted) << c.name;
        EXPECT_NO_THROW(validate_samples(image)) << c.name;
    }
}

TEST(InvalidPolicy, ValidImagesAndLegalOddValuesAreLeftAlone)
{
    // ZBack below Z is a point sample; colour above alpha is emission: both valid.
    DeepImage image = make_deep(k_specs, {{{2.0, 0.5, 3, 1, 1}, {0.0, 0.0, 0, 0, 2}}});
    for (InvalidPolicy p : {InvalidPolicy::Error, InvalidPolicy::Clamp, InvalidPolicy::Drop}) {
        const InvalidReport report = apply_invalid_policy(image, p, k_source);
        EXPECT_EQ(report.values_clamped + report.samples_dropped, 0u) << to_string(p);
        EXPECT_EQ(image.sample_count(), 2u);
    }
}

namespace {

/// The code of the Error that flatten_exr_file throws for `path` under `policy`.
ErrorCode flatten_error(const std::string& path, InvalidPolicy policy, std::string* message)
{
    FlattenFileOptions o;
    o.invalid = policy;
    try {
        flatten_exr_file(path, o, Exec{Backend::Cpu, 1});
    } catch (const Error& e) {
        *message = e.what();
        return e.code();
    }
    ADD_FAILURE() << path << ": expected an error under " << to_string(policy);
    return ErrorCode::Io;
}

} // namespace

TEST(InvalidPolicy, FilesUnderEachPolicy)
{
    const std::string dir = fpc_test::scratch_dir("invalid_policy");
    // Invalid values: rejected with file, part, pixel, sample and channel, or repaired.
    write_deep_exr(dir + "/bad.exr", with_bad_value(1, 1.5f));
    std::string message;
    EXPECT_EQ(flatten_error(dir + "/bad.exr", InvalidPolicy::Error, &message),
              ErrorCode::InvalidInput);
    EXPECT_EQ(message, "\"" + dir +
                           "/bad.exr\" part 0: pixel (1, 0) sample 1 channel \"A\": "
                           "alpha 1.5 is outside [0, 1]");
    FlattenFileOptions o;
    o.invalid = InvalidPolicy::Clamp;
    EXPECT_EQ(flatten_exr_file(dir + "/bad.exr", o).invalid.values_clamped, 1u);
    o.invalid = InvalidPolicy::Drop;
    EXPECT_EQ(flatten_exr_file(dir + "/bad.exr", o).invalid.samples_dropped, 1u);

    // The rows no policy repairs: no alpha, a flat image, a truncated file.
    write_deep_exr(dir + "/no_alpha.exr",
                   make_deep({{"R", PixelType::Float}, {"Z", PixelType::Float}}, {{{0.5, 1}}}));
    FlatImage flat(Box2i{0, 0, 1, 0}, Box2i{0, 0, 1, 0},
                   make_channel_table({{"A", PixelType::Float}}));
    write_flat_exr(dir + "/flat.exr", flat);
    write_deep_exr(dir + "/whole.exr", with_bad_value(0, 0.5f));
    const auto size = std::filesystem::file_size(dir + "/whole.exr");
    std::filesystem::copy_file(dir + "/whole.exr", dir + "/truncated.exr");
    std::filesystem::resize_file(dir + "/truncated.exr", size - 40);
    for (InvalidPolicy p : {InvalidPolicy::Error, InvalidPolicy::Clamp, InvalidPolicy::Drop}) {
        EXPECT_EQ(flatten_error(dir + "/no_alpha.exr", p, &message), ErrorCode::MissingChannel)
            << message;
        EXPECT_EQ(flatten_error(dir + "/flat.exr", p, &message), ErrorCode::NotDeep) << message;
        const ErrorCode truncated = flatten_error(dir + "/truncated.exr", p, &message);
        EXPECT_TRUE(truncated == ErrorCode::Corrupt || truncated == ErrorCode::Io) << message;
        EXPECT_NE(message.find("truncated.exr"), std::string::npos) << message;
    }
}

TEST(InvalidPolicy, SampleCountsThatDoNotFitMemory)
{
    DeepImage image(Box2i{0, 0, 1, 0}, Box2i{0, 0, 1, 0}, make_channel_table(k_specs));
    const uint32_t counts[2] = {0xffffffffu, 0xffffffffu};
    try {
        image.set_sample_counts(counts);
        FAIL() << "expected an error";
    } catch (const Error& e) {
        EXPECT_EQ(e.code(), ErrorCode::OutOfMemory);
    }
}
