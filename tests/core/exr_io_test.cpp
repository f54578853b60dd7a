// Deep and flat EXR reading and writing: round trips, the real files of tests/data/deep, band
// reads, header attributes, atomic writes, and bad input (SPEC.md section 7).
#include "run_program.h"
#include "test_support.h"

#include <fpc/atomic_file.h>
#include <fpc/deep_image.h>
#include <fpc/error.h>
#include <fpc/exr_reader.h>
#include <fpc/exr_writer.h>
#include <fpc/flat_image.h>

#include <OpenEXR/ImfThreading.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <random>
#include <set>
#include <sstream>
#include <thread>

using namespace fpc;
namespace fs = std::filesystem;

namespace {

// ---------------------------------------------------------------------------------------------
// Helpers: random images, comparisons, file bytes.

std::vector<Channel> channels_of(std::initializer_list<std::pair<const char*, PixelType>> specs)
{
    std::vector<ChannelSpec> list;
    for (const auto& [name, type] : specs)
        list.push_back({name, type});
    return make_channel_table(list);
}

std::vector<Channel> rgbaz_id()
{
    return channels_of({{"A", PixelType::Half},
                        {"B", PixelType::Half},
                        {"G", PixelType::Half},
                        {"R", PixelType::Half},
                        {"Z", PixelType::Float},
                        {"id", PixelType::Uint}});
}

// A deep image with 0..max_spp samples per pixel. Half channels get values that half holds
// exactly (k / 1024), so that round trips can compare bit for bit.
DeepImage random_deep(Box2i window, Box2i display, std::vector<Channel> channels, int max_spp,
                      unsigned seed)
{
    std::mt19937 rng(seed);
    DeepImage image(window, display, std::move(channels));
    std::vector<uint32_t> counts(size_t(image.pixel_count()));
    std::uniform_int_distribution<uint32_t> spp(0, uint32_t(max_spp));
    for (auto& n : counts)
        n = spp(rng);
    image.set_sample_counts(counts.data());
    std::uniform_int_distribution<int> k(0, 1024);
    std::uniform_real_distribution<float> f(-1000.0f, 1000.0f);
    std::uniform_int_distribution<uint32_t> u;
    for (int c = 0; c < image.channel_count(); ++c) {
        for (uint64_t s = 0; s < image.sample_count(); ++s) {
            switch (image.channels()[c].type) {
            case PixelType::Half: image.floats(c)[s] = float(k(rng)) / 1024.0f; break;
            case PixelType::Float: image.floats(c)[s] = f(rng); break;
            case PixelType::Uint: image.uints(c)[s] = u(rng); break;
            }
        }
    }
    return image;
}

::testing::AssertionResult same_deep(const DeepImage& a, const DeepImage& b)
{
    if (a.data_window() != b.data_window())
        return ::testing::AssertionFailure() << "data windows differ";
    if (a.channel_count() != b.channel_count())
        return ::testing::AssertionFailure() << "channel counts differ";
    for (int c = 0; c < a.channel_count(); ++c)
        if (a.channels()[c].name != b.channels()[c].name ||
            a.channels()[c].type != b.channels()[c].type)
            return ::testing::AssertionFailure()
                   << "channel " << c << " differs: \"" << a.channels()[c].name << "\" vs \""
                   << b.channels()[c].name << "\"";
    if (!std::equal(a.offsets(), a.offsets() + a.pixel_count() + 1, b.offsets()))
        return ::testing::AssertionFailure() << "sample counts differ";
    for (int c = 0; c < a.channel_count(); ++c) {
        const bool uint = a.channels()[c].type == PixelType::Uint;
        const void* da = uint ? static_cast<const void*>(a.uints(c)) : a.floats(c);
        const void* db = uint ? static_cast<const void*>(b.uints(c)) : b.floats(c);
        if (a.sample_count() && std::memcmp(da, db, 4 * a.sample_count()) != 0)
            return ::testing::AssertionFailure()
                   << "samples of \"" << a.channels()[c].name << "\" differ";
    }
    return ::testing::AssertionSuccess();
}

uint32_t max_samples_per_pixel(const DeepImage& image)
{
    uint32_t m = 0;
    for (int64_t p = 0; p < image.pixel_count(); ++p)
        m = std::max(m, image.samples_in_pixel(p));
    return m;
}

// The samples of row bands, in order, as one image (bands must tile the rows of one window).
DeepImage concatenate(const std::vector<DeepImage>& bands)
{
    const Box2i first = bands.front().data_window();
    const Box2i window{first.xmin, first.ymin, first.xmax, bands.back().data_window().ymax};
    DeepImage out(window, bands.front().display_window(), bands.front().channels());
    std::vector<uint32_t> counts;
    for (const DeepImage& b : bands)
        for (int64_t p = 0; p < b.pixel_count(); ++p)
            counts.push_back(b.samples_in_pixel(p));
    out.set_sample_counts(counts.data());
    out.set_state(bands.front().state());
    for (int c = 0; c < out.channel_count(); ++c) {
        uint64_t at = 0;
        for (const DeepImage& b : bands) {
            if (out.channels()[c].type == PixelType::Uint)
                std::copy_n(b.uints(c), b.sample_count(), out.uints(c) + at);
            else
                std::copy_n(b.floats(c), b.sample_count(), out.floats(c) + at);
            at += b.sample_count();
        }
    }
    return out;
}

// Rows [y0, y1] of `image`, copied.
DeepImage rows_of(const DeepImage& image, int y0, int y1)
{
    const Box2i& w = image.data_window();
    DeepImage out({w.xmin, y0, w.xmax, y1}, image.display_window(), image.channels());
    const int64_t first = image.pixel_index(w.xmin, y0);
    std::vector<uint32_t> counts(size_t(out.pixel_count()));
    for (size_t p = 0; p < counts.size(); ++p)
        counts[p] = image.samples_in_pixel(first + int64_t(p));
    out.set_sample_counts(counts.data());
    const uint64_t s0 = image.offsets()[first];
    for (int c = 0; c < out.channel_count(); ++c) {
        if (out.channels()[c].type == PixelType::Uint)
            std::copy_n(image.uints(c) + s0, out.sample_count(), out.uints(c));
        else
            std::copy_n(image.floats(c) + s0, out.sample_count(), out.floats(c));
    }
    return out;
}

std::vector<DeepImage> read_in_bands(DeepExrReader& reader, int height)
{
    std::vector<DeepImage> bands;
    const Box2i& w = reader.info().data_window;
    for (int y = w.ymin; y <= w.ymax; y += height)
        bands.push_back(reader.read_rows(y, std::min(w.ymax, y + height - 1)));
    return bands;
}

std::string read_bytes(const std::string& path)
{
    std::ifstream in(path, std::ios::binary);
    return std::string(std::istreambuf_iterator<char>(in), {});
}

void write_bytes(const std::string& path, const std::string& bytes)
{
    std::ofstream out(path, std::ios::binary | std::ios::trunc);
    out.write(bytes.data(), std::streamsize(bytes.size()));
}

std::vector<std::string> files_in(const std::string& dir)
{
    std::vector<std::string> names;
    for (const auto& e : fs::directory_iterator(dir))
        names.push_back(e.path().filename().string());
    std::sort(names.begin(), names.end());
    return names;
}

std::map<std::string, std::string> attributes_of(const ExrHeader& header)
{
    std::map<std::string, std::string> out;
    for (const auto& [name, value] : header.describe())
        out[name] = value;
    return out;
}

// Opens `path` and reads every deep part; the outcome must be success or an fpc::Error.
// Returns the error's code, or -1 for success.
int read_everything(const std::string& path)
{
    try {
        for (const ExrPartInfo& part : read_exr_parts(path)) {
            if (!part.deep) {
                read_flat_exr(path, part.index);
                continue;
            }
            DeepExrReader reader(path, part.index);
            reader.read_all();
        }
        return -1;
    } catch (const Error& e) {
        EXPECT_NE(std::string(e.what()).find('"' + path + '"'), std::string::npos) << e.what();
        EXPECT_EQ(std::string(e.what()).find('\n'), std::string::npos) << e.what();
        return int(e.code());
    }
}

// ---------------------------------------------------------------------------------------------
// A byte-level EXR builder, independent of OpenEXR, for headers the writers cannot produce
// (chromaticities, multiView, custom attributes) and for hand-made corrupt files.

struct ExrBytes {
    std::string bytes;

