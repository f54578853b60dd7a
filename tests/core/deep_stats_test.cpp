// DeepStats: counts, histogram and order facts on hand-built pixels, band accumulation, and the
// facts of the real files (tests/data/deep/deepstats.json, computed by an independent script).
#include "test_support.h"

#include <fpc/deep_stats.h>
#include <fpc/exr_reader.h>

#include <gtest/gtest.h>

#include <algorithm>
#include <cctype>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

namespace {

using fpc::DeepImage;
using fpc::DeepStats;
using fpc::PixelType;

/// One sample's depth: ZBack < 0 means "no ZBack value" for images without that channel.
struct Depth {
    float z;
    float zback;
};
using Pixel = std::vector<Depth>;

/// A one-row image at (xmin, y) with channels A, Z and (when `zback`) ZBack.
DeepImage make_row(int xmin, int y, const std::vector<Pixel>& pixels, bool zback = true)
{
    const fpc::Box2i window{xmin, y, xmin + int(pixels.size()) - 1, y};
    std::vector<fpc::ChannelSpec> specs = {{"A", PixelType::Half}, {"Z", PixelType::Float}};
    if (zback)
        specs.push_back({"ZBack", PixelType::Float});
    DeepImage image(window, window, fpc::make_channel_table(specs));
    std::vector<uint32_t> counts;
    for (const Pixel& p : pixels)
        counts.push_back(uint32_t(p.size()));
    image.set_sample_counts(counts.data());
    uint64_t s = 0;
    for (const Pixel& p : pixels) {
        for (const Depth& d : p) {
            image.floats(0)[s] = 0.5f;
            image.floats(1)[s] = d.z;
            if (zback)
                image.floats(2)[s] = d.zback;
            ++s;
        }
    }
    return image;
}

DeepStats stats_of(const DeepImage& image)
{
    DeepStats stats;
    stats.add(image);
    return stats;
}

/// A pixel of `n` sorted point samples.
Pixel points(int n)
{
    Pixel p;
    for (int i = 0; i < n; ++i)
        p.push_back({float(i + 1), float(i + 1)});
    return p;
}

TEST(DeepStats, CountsMeanMaxAndEmptyPixels)
{
    const DeepStats s =
        stats_of(make_row(5, 7, {{}, points(3), {}, points(5), points(5), points(1)}));
    EXPECT_EQ(s.pixels, 6);
    EXPECT_EQ(s.empty_pixels, 2);
    EXPECT_EQ(s.total_samples, 14u);
    EXPECT_DOUBLE_EQ(s.mean_samples(), 14.0 / 6.0);
    EXPECT_EQ(s.max_samples, 5u);
    EXPECT_EQ(s.max_x, 8); // the first of the two deepest pixels
    EXPECT_EQ(s.max_y, 7);
    EXPECT_TRUE(s.has_z);
}

TEST(DeepStats, PowerOfTwoHistogram)
{
    std::vector<Pixel> pixels = {{},        {},        points(1), points(2),  points(3),
                                 points(4), points(7), points(8), points(300)};
    const DeepStats s = stats_of(make_row(0, 0, pixels));
    const std::vector<int64_t> expected = {2, 1, 2, 2, 1, 0, 0, 0, 0, 1}; // 300 is in [256, 511]
    EXPECT_EQ(s.histogram, expected);
}

TEST(DeepStats, EmptyImage)
{
    const DeepStats s = stats_of(make_row(0, 0, {{}, {}}));
    EXPECT_EQ(s.total_samples, 0u);
    EXPECT_EQ(s.max_samples, 0u);
    EXPECT_EQ(s.max_x, 0);
    EXPECT_EQ(s.histogram, std::vector<int64_t>{2});
    EXPECT_EQ(DeepStats().mean_samples(), 0.0);
}

TEST(DeepStats, UnsortedPixels)
{
    const DeepStats s = stats_of(make_row(0, 0,
                                          {
                                              {{3, 3}, {1, 1}, {2, 2}}, // Z out of order
                                              {{1, 1}, {2, 2}, {3, 3}}, // sorted
                                              {{2, 3}, {2, 2.5f}},      // same Z, ZBack descending
                                              {{2, 1}, {2, 2.5f}},      // ZBack < Z counts as Z
                                              {{2, 3}, {2, 1}},         // (2, 3) then (2, 2)
                                          }));
    EXPECT_EQ(s.unsorted_pixels, 3);
}

TEST(DeepStats, VolumeSamples)
{
    const DeepStats s = stats_of(make_row(0, 0, {{{1, 2}, {2, 2}, {3, 1}}, {{4, 4.5f}}, {}}));
    EXPECT_EQ(s.volume_samples, 2u);
    const DeepStats no_zback = stats_of(make_row(0, 0, {{{1, 0}, {2, 0}}}, false));
    EXPECT_EQ(no_zback.volume_samples, 0u);
}

TEST(DeepStats, OverlappingPixels)
{
    const std::vector<std::pair<Pixel, bool>> cases = {
        {{{1, 3}, {2, 2}}, true},          // point inside a volume
        {{{1, 3}, {2, 4}}, true},          // volume starting inside a volume
        {{{2, 4}, {1, 3}}, true},          // the same, stored unsorted
        {{{1, 3}, {1, 2}}, true},          // volumes sharing Z, different ZBack
        {{{1, 3}, {1, 1}}, false},         // point touching the front of a volume
        {{{1, 3}, {3, 3}}, false},         // point touching the back
        {{{1, 2}, {2, 3}}, false},         // volumes end to end
        {{{1, 2}, {1.5f, 1}}, true},       // ZBack < Z: a point at 1.5, inside [1, 2)
        {{{1, 5}, {2, 3}, {4, 4}}, true},  // nested: inside the first volume
        {{{1, 2}, {3, 4}, {5, 5}}, false}, // disjoint
        {{{1, 2}, {1, 2}}, false},         // coincident, not overlapping
    };
    for (const auto& [pixel, overlapping] : cases) {
        const DeepStats s = stats_of(make_row(0, 0, {pixel}));
        std::ostringstream what;
        for (const Depth& d : pixel)
            what << "(" << d.z << ", " << d.zback << ") ";
        EXPECT_EQ(s.overlapping_pixels, overlapping ? 1 : 0) << what.str();
    }
}

TEST(DeepStats, CoincidentPixels)
{
    const DeepStats s = stats_of(make_row(0, 0,
                                          {
                                              {{5, 5}, {5, 5}},         // two points
                                              {{1, 2}, {3, 3}, {1, 2}}, // two volumes, unsorted
                                              {{5, 4}, {5, 5}},         // ZBack < Z: both at 5
                                              {{1, 2}, {1, 3}},         // same Z only
                                          }));
    EXPECT_EQ(s.coincident_pixels, 3);
    const DeepStats no_zback =
        stats_of(make_row(0, 0, {{{5, 0}, {5, 0}}, {{5, 0}, {6, 0}}}, false));
    EXPECT_EQ(no_zback.coincident_pixels, 1);
    EXPECT_EQ(no_zback.overlapping_pixels, 0);
}

TEST(DeepStats, WithoutZ)
{
    const fpc::Box2i window{0, 0, 1, 0};
    DeepImage image(window, window, fpc::make_channel_table({{"A", PixelType::Float}}));
    const uint32_t counts[] = {2, 0};
    image.set_sample_counts(counts);
    const DeepStats s = stats_of(image);
    EXPECT_FALSE(s.has_z);
    EXPECT_EQ(s.total_samples, 2u);
    EXPECT_EQ(s.unsorted_pixels, 0);
    std::ostringstream os;
    os << s;
    EXPECT_NE(os.str().find("no Z channel"), std::string::npos) << os.str();
}

TEST(DeepStats, BandsAddUpInAnyOrder)
{
    const DeepImage top = make_row(0, 0, {points(2), points(4), {{2, 1}, {1, 1}}});
    const DeepImage bottom = make_row(0, 1, {points(4), {}, {{1, 3}, {2, 2}}});
    DeepStats forward;
    forward.add(top);
    forward.add(bottom);
    DeepStats backward;
    backward.add(bottom);
    backward.add(top);
    for (const DeepStats* s : {&forward, &backward}) {
        EXPECT_EQ(s->pixels, 6);
        EXPECT_EQ(s->empty_pixels, 1);
        EXPECT_EQ(s->total_samples, 14u);
        EXPECT_EQ(s->max_samples, 4u);
        EXPECT_EQ(s->max_x, 1);
        EXPECT_EQ(s->max_y, 0);
        EXPECT_EQ(s->histogram, (std::vector<int64_t>{1, 0, 3, 2}));
        EXPECT_EQ(s->unsorted_pixels, 1);
        EXPECT_EQ(s->overlapping_pixels, 1);
        EXPECT_EQ(s->volume_samples, 1u);
    }
}

TEST(DeepStats, PrintsEveryFact)
{
    const DeepStats s = stats_of(make_row(3, 4, {{{2, 2}, {1, 3}}, {{1, 2}, {1, 2}}, {}}));
    std::ostringstream os;
    os << s;
    const std::string text = os.str();
    for (const char* fact : {"pixels:", "samples:", "mean samples:", "max samples:",
                             "2 at pixel (3, 4)", "empty pixels:", "sorted:", "no, 1 unsorted",
                             "volume samples:", "yes, 3", "overlaps:", "coincident", "histogram"})
        EXPECT_NE(text.find(fact), std::string::npos) << "missing \"" << fact << "\" in\n" << text;
}

/// Facts of tests/data/deep/deepstats.json (one row per part).
struct FileFacts {
    const char* file;
    int part;
    int64_t pixels;
    uint64_t total;
    uint32_t max;
    int max_x, max_y;
    int64_t nonempty;
    int64_t one_sample; ///< histogram bin "1"
    uint64_t volume;
    int64_t overlapping;
    int64_t coincident; ///< "pixels_with_equal_Z_samples" (equal Z and ZBack in these files)
};

/// Names the case in test listings (instead of its bytes).
void PrintTo(const FileFacts& f, std::ostream* os)
{
    *os << f.file << " part " << f.part;
}

class RealFile : public ::testing::TestWithParam<FileFacts> {};

TEST_P(RealFile, MatchesDeepstatsJson)
{
    const FileFacts& f = GetParam();
    fpc::DeepExrReader reader(fpc_test::data_path(std::string("deep/") + f.file), f.part);
    const fpc::Box2i window = reader.info().data_window;
    DeepStats banded;
    for (int y = window.ymin; y <= window.ymax; y += 37) // bands of an odd height
        banded.add(reader.read_rows(y, std::min(window.ymax, y + 36)));
    DeepStats whole;
    whole.add(reader.read_all());
    for (const DeepStats* s : {&banded, &whole}) {
        EXPECT_EQ(s->pixels, f.pixels);
        EXPECT_EQ(s->total_samples, f.total);
        EXPECT_EQ(s->max_samples, f.max);
        EXPECT_EQ(s->max_x, f.max_x);
        EXPECT_EQ(s->max_y, f.max_y);
        EXPECT_EQ(s->empty_pixels, f.pixels - f.nonempty);
        ASSERT_GE(s->histogram.size(), 2u);
        EXPECT_EQ(s->histogram[0], f.pixels - f.nonempty);
        EXPECT_EQ(s->histogram[1], f.one_sample);
        int64_t sum = 0;
        for (int64_t n : s->histogram)
            sum += n;
        EXPECT_EQ(sum, f.pixels);
        EXPECT_EQ(s->unsorted_pixels, 0); // no real file stores samples out of order
        EXPECT_EQ(s->volume_samples, f.volume);
        EXPECT_EQ(s->overlapping_pixels, f.overlapping);
        EXPECT_EQ(s->coincident_pixels, f.coincident);
        EXPECT_TRUE(s->has_z);
    }
}

INSTANTIATE_TEST_SUITE_P(
    DeepStats, RealFile,
    ::testing::Values(
        FileFacts{"11.deep.exr", 0, 65536, 6056, 2, 63, 101, 5956, 5856, 0, 0, 0},
        FileFacts{"Balls_LowResLeftView.exr", 0, 310184, 162877, 2, 561, 170, 117256, 71635, 0, 0,
                  15},
        FileFacts{"Trunks_LowResLeftView.exr", 0, 445440, 49152, 2, 378, 142, 44329, 39506, 0, 0,
                  33},
        FileFacts{"Trunks_Stereo_multipart.exr", 0, 1562880, 172743, 2, 728, 267, 155575, 138407, 0,
                  0, 170},
        FileFacts{"Trunks_Stereo_multipart.exr", 1, 1532762, 193453, 2, 876, 267, 176381, 159309, 0,
                  0, 172},
        FileFacts{"deepResampleRGBError.exr", 0, 16, 16, 1, 0, 0, 16, 16, 16, 0, 0},
        FileFacts{"deepalpha_tiled.exr", 0, 19200, 28846, 22, 104, 64, 4544, 0, 0, 0, 0},
        FileFacts{"input-crop.deep.exr", 0, 1024, 6095, 9, 18, 2, 1024, 0, 2123, 0, 0},
        FileFacts{"multivariate.deep.exr", 0, 65536, 64543, 6, 64, 101, 38636, 21437, 0, 0, 0},
        FileFacts{"representativeDeepImage.exr", 0, 15000, 191482, 227, 85, 20, 13867, 288, 159121,
                  161, 0},
        FileFacts{"tinydeep.exr", 0, 16, 1, 1, 2, 2, 1, 1, 0, 0, 0}),
    [](const ::testing::TestParamInfo<FileFacts>& param) {
        std::string name = param.param.file;
        name = name.substr(0, name.find(".exr"));
        std::replace_if(
            name.begin(), name.end(),
            [](char c) { return !std::isalnum(static_cast<unsigned char>(c)); }, '_');
        return name + "_part" + std::to_string(param.param.part);
    });

TEST(DeepStats, ZOnlyFileWithoutSamples)
{
    fpc::DeepExrReader reader(fpc_test::data_path("deep/deep-nosamples.exr"));
    const DeepStats s = stats_of(reader.read_all());
    EXPECT_EQ(s.pixels, 1);
    EXPECT_EQ(s.total_samples, 0u);
    EXPECT_EQ(s.empty_pixels, 1);
}

} // namespace