    void i32(int32_t v) { raw(&v, 4); }
    void u64(uint64_t v) { raw(&v, 8); }
    void f32(float v) { raw(&v, 4); }
    void raw(const void* p, size_t n) { bytes.append(static_cast<const char*>(p), n); }
    void cstr(const std::string& s) { bytes.append(s.c_str(), s.size() + 1); }
    void attribute(const std::string& name, const std::string& type, const std::string& value)
    {
        cstr(name);
        cstr(type);
        i32(int32_t(value.size()));
        bytes += value;
    }
};

std::string floats(std::initializer_list<float> values)
{
    ExrBytes b;
    for (float v : values)
        b.f32(v);
    return b.bytes;
}

std::string ints(std::initializer_list<int32_t> values)
{
    ExrBytes b;
    for (int32_t v : values)
        b.i32(v);
    return b.bytes;
}

// A 3x2 flat scanline file, uncompressed, one FLOAT channel "Y" holding 0..5, with the data
// window at (-1, 4) and a rich set of attributes.
std::string rich_flat_exr()
{
    ExrBytes channel;
    channel.cstr("Y");
    channel.i32(2); // FLOAT
    channel.i32(0); // pLinear + reserved
    channel.i32(1);
    channel.i32(1);
    channel.bytes += '\0';
    ExrBytes views;
    for (const char* v : {"left", "right"}) {
        views.i32(int32_t(std::strlen(v)));
        views.bytes += v;
    }

    ExrBytes f;
    f.i32(20000630);
    f.i32(2);
    f.attribute("capDate", "string", "2024:01:02 03:04:05");
    f.attribute("channels", "chlist", channel.bytes);
    f.attribute("chromaticities", "chromaticities",
                floats({0.64f, 0.33f, 0.3f, 0.6f, 0.15f, 0.06f, 0.3127f, 0.329f}));
    f.attribute("comments", "string", "made by exr_io_test");
    f.attribute("compression", "compression", std::string(1, '\0'));
    f.attribute("dataWindow", "box2i", ints({-1, 4, 1, 5}));
    f.attribute("displayWindow", "box2i", ints({0, 0, 9, 9}));
    f.attribute("lineOrder", "lineOrder", std::string(1, '\0'));
    f.attribute("multiView", "stringvector", views.bytes);
    f.attribute("name", "string", "beauty");
    f.attribute("owner", "string", "Test Owner");
    f.attribute("pixelAspectRatio", "float", floats({1.25f}));
    f.attribute("screenWindowCenter", "v2f", floats({0.5f, -0.25f}));
    f.attribute("screenWindowWidth", "float", floats({2.0f}));
    f.attribute("studio:frame", "int", ints({1001}));
    f.attribute("studio:shot", "string", "sh010");
    f.attribute("studio:camera", "m44f", floats({1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 5, 6, 7, 1}));
    f.attribute("view", "string", "left");
    f.bytes += '\0';
    const uint64_t table = f.bytes.size();
    const uint64_t chunk = 4 + 4 + 3 * 4;
    f.u64(table + 16);
    f.u64(table + 16 + chunk);
    for (int y = 4; y <= 5; ++y) {
        f.i32(y);
        f.i32(12);
        for (int x = 0; x < 3; ++x)
            f.f32(float((y - 4) * 3 + x));
    }
    return f.bytes;
}

// Position just past the header of a single-part file (the start of its offset table).
size_t header_end(const std::string& file)
{
    size_t at = 8;
    while (file.at(at) != '\0') {
        at = file.find('\0', at) + 1; // name
        at = file.find('\0', at) + 1; // type
        int32_t size = 0;
        std::memcpy(&size, file.data() + at, 4);
        at += 4 + size_t(size);
    }
    return at + 1;
}

template <class T> T get(const std::string& s, size_t at)
{
    T v;
    std::memcpy(&v, s.data() + at, sizeof v);
    return v;
}

template <class T> void put(std::string& s, size_t at, T v)
{
    std::memcpy(&s[at], &v, sizeof v);
}

const std::vector<std::string>& storage_attributes()
{
    static const std::vector<std::string> names = {
        "channels", "compression", "dataWindow", "displayWindow",  "lineOrder",         "tiles",
        "type",     "version",     "chunkCount", "deepImageState", "maxSamplesPerPixel"};
    return names;
}

bool is_storage(const std::string& name)
{
    const auto& s = storage_attributes();
    return std::find(s.begin(), s.end(), name) != s.end();
}

} // namespace

// ---------------------------------------------------------------------------------------------
// Round trips

class ExrDeepCompression : public ::testing::TestWithParam<Compression> {};

TEST_P(ExrDeepCompression, ScanlineRoundTripWithNegativeWindow)
{
    const std::string dir =
        fpc_test::scratch_dir(std::string("ExrScanline_") + to_string(GetParam()));
    const Box2i window{-13, -7, 50, 40};
    DeepImage image = random_deep(window, {0, 0, 63, 31}, rgbaz_id(), 4, 1);
    DeepWriteOptions options;
    options.compression = GetParam();
    write_deep_exr(dir + "/a.exr", image, options);

    DeepExrReader reader(dir + "/a.exr");
    const ExrPartInfo& info = reader.info();
    EXPECT_EQ(info.type, "deepscanline");
    EXPECT_TRUE(info.deep);
    EXPECT_FALSE(info.tiled);
    EXPECT_EQ(info.compression, to_string(GetParam()));
    EXPECT_EQ(info.rows_per_chunk, 1);
    EXPECT_EQ(info.data_window, window);
    EXPECT_EQ(info.display_window, (Box2i{0, 0, 63, 31}));
    EXPECT_FALSE(info.has_state);
    EXPECT_EQ(info.channels, image.channels());
    EXPECT_TRUE(same_deep(reader.read_all(), image));
}

TEST_P(ExrDeepCompression, TiledRoundTripWithOffsetWindow)
{
    const std::string dir = fpc_test::scratch_dir(std::string("ExrTiled_") + to_string(GetParam()));
    const Box2i window{-5, 3, 44, 40}; // 50 x 38: partial tiles at the right and bottom
    DeepImage image = random_deep(window, window, rgbaz_id(), 3, 2);
    DeepWriteOptions options;
    options.compression = GetParam();
    options.tiled = true;
    options.tile_width = 16;
    options.tile_height = 8;
    write_deep_exr(dir + "/t.exr", image, options);

    DeepExrReader reader(dir + "/t.exr");
    EXPECT_EQ(reader.info().type, "deeptile");
    EXPECT_TRUE(reader.info().tiled);
    EXPECT_EQ(reader.info().tile_width, 16);
    EXPECT_EQ(reader.info().tile_height, 8);
    EXPECT_EQ(reader.info().rows_per_chunk, 8);
    EXPECT_TRUE(same_deep(reader.read_all(), image));
    EXPECT_TRUE(same_deep(concatenate(read_in_bands(reader, 5)), image));
}

// Every compression OpenEXR 3.1 allows in a deep part (it refuses ZIP: see ExrAtomicWrite).
INSTANTIATE_TEST_SUITE_P(Every, ExrDeepCompression,
                         ::testing::Values(Compression::None, Compression::Rle, Compression::Zips),
                         [](const auto& param) { return std::string(to_string(param.param)); });

TEST(ExrRoundTrip, EveryChannelType)
{
    const std::string dir = fpc_test::scratch_dir("ExrEveryChannelType");
    // Named in OpenEXR's order (sorted), which is the order channels come back in.
    DeepImage image = random_deep(
        {0, 0, 20, 10}, {0, 0, 20, 10},
        channels_of({{"f", PixelType::Float}, {"h", PixelType::Half}, {"u", PixelType::Uint}}), 5,
        3);
    // Values half cannot hold exactly come back rounded to half.
    const int h = image.find_channel("h");
    image.floats(h)[0] = 0.1f;
    if (image.sample_count() > 1)
        image.uints(image.find_channel("u"))[1] = 0xFFFFFFFFu;
    write_deep_exr(dir + "/types.exr", image);

    DeepImage back = DeepExrReader(dir + "/types.exr").read_all();
    EXPECT_EQ(back.channels()[back.find_channel("h")].type, PixelType::Half);
    EXPECT_EQ(back.channels()[back.find_channel("f")].type, PixelType::Float);
    EXPECT_EQ(back.channels()[back.find_channel("u")].type, PixelType::Uint);
    EXPECT_EQ(back.channels()[back.find_channel("u")].role, ChannelRole::Id);
    EXPECT_NEAR(back.floats(h)[0], 0.1f, 1e-4);
    EXPECT_NE(back.floats(h)[0], 0.1f);
    image.floats(h)[0] = back.floats(h)[0];
    EXPECT_TRUE(same_deep(back, image));
}

TEST(ExrRoundTrip, DeepImageStateIsWrittenUnlessMessy)
{
    const std::string dir = fpc_test::scratch_dir("ExrDeepImageState");
    DeepImage image = random_deep({0, 0, 3, 3}, {0, 0, 3, 3}, rgbaz_id(), 2, 4);
    write_deep_exr(dir + "/messy.exr", image);
    image.set_state(DeepState::Tidy);
    write_deep_exr(dir + "/tidy.exr", image);

    DeepExrReader messy(dir + "/messy.exr");
    EXPECT_FALSE(messy.info().has_state);
    EXPECT_EQ(messy.read_all().state(), DeepState::Messy);
    DeepExrReader tidy(dir + "/tidy.exr");
    EXPECT_TRUE(tidy.info().has_state);
    EXPECT_EQ(tidy.info().state, DeepState::Tidy);
    EXPECT_EQ(tidy.read_all().state(), DeepState::Tidy);
}

TEST(ExrRoundTrip, MultipartByIndexAndName)
{
    const std::string dir = fpc_test::scratch_dir("ExrMultipart");
    DeepImage left = random_deep({0, 0, 30, 20}, {0, 0, 39, 29}, rgbaz_id(), 3, 5);
    DeepImage right =
        random_deep({2, 5, 39, 29}, {0, 0, 39, 29},
                    channels_of({{"A", PixelType::Half}, {"Z", PixelType::Float}}), 2, 6);
    write_deep_exr(dir + "/mp.exr",
                   {{&left, "rgba.left", nullptr}, {&right, "rgba.right", nullptr}});

    const std::vector<ExrPartInfo> parts = read_exr_parts(dir + "/mp.exr");
    ASSERT_EQ(parts.size(), 2u);
    EXPECT_EQ(parts[0].name, "rgba.left");
    EXPECT_EQ(parts[1].name, "rgba.right");
    EXPECT_EQ(parts[1].index, 1);
    EXPECT_TRUE(same_deep(DeepExrReader(dir + "/mp.exr", 0).read_all(), left));
    EXPECT_TRUE(same_deep(DeepExrReader(dir + "/mp.exr", 1).read_all(), right));
    EXPECT_TRUE(same_deep(DeepExrReader(dir + "/mp.exr", std::string_view("rgba.right")).read_all(),
                          right));
}

TEST(ExrRoundTrip, ThreadCountsGiveTheSameImage)
{
    const std::string dir = fpc_test::scratch_dir("ExrThreads");
    DeepImage image = random_deep({0, 0, 99, 199}, {0, 0, 99, 199}, rgbaz_id(), 6, 7);
    write_deep_exr(dir + "/a.exr", image);
    for (int threads : {1, 2, 3, 0})
        EXPECT_TRUE(same_deep(DeepExrReader(dir + "/a.exr", 0, threads).read_all(), image))
            << threads;
}

// OpenEXR's thread pool is the process's, and OpenEXR 3.1 shrinks it by stopping every worker:
// a chunk task that another thread queues meanwhile never runs, and that file's read or write
// waits for it forever (an fpctool sequence hung so, one frame reading a header with 1 thread
// while another wrote its output).
TEST(ExrThreadPool, AReaderWithFewerThreadsLeavesThePoolAsLarge)
{
    const std::string dir = fpc_test::scratch_dir("ExrPoolSize");
    const DeepImage image = random_deep({0, 0, 19, 39}, {0, 0, 19, 39}, rgbaz_id(), 3, 8);
    write_deep_exr(dir + "/a.exr", image);
    const int wide = Imf::globalThreadCount() + 3;
    DeepExrReader many(dir + "/a.exr", 0, wide);
    EXPECT_EQ(Imf::globalThreadCount(), wide);
    DeepExrReader one(dir + "/a.exr", 0, 1);
    EXPECT_EQ(Imf::globalThreadCount(), wide);
    EXPECT_TRUE(same_deep(one.read_all(), image));
    EXPECT_TRUE(same_deep(many.read_all(), image));
}

TEST(ExrThreadPool, ReadersAndWritersOnSeveralThreadsWithOtherCountsAllFinish)
{
    // Each thread reads with its own thread count and writes a flat file, as fpctool's frames
    // do; before the pool stopped shrinking this hung within a few hundred rounds.
    const std::string dir = fpc_test::scratch_dir("ExrPoolThreads");
    const DeepImage image = random_deep({0, 0, 63, 63}, {0, 0, 63, 63}, rgbaz_id(), 4, 9);
    write_deep_exr(dir + "/in.exr", image);
    FlatImage flat({0, 0, 63, 63}, {0, 0, 63, 63}, channels_of({{"R", PixelType::Float}}));
    std::fill_n(flat.floats(0), flat.pixel_count(), 0.5f);
    constexpr int k_rounds = 150;
    std::vector<int> equal(4, 0);
    std::vector<std::thread> workers;
    for (int t = 0; t < 4; ++t)
        workers.emplace_back([&, t] {
            const std::string out = dir + "/out" + std::to_string(t) + ".exr";
            for (int round = 0; round < k_rounds; ++round) {
                equal[size_t(t)] += bool(same_deep(
                    DeepExrReader(dir + "/in.exr", 0, 1 + (t + round) % 3).read_all(), image));
                write_flat_exr(out, flat);
            }
        });
    for (std::thread& worker : workers)
        worker.join();
    for (int t = 0; t < 4; ++t)
        EXPECT_EQ(equal[size_t(t)], k_rounds) << "thread " << t;
}

TEST(ExrRoundTrip, WideImagesDecodeInSeveralSteps)
{
    // The reader bounds its per-pixel pointer tables (32 MiB) by decoding a large band in
    // steps: 4096 pixels x 6 channels x 8 bytes a row makes steps of 170 rows (128 with 64-row
    // tiles), so these 200 rows take two.
    const std::string dir = fpc_test::scratch_dir("ExrWide");
    DeepImage image = random_deep({-3, 5, 4092, 204}, {0, 0, 99, 99}, rgbaz_id(), 1, 14);
    for (bool tiled : {false, true}) {
        DeepWriteOptions options;
        options.tiled = tiled;
        write_deep_exr(dir + "/wide.exr", image, options);
        DeepExrReader reader(dir + "/wide.exr");
        EXPECT_TRUE(same_deep(reader.read_all(), image)) << tiled;
        EXPECT_TRUE(same_deep(reader.read_rows(70, 200), rows_of(image, 70, 200))) << tiled;
    }
}

TEST(ExrRoundTrip, RealMultipartFileKeepsPartsAndAttributes)
{
    const std::string dir = fpc_test::scratch_dir("ExrRealMultipart");
    const std::string src = fpc_test::data_path("deep/Trunks_Stereo_multipart.exr");
    DeepExrReader left(src, 0), right(src, 1);
    DeepImage l = left.read_all(), r = right.read_all();
    write_deep_exr(dir + "/copy.exr", {{&l, "rgba.left", &left.info().header},
                                       {&r, "rgba.right", &right.info().header}});
    EXPECT_TRUE(same_deep(DeepExrReader(dir + "/copy.exr", 0).read_all(), l));
    EXPECT_TRUE(same_deep(DeepExrReader(dir + "/copy.exr", 1).read_all(), r));
    const auto attrs = attributes_of(DeepExrReader(dir + "/copy.exr", 1).info().header);
    EXPECT_EQ(attrs.at("owner"), "string: \"Copyright 2012 Weta Digital Ltd\"");
    EXPECT_EQ(attrs.at("view"), "string: \"right\"");
}

// ---------------------------------------------------------------------------------------------
// The real files of tests/data/deep

namespace {

struct PartFacts {
    const char* file;
    int part;
    const char* name;
    bool tiled;
    Box2i window;
    const char* channels; // sorted by name, the order OpenEXR stores them in
    const char* types;    // h/f/u per channel of `channels`
    uint64_t samples;
    uint32_t max_spp;
};

// Expected values from tests/data/deep/deepstats.json and SOURCES.md, which an independent
// script (deepstats.py, over OpenImageIO) produced; windows are x, y, x + width - 1, y + height
// - 1.
const PartFacts real_parts[] = {
    {"11.deep.exr", 0, "", false, {0, 0, 255, 255}, "A,B,G,R,Z,id,particleid", "hhhhhuu", 6056, 2},
    {"Balls_LowResLeftView.exr",
     0,
     "rgba.left",
     false,
     {131, 170, 894, 575},
     "A,B,G,R,Z",
     "hhhhf",
     162877,
     2},
    {"Trunks_LowResLeftView.exr",
     0,
     "rgba.left",
     false,
     {0, 141, 1023, 575},
     "A,B,G,R,Z",
     "hhhhf",
     49152,
     2},
    {"Trunks_Stereo_multipart.exr",
     0,
     "rgba.left",
     false,
     {0, 266, 1919, 1079},
     "A,B,G,R,Z",
     "hhhhf",
     172743,
     2},
    {"Trunks_Stereo_multipart.exr",
     1,
     "rgba.right",
     false,
     {0, 266, 1882, 1079},
     "A,B,G,R,Z",
     "hhhhf",
     193453,
     2},
    {"deep-nosamples.exr", 0, "", false, {0, 0, 0, 0}, "Z", "f", 0, 0},
    {"deepResampleRGBError.exr",
     0,
     "rgba",
     false,
     {0, 0, 3, 3},
     "A,B,G,R,Z,ZBack",
     "hhhhff",
     16,
     1},
    {"deepalpha_tiled.exr", 0, "", true, {0, 0, 159, 119}, "A,Z", "hf", 28846, 22},
    {"input-crop.deep.exr",
     0,
     "",
     false,
     {0, 0, 31, 31},
     "A,B,BA,G,GA,R,RA,Z,ZBack",
     "hhhhhhhff",
     6095,
     9},
    {"multivariate.deep.exr",
     0,
     "",
     false,
     {0, 0, 255, 255},
     "A,B,G,R,Z,id,particleid",
     "hhhhhuu",
     64543,
     6},
    {"representativeDeepImage.exr",
     0,
     "",
     false,
     {0, 0, 149, 99},
     "A,B,G,R,Z,ZBack",
     "hhhhff",
     191482,
     227},
    {"tinydeep.exr", 0, "", false, {0, 0, 3, 3}, "A,Z", "ff", 1, 1},
};

std::string joined_names(const std::vector<Channel>& channels)
{
    std::string s;
    for (const Channel& c : channels)
        s += (s.empty() ? "" : ",") + c.name;
    return s;
}

std::string type_letters(const std::vector<Channel>& channels)
{
    std::string s;
    for (const Channel& c : channels)
        s += c.type == PixelType::Half ? 'h' : c.type == PixelType::Float ? 'f' : 'u';
    return s;
}

} // namespace

TEST(ExrRealFiles, MatchDeepstats)
{
    for (const PartFacts& facts : real_parts) {
        SCOPED_TRACE(std::string(facts.file) + " part " + std::to_string(facts.part));
        DeepExrReader reader(fpc_test::data_path(std::string("deep/") + facts.file), facts.part);
        const ExrPartInfo& info = reader.info();
        EXPECT_EQ(info.name, facts.name);
        EXPECT_EQ(info.tiled, facts.tiled);
        EXPECT_EQ(info.compression, "zips"); // every real file (SOURCES.md)
        EXPECT_EQ(info.data_window, facts.window);
        EXPECT_EQ(joined_names(info.channels), facts.channels);
        EXPECT_EQ(type_letters(info.channels), facts.types);
        const DeepImage image = reader.read_all();
        EXPECT_EQ(image.data_window(), facts.window);
        EXPECT_EQ(image.sample_count(), facts.samples);
        EXPECT_EQ(max_samples_per_pixel(image), facts.max_spp);
    }
}

TEST(ExrRealFiles, EveryFileInTheFolderIsCovered)
{
    std::set<std::string> covered;
    for (const PartFacts& facts : real_parts)
        covered.insert(facts.file);
    for (const std::string& name : files_in(fpc_test::data_path("deep"))) {
        if (fs::path(name).extension() == ".exr") {
            EXPECT_TRUE(covered.count(name)) << name;
        }
    }
}

TEST(ExrRealFiles, PartByName)
{
    const std::string path = fpc_test::data_path("deep/Trunks_Stereo_multipart.exr");
    DeepExrReader reader(path, std::string_view("rgba.right"));
    EXPECT_EQ(reader.info().index, 1);
    EXPECT_EQ(reader.info().name, "rgba.right");
    EXPECT_EQ(reader.read_all().sample_count(), 193453u);
    try {
        DeepExrReader missing(path, std::string_view("rgba.centre"));
        FAIL() << "no error for a missing part name";
    } catch (const Error& e) {
        EXPECT_EQ(e.code(), ErrorCode::InvalidArgument);
        const std::string msg = e.what();
        EXPECT_NE(msg.find("\"rgba.centre\""), std::string::npos) << msg;
        EXPECT_NE(msg.find("\"rgba.left\", \"rgba.right\""), std::string::npos) << msg;
        EXPECT_NE(msg.find("Trunks_Stereo_multipart.exr\""), std::string::npos) << msg;
    }
}

TEST(ExrRealFiles, PartsAndHeaders)
{
    const auto parts = read_exr_parts(fpc_test::data_path("deep/Trunks_Stereo_multipart.exr"));
    ASSERT_EQ(parts.size(), 2u);
    EXPECT_EQ(parts[1].display_window, (Box2i{0, 0, 1919, 1079}));
    EXPECT_EQ(attributes_of(parts[0].header).at("view"), "string: \"left\"");

    // 11.deep.exr carries deepImageState, an idManifest and a custom "Order" attribute.
    const auto eleven = read_exr_parts(fpc_test::data_path("deep/11.deep.exr"));
    EXPECT_TRUE(eleven[0].has_state);
    const auto attrs = attributes_of(eleven[0].header);
    EXPECT_EQ(attrs.at("Order"), "lineOrder: increasing y");
    EXPECT_EQ(attrs.at("idManifest"), "idmanifest");
    EXPECT_EQ(attrs.at("dataWindow"), "box2i: (0 0) - (255 255)");
    EXPECT_FALSE(read_exr_parts(fpc_test::data_path("deep/tinydeep.exr"))[0].has_state);
}

TEST(ExrRealFiles, TiledBandsEqualReadAll)
{
    DeepExrReader reader(fpc_test::data_path("deep/deepalpha_tiled.exr"));
    ASSERT_TRUE(reader.info().tiled);
    ASSERT_EQ(reader.info().tile_height, 64);
    const DeepImage all = reader.read_all();
    for (int height : {64, 128, 1, 7, 50, 100})
        EXPECT_TRUE(same_deep(concatenate(read_in_bands(reader, height)), all)) << height;
}

TEST(ExrRealFiles, ScanlineBandsConcatenateToReadAll)
{
    DeepExrReader reader(fpc_test::data_path("deep/Balls_LowResLeftView.exr"));
    const DeepImage all = reader.read_all();
    for (int height : {1, 17, 64, 405, 406})
        EXPECT_TRUE(same_deep(concatenate(read_in_bands(reader, height)), all)) << height;
}

TEST(ExrRealFiles, SampleCountsMatchTheImage)
{
    for (const char* file : {"deep/deepalpha_tiled.exr", "deep/Balls_LowResLeftView.exr"}) {
        DeepExrReader reader(fpc_test::data_path(file));
        const Box2i& w = reader.info().data_window;
        const int y0 = w.ymin + 10, y1 = w.ymin + 70; // not tile-aligned
        const DeepImage band = reader.read_rows(y0, y1);
        std::vector<uint32_t> counts(size_t(w.width()) * size_t(y1 - y0 + 1));
        reader.read_sample_counts(y0, y1, counts.data());
        for (size_t p = 0; p < counts.size(); ++p)
            ASSERT_EQ(counts[p], band.samples_in_pixel(int64_t(p))) << file << " pixel " << p;
    }
}

TEST(ExrRealFiles, RowsOutsideTheWindowAreRefused)
{
    DeepExrReader reader(fpc_test::data_path("deep/Balls_LowResLeftView.exr"));
    EXPECT_THROW(reader.read_rows(100, 200), Error);
    EXPECT_THROW(reader.read_rows(300, 200), Error);
    EXPECT_THROW(reader.read_rows(500, 576), Error);
}

TEST(ExrRealFiles, FlatReferencesRead)
{
    const FlatImage ref =
        read_flat_exr(fpc_test::data_path("deep/ref/Balls_LowResLeftView.flat.exr"));
    EXPECT_EQ(ref.data_window(), (Box2i{131, 170, 894, 575}));
    for (const char* c : {"R", "G", "B", "A"})
        EXPECT_GE(ref.find_channel(c), 0) << c;
    float max_alpha = 0;
    const int a = ref.find_channel("A");
    for (int64_t p = 0; p < ref.pixel_count(); ++p)
        max_alpha = std::max(max_alpha, ref.floats(a)[p]);
    EXPECT_FLOAT_EQ(max_alpha, 1.0f);
}

TEST(ExrRealFiles, FlatPartIsNotDeep)
{
    const std::string path = fpc_test::data_path("deep/ref/tinydeep.flat.exr");
    try {
        DeepExrReader reader(path);
        FAIL() << "a flat part opened as deep";
    } catch (const Error& e) {
        EXPECT_EQ(e.code(), ErrorCode::NotDeep);
        EXPECT_NE(std::string(e.what()).find("tinydeep.flat.exr\" part 0"), std::string::npos)
            << e.what();
    }
    EXPECT_THROW(read_flat_exr(fpc_test::data_path("deep/tinydeep.exr")), Error);
}

TEST(ExrRealFiles, PartIndexOutOfRange)
{
    const std::string path = fpc_test::data_path("deep/tinydeep.exr");
    for (int part : {-1, 1}) {
        try {
            DeepExrReader reader(path, part);
            FAIL() << part;
        } catch (const Error& e) {
            EXPECT_EQ(e.code(), ErrorCode::InvalidArgument);
        }
    }
}

// ---------------------------------------------------------------------------------------------
// Flat writing and metadata

TEST(ExrFlatWrite, EveryAttributeButStorageSurvives)
{
    const std::string dir = fpc_test::scratch_dir("ExrFlatMetadata");
    write_bytes(dir + "/rich.exr", rich_flat_exr());
    const ExrPartInfo in = read_exr_parts(dir + "/rich.exr").at(0);
    const FlatImage image = read_flat_exr(dir + "/rich.exr");
    EXPECT_EQ(image.data_window(), (Box2i{-1, 4, 1, 5}));
    EXPECT_EQ(image.floats(0)[4], 4.0f);

    FlatWriteOptions options;
    options.compression = Compression::Piz;
    write_flat_exr(dir + "/out.exr", image, &in.header, options);
    const ExrPartInfo out = read_exr_parts(dir + "/out.exr").at(0);
    const auto before = attributes_of(in.header);
    const auto after = attributes_of(out.header);
    for (const char* name : {"chromaticities", "pixelAspectRatio", "screenWindowCenter",
                             "screenWindowWidth", "owner", "comments", "capDate", "view",
                             "multiView", "name", "studio:shot", "studio:frame", "studio:camera"}) {
        ASSERT_TRUE(before.count(name)) << name;
        ASSERT_TRUE(after.count(name)) << name;
        EXPECT_EQ(after.at(name), before.at(name)) << name;
    }
    for (const auto& [name, value] : before) {
        if (!is_storage(name)) {
            EXPECT_EQ(after.count(name), 1u) << name;
        }
    }
    EXPECT_EQ(after.at("compression"), "compression: piz");
    EXPECT_EQ(after.at("dataWindow"), "box2i: (-1 4) - (1 5)");
    EXPECT_EQ(after.at("pixelAspectRatio"), "float: 1.25");
    EXPECT_EQ(after.at("multiView"), "stringvector: [\"left\", \"right\"]");
    EXPECT_TRUE(fpc_test::flat_near(read_flat_exr(dir + "/out.exr"), image, {}));
}

TEST(ExrFlatWrite, PixelAspectIsReadAndReplaced)
{
    const std::string dir = fpc_test::scratch_dir("ExrPixelAspect");
    write_bytes(dir + "/rich.exr", rich_flat_exr()); // pixelAspectRatio 1.25
    const ExrPartInfo in = read_exr_parts(dir + "/rich.exr").at(0);
    EXPECT_EQ(in.header.pixel_aspect(), 1.25f);
    EXPECT_EQ(ExrHeader().pixel_aspect(), 1.0f);
    const ExrHeader changed = in.header.with_pixel_aspect(0.5f);
    EXPECT_EQ(changed.pixel_aspect(), 0.5f);
    EXPECT_EQ(in.header.pixel_aspect(), 1.25f); // the original is unchanged
    write_flat_exr(dir + "/out.exr", read_flat_exr(dir + "/rich.exr"), &changed);
    const auto after = attributes_of(read_exr_parts(dir + "/out.exr").at(0).header);
    EXPECT_EQ(after.at("pixelAspectRatio"), "float: 0.5");
    EXPECT_EQ(after.at("owner"), "string: \"Test Owner\""); // the rest is kept
}

TEST(ExrFlatWrite, DeepOnlyAttributesAreDropped)
{
    const std::string dir = fpc_test::scratch_dir("ExrFlatFromDeep");
    const ExrPartInfo deep = read_exr_parts(fpc_test::data_path("deep/11.deep.exr")).at(0);
    FlatImage image({0, 0, 255, 255}, deep.display_window, channels_of({{"R", PixelType::Half}}));
    write_flat_exr(dir + "/flat.exr", image, &deep.header);
    const ExrPartInfo flat = read_exr_parts(dir + "/flat.exr").at(0);
    const auto attrs = attributes_of(flat.header);
    EXPECT_FALSE(flat.deep);
    EXPECT_EQ(flat.type, "scanlineimage");
    EXPECT_EQ(attrs.count("deepImageState"), 0u);
    EXPECT_EQ(attrs.at("Order"), "lineOrder: increasing y");
    EXPECT_EQ(attrs.count("idManifest"), 1u);
    EXPECT_EQ(attrs.at("compression"), "compression: zip");
}

TEST(ExrFlatWrite, ChannelTypes)
{
    const std::string dir = fpc_test::scratch_dir("ExrFlatTypes");
    FlatImage image(
        {2, -3, 9, 4}, {0, 0, 9, 9},
        channels_of({{"h", PixelType::Half}, {"f", PixelType::Float}, {"id", PixelType::Uint}}));
    for (int64_t p = 0; p < image.pixel_count(); ++p) {
        image.floats(0)[p] = float(p) / 4.0f;
        image.floats(1)[p] = float(p) * 1.001f;
        image.uints(2)[p] = uint32_t(p * 1000003);
    }
    write_flat_exr(dir + "/own.exr", image);
    EXPECT_EQ(type_letters(read_exr_parts(dir + "/own.exr")[0].channels), "fhu"); // f, h, id
    EXPECT_TRUE(fpc_test::flat_near(read_flat_exr(dir + "/own.exr"), image, {0.0, 1e-3}));

    FlatWriteOptions half;
    half.force_type = PixelType::Half;
    write_flat_exr(dir + "/half.exr", image, nullptr, half);
    EXPECT_EQ(type_letters(read_exr_parts(dir + "/half.exr")[0].channels), "hhu");
    FlatWriteOptions full;
    full.force_type = PixelType::Float;
    write_flat_exr(dir + "/float.exr", image, nullptr, full);
    EXPECT_EQ(type_letters(read_exr_parts(dir + "/float.exr")[0].channels), "ffu");
    EXPECT_TRUE(fpc_test::flat_near(read_flat_exr(dir + "/float.exr"), image, {}));
}

TEST(ExrFlatWrite, CompressionNames)
{
    for (Compression c : {Compression::None, Compression::Rle, Compression::Zips, Compression::Zip,
                          Compression::Piz, Compression::Pxr24, Compression::B44, Compression::B44a,
                          Compression::Dwaa, Compression::Dwab})
        EXPECT_EQ(parse_compression(to_string(c)), c);
    EXPECT_THROW(parse_compression("lzma"), Error);
}

// ---------------------------------------------------------------------------------------------
// Atomic writes

TEST(ExrAtomicWrite, FailedWriteLeavesNothingAndKeepsTheOldFile)
{
    const std::string dir = fpc_test::scratch_dir("ExrAtomic");
    const std::string path = dir + "/out.exr";
    DeepImage image = random_deep({0, 0, 9, 9}, {0, 0, 9, 9}, rgbaz_id(), 2, 8);
    DeepWriteOptions piz;
    piz.compression = Compression::Piz; // refused by OpenEXR for deep parts, after the file is open

    try {
        write_deep_exr(path, image, piz);
        FAIL() << "PIZ accepted for a deep part";
    } catch (const Error& e) {
        EXPECT_EQ(e.code(), ErrorCode::InvalidArgument);
        EXPECT_NE(std::string(e.what()).find("out.exr\""), std::string::npos) << e.what();
    }
    EXPECT_TRUE(files_in(dir).empty());

    write_deep_exr(path, image);
    const std::string good = read_bytes(path);
    DeepImage other = random_deep({0, 0, 9, 9}, {0, 0, 9, 9}, rgbaz_id(), 2, 9);
    EXPECT_THROW(write_deep_exr(path, other, piz), Error);
    DeepWriteOptions zero_tiles;
    zero_tiles.tiled = true;
    zero_tiles.tile_width = 0;
    EXPECT_THROW(write_deep_exr(path, other, zero_tiles), Error);
    EXPECT_THROW(write_deep_exr(path, {{&other, "a", nullptr}, {&other, "a", nullptr}}), Error);
    EXPECT_THROW(write_flat_exr(path, FlatImage()), Error);
    EXPECT_EQ(read_bytes(path), good);
    EXPECT_EQ(files_in(dir), std::vector<std::string>{"out.exr"});

    write_deep_exr(path, other); // a successful write replaces the file
    EXPECT_TRUE(same_deep(DeepExrReader(path).read_all(), other));
    EXPECT_EQ(files_in(dir), std::vector<std::string>{"out.exr"});
}

TEST(ExrAtomicWrite, MissingFolderIsAnIoError)
{
    const std::string dir = fpc_test::scratch_dir("ExrAtomicMissing");
    DeepImage image = random_deep({0, 0, 1, 1}, {0, 0, 1, 1}, rgbaz_id(), 1, 10);
    try {
        write_deep_exr(dir + "/no/such/folder/out.exr", image);
        FAIL();
    } catch (const Error& e) {
        EXPECT_EQ(e.code(), ErrorCode::Io);
    }
}

TEST(ExrAtomicWrite, TemporariesKeepTheExtensionAndAreNeverShared)
{
    // OpenImageIO picks its writer by the name's extension, so the temporary keeps it; each
    // temporary is created exclusively, so two writers of one name (threads, or processes whose
    // pids repeat in other PID namespaces) never write into the same file.
    const std::string dir = fpc_test::scratch_dir("ExrAtomicTemporaries");
    const std::string path = dir + "/out.png";
    AtomicFile first(path);
    AtomicFile second(path);
    for (const AtomicFile* file : {&first, &second}) {
        EXPECT_EQ(fs::path(file->temp_path()).extension(), ".png") << file->temp_path();
        EXPECT_EQ(fs::path(file->temp_path()).parent_path(), fs::path(dir));
        EXPECT_TRUE(fs::is_regular_file(file->temp_path()));
    }
    EXPECT_NE(first.temp_path(), second.temp_path());
    std::ofstream(second.temp_path()) << "second";
    second.commit();
    EXPECT_EQ(fpc_test::read_text(path), "second");
    EXPECT_FALSE(fs::exists(second.temp_path()));
}

// ---------------------------------------------------------------------------------------------
// Bad input: every failure is an fpc::Error naming the file, never a crash or a hang.

TEST(ExrBadInput, MissingEmptyAndForeignFiles)
{
    const std::string dir = fpc_test::scratch_dir("ExrBadFiles");
    write_bytes(dir + "/empty.exr", "");
    write_bytes(dir + "/image.png", std::string("\x89PNG\r\n\x1a\n\0\0\0\rIHDR", 16));
    write_bytes(dir + "/notes.exr", "these are not pixels\n");
    write_bytes(dir + "/magic_only.exr", std::string("\x76\x2f\x31\x01", 4));
    const std::pair<const char*, ErrorCode> cases[] = {{"missing.exr", ErrorCode::Io},
                                                       {"empty.exr", ErrorCode::Corrupt},
                                                       {"image.png", ErrorCode::Corrupt},
                                                       {"notes.exr", ErrorCode::Corrupt},
                                                       {"magic_only.exr", ErrorCode::Corrupt}};
    for (const auto& [name, code] : cases) {
        const std::string path = dir + "/" + name;
        EXPECT_EQ(read_everything(path), int(code)) << name;
        try {
            DeepExrReader reader(path);
            ADD_FAILURE() << name << " opened";
        } catch (const Error& e) {
            EXPECT_EQ(e.code(), code) << e.what();
            EXPECT_NE(std::string(e.what()).find('"' + path + '"'), std::string::npos) << e.what();
        }
        EXPECT_THROW(read_flat_exr(path), Error) << name;
    }
    EXPECT_THROW(DeepExrReader reader(dir), Error);
}

TEST(ExrBadInput, TruncatedFiles)
{
    const std::string dir = fpc_test::scratch_dir("ExrTruncated");
    for (const char* file : {"Balls_LowResLeftView.exr", "deepalpha_tiled.exr",
                             "Trunks_Stereo_multipart.exr", "11.deep.exr"}) {
        const std::string bytes = read_bytes(fpc_test::data_path(std::string("deep/") + file));
        for (double fraction : {0.001, 0.01, 0.1, 0.3, 0.5, 0.75, 0.9, 0.99, 0.9999}) {
            const size_t length = size_t(double(bytes.size()) * fraction);
            const std::string path = dir + "/" + std::to_string(length) + "_" + file;
            write_bytes(path, bytes.substr(0, length));
            EXPECT_NE(read_everything(path), -1) << path;
        }
    }
}

TEST(ExrBadInput, FlippedBytesInsideChunks)
{
    const std::string dir = fpc_test::scratch_dir("ExrFlipped");
    for (const char* file :
         {"Balls_LowResLeftView.exr", "deepalpha_tiled.exr", "multivariate.deep.exr"}) {
        const std::string bytes = read_bytes(fpc_test::data_path(std::string("deep/") + file));
        for (double fraction : {0.3, 0.5, 0.8, 0.95}) {
            std::string bad = bytes;
            const size_t at = size_t(double(bytes.size()) * fraction);
            for (size_t i = at; i < at + 8; ++i)
                bad[i] = char(~bad[i]);
            const std::string path = dir + "/" + std::to_string(at) + "_" + file;
            write_bytes(path, bad);
            EXPECT_EQ(read_everything(path), int(ErrorCode::Corrupt)) << path;
        }
    }
}

TEST(ExrBadInput, CorruptChunkIsNamed)
{
    const std::string dir = fpc_test::scratch_dir("ExrCorruptChunk");
    // Smooth values, so that ZIPS compresses every chunk: a chunk stored raw (incompressible
    // data) has no checksum, and a flipped byte in it goes unnoticed.
    DeepImage image =
        random_deep({0, 0, 63, 63}, {0, 0, 63, 63},
                    channels_of({{"A", PixelType::Half}, {"Z", PixelType::Float}}), 3, 11);
    for (uint64_t s = 0; s < image.sample_count(); ++s) {
        image.floats(0)[s] = 0.5f;
        image.floats(1)[s] = float(s % 8);
    }
    write_deep_exr(dir + "/good.exr", image);
    std::string bytes = read_bytes(dir + "/good.exr");
    const size_t table = header_end(bytes);
    const uint64_t chunk40 = get<uint64_t>(bytes, table + 8 * 40);
    // Past the chunk's 28-byte header and its sample count table: the pixel data itself.
    const uint64_t counts_size = get<uint64_t>(bytes, chunk40 + 4);
    for (size_t i = 0; i < 4; ++i)
        bytes[chunk40 + 28 + counts_size + 10 + i] ^= char(0x5a);
    write_bytes(dir + "/bad.exr", bytes);
    try {
        DeepExrReader(dir + "/bad.exr").read_all();
        FAIL() << "corrupt chunk not noticed";
    } catch (const Error& e) {
        EXPECT_EQ(e.code(), ErrorCode::Corrupt);
        const std::string expected =
            '"' + dir + "/bad.exr\" part 0: corrupt chunk at scanline 40: ";
        EXPECT_EQ(std::string(e.what()).substr(0, expected.size()), expected) << e.what();
    }
}

TEST(ExrBadInput, ReaderRecoversAfterAFailure)
{
    // After a failed read, OpenEXR's part object reports the failure again from its next read;
    // the reader must start afresh so that good rows still read.
    const std::string dir = fpc_test::scratch_dir("ExrRecover");
    DeepImage image = random_deep({0, 0, 31, 47}, {0, 0, 31, 47}, rgbaz_id(), 3, 15);
    for (bool tiled : {false, true}) {
        DeepWriteOptions options;
        options.compression = Compression::None;
        options.tiled = tiled;
        options.tile_width = options.tile_height = 16;
        write_deep_exr(dir + "/good.exr", image, options);
        std::string bytes = read_bytes(dir + "/good.exr");
        // The last chunk claims more packed data than the file holds.
        const size_t table = header_end(bytes);
        const size_t chunks = tiled ? 6 : 48;
        const uint64_t last = get<uint64_t>(bytes, table + 8 * (chunks - 1));
        // After the chunk's coordinates (y; or tile x, y and levels) and its count table size.
        const size_t packed_at = last + (tiled ? 24 : 12);
        put<uint64_t>(bytes, packed_at, 0x7ffffff0u);
        write_bytes(dir + "/bad.exr", bytes);

        DeepExrReader reader(dir + "/bad.exr");
        try {
            reader.read_all();
            ADD_FAILURE() << "truncated chunk not noticed";
        } catch (const Error& e) {
            EXPECT_EQ(e.code(), ErrorCode::Corrupt);
            const std::string where = tiled ? "corrupt tile row at scanlines 32 to 47: "
                                            : "corrupt chunk at scanline 47: ";
            EXPECT_NE(std::string(e.what()).find(where), std::string::npos) << e.what();
        }
        EXPECT_TRUE(same_deep(reader.read_rows(0, 31), rows_of(image, 0, 31))) << tiled;
        EXPECT_THROW(reader.read_rows(40, 47), Error);
        EXPECT_TRUE(same_deep(reader.read_rows(16, 31), rows_of(image, 16, 31))) << tiled;
    }
}

TEST(ExrBadInput, SampleCountsBeyondMemory)
{
    // One Z sample per pixel of a 1 x 64 image, uncompressed, then every scanline's count table
    // and unpacked size patched to claim 500 million samples: 32 billion in all.
    const std::string dir = fpc_test::scratch_dir("ExrHugeCounts");
    DeepImage image({0, 0, 0, 63}, {0, 0, 0, 63}, channels_of({{"Z", PixelType::Float}}));
    std::vector<uint32_t> ones(64, 1);
    image.set_sample_counts(ones.data());
    DeepWriteOptions none;
    none.compression = Compression::None;
    write_deep_exr(dir + "/ok.exr", image, none);
    std::string bytes = read_bytes(dir + "/ok.exr");
    const size_t table = header_end(bytes);
    for (int y = 0; y < 64; ++y) {
        const uint64_t chunk = get<uint64_t>(bytes, table + 8 * size_t(y));
        ASSERT_EQ(get<int32_t>(bytes, chunk), y);
        put<uint64_t>(bytes, chunk + 20, 2000000000u);
        put<uint32_t>(bytes, chunk + 28, 500000000u);
    }
    write_bytes(dir + "/huge.exr", bytes);
    try {
        DeepExrReader(dir + "/huge.exr").read_all();
        FAIL() << "32 billion samples read";
    } catch (const Error& e) {
        EXPECT_EQ(e.code(), ErrorCode::OutOfMemory) << e.what();
        EXPECT_NE(std::string(e.what()).find("huge.exr\" part 0"), std::string::npos) << e.what();
    }
}

TEST(ExrBadInput, RandomMutationsNeverCrash)
{
    // Seeded mutations of small real and written files: truncation, byte flips, and 32-bit
    // fields overwritten with large or negative values. Each must read or throw fpc::Error.
    const std::string dir = fpc_test::scratch_dir("ExrMutations");
    std::vector<std::string> sources;
    for (const char* f :
         {"tinydeep.exr", "deepResampleRGBError.exr", "11.deep.exr", "deepalpha_tiled.exr"})
        sources.push_back(read_bytes(fpc_test::data_path(std::string("deep/") + f)));
    for (Compression c : {Compression::None, Compression::Rle, Compression::Zips}) {
        DeepImage image = random_deep({-2, -2, 13, 13}, {0, 0, 15, 15}, rgbaz_id(), 3, 12);
        DeepWriteOptions options;
        options.compression = c;
        options.tiled = c == Compression::Rle;
        options.tile_width = options.tile_height = 8;
        write_deep_exr(dir + "/src.exr", image, options);
        sources.push_back(read_bytes(dir + "/src.exr"));
    }
    std::mt19937 rng(13);
    int errors = 0;
    for (int i = 0; i < 400; ++i) {
        std::string bytes = sources[size_t(i) % sources.size()];
        std::uniform_int_distribution<size_t> pos(8, bytes.size() - 5);
        switch (i % 4) {
        case 0: bytes.resize(pos(rng)); break;
        case 1: bytes[pos(rng)] ^= char(1 << (i % 8)); break;
        case 2: put<int32_t>(bytes, pos(rng), int32_t(rng())); break;
        case 3: put<int32_t>(bytes, pos(rng), -1 - int32_t(rng() % 1000)); break;
        }
        const std::string path = dir + "/m" + std::to_string(i) + ".exr";
        write_bytes(path, bytes);
        if (read_everything(path) != -1)
            ++errors;
        fs::remove(path);
    }
    EXPECT_GT(errors, 100);
}
