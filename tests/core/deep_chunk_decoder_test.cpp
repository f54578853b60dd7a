// The reader's fast path for deep scanline NONE/ZIPS chunks (deep_chunk_decoder_pvt.h): bit for
// bit what OpenEXR's own decoding gives on every real file, round trips of written files, chunks
// made by hand, and corrupt files that must give fpc::Error.
#include "deep_chunk_decoder_pvt.h"
#include "test_support.h"

#include <fpc/deep_image.h>
#include <fpc/error.h>
#include <fpc/exr_reader.h>
#include <fpc/exr_writer.h>

#include <OpenEXR/ImfDeepScanLineInputPart.h>
#include <OpenEXR/ImfMultiPartInputFile.h>
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <limits>
#include <random>

using namespace fpc;
namespace fs = std::filesystem;

namespace {

// Turns the fast path off for one scope.
class LibraryPathOnly {
public:
    LibraryPathOnly() { detail::set_deep_chunk_fast_path(false); }
    ~LibraryPathOnly() { detail::set_deep_chunk_fast_path(true); }
    LibraryPathOnly(const LibraryPathOnly&) = delete;
    LibraryPathOnly& operator=(const LibraryPathOnly&) = delete;
};

// Equal windows, channels, counts, and every sample's bits.
::testing::AssertionResult same_bits(const DeepImage& a, const DeepImage& b)
{
    if (a.data_window() != b.data_window())
        return ::testing::AssertionFailure() << "data windows differ";
    if (a.channel_count() != b.channel_count())
        return ::testing::AssertionFailure() << "channel counts differ";
    for (int64_t p = 0; p <= a.pixel_count(); ++p)
        if (a.offsets()[p] != b.offsets()[p])
            return ::testing::AssertionFailure() << "sample counts differ before pixel " << p;
    for (int c = 0; c < a.channel_count(); ++c) {
        if (a.channels()[c].name != b.channels()[c].name ||
            a.channels()[c].type != b.channels()[c].type)
            return ::testing::AssertionFailure() << "channel " << c << " differs";
        const bool uint = a.channels()[c].type == PixelType::Uint;
        const char* da = uint ? reinterpret_cast<const char*>(a.uints(c))
                              : reinterpret_cast<const char*>(a.floats(c));
        const char* db = uint ? reinterpret_cast<const char*>(b.uints(c))
                              : reinterpret_cast<const char*>(b.floats(c));
        for (uint64_t s = 0; s < a.sample_count(); ++s)
            if (std::memcmp(da + 4 * s, db + 4 * s, 4) != 0)
                return ::testing::AssertionFailure() << "sample " << s << " of channel \""
                                                     << a.channels()[c].name << "\" differs";
    }
    return ::testing::AssertionSuccess();
}

std::vector<Channel> channels_of(std::initializer_list<std::pair<const char*, PixelType>> specs)
{
    std::vector<ChannelSpec> list;
    for (const auto& [name, type] : specs)
        list.push_back({name, type});
    return make_channel_table(list);
}

// A random image with empty pixels, whose half values (k / 1024, small denormals, infinities)
// and float values half and float hold exactly.
DeepImage random_image(Box2i window, std::vector<Channel> channels, uint32_t max_spp, unsigned seed)
{
    std::mt19937 rng(seed);
    DeepImage image(window, window, std::move(channels));
    std::vector<uint32_t> counts(size_t(image.pixel_count()));
    std::uniform_int_distribution<uint32_t> spp(0, max_spp);
    for (auto& n : counts)
        n = rng() % 4 == 0 ? 0 : spp(rng);
    image.set_sample_counts(counts.data());
    std::uniform_int_distribution<int> k(-2048, 2048);
    std::uniform_real_distribution<float> f(-1e6f, 1e6f);
    for (int c = 0; c < image.channel_count(); ++c) {
        for (uint64_t s = 0; s < image.sample_count(); ++s) {
            switch (image.channels()[c].type) {
            case PixelType::Half: {
                const unsigned pick = rng() % 64;
                image.floats(c)[s] = pick == 0   ? std::numeric_limits<float>::infinity()
                                     : pick == 1 ? std::ldexp(float(rng() % 1024), -24)
                                                 : float(k(rng)) / 1024.0f;
                break;
            }
            case PixelType::Float: image.floats(c)[s] = f(rng); break;
            case PixelType::Uint: image.uints(c)[s] = uint32_t(rng()); break;
            }
        }
    }
    return image;
}

std::string read_bytes(const std::string& path)
{
    std::ifstream in(path, std::ios::binary);
    return std::string(std::istreambuf_iterator<char>(in), {});
}

void write_bytes(const std::string& path, const std::string& bytes)
{
    std::ofstream(path, std::ios::binary).write(bytes.data(), std::streamsize(bytes.size()));
}

// Reads the part whole and in bands of `band_rows` through one reused image.
DeepImage read_in_bands(DeepExrReader& reader, int band_rows)
{
    const Box2i& w = reader.info().data_window;
    std::vector<uint32_t> counts;
    std::vector<std::vector<float>> floats(reader.info().channels.size());
    std::vector<std::vector<uint32_t>> uints(reader.info().channels.size());
    DeepImage band;
    for (int y = w.ymin; y <= w.ymax; y += band_rows) {
        reader.read_rows(y, std::min(w.ymax, y + band_rows - 1), band);
        for (int64_t p = 0; p < band.pixel_count(); ++p)
            counts.push_back(band.samples_in_pixel(p));
        for (int c = 0; c < band.channel_count(); ++c) {
            if (band.channels()[size_t(c)].type == PixelType::Uint)
                uints[size_t(c)].insert(uints[size_t(c)].end(), band.uints(c),
                                        band.uints(c) + band.sample_count());
            else
                floats[size_t(c)].insert(floats[size_t(c)].end(), band.floats(c),
                                         band.floats(c) + band.sample_count());
        }
    }
    DeepImage all(w, reader.info().display_window, reader.info().channels);
    all.set_sample_counts(counts.data());
    for (int c = 0; c < all.channel_count(); ++c) {
        if (all.channels()[size_t(c)].type == PixelType::Uint)
            std::copy(uints[size_t(c)].begin(), uints[size_t(c)].end(), all.uints(c));
        else
            std::copy(floats[size_t(c)].begin(), floats[size_t(c)].end(), all.floats(c));
    }
    return all;
}

bool fast_path_applies(const ExrPartInfo& info)
{
    return !info.tiled && (info.compression == "none" || info.compression == "zips");
}

// Reads every deep part of `path` through both paths and compares them.
int compare_paths(const std::string& path)
{
    int fast_parts = 0;
    for (const ExrPartInfo& part : read_exr_parts(path)) {
        if (!part.deep)
            continue;
        fast_parts += fast_path_applies(part);
        DeepImage library;
        DeepImage library_bands;
        {
            LibraryPathOnly library_only;
            DeepExrReader reader(path, part.index);
            library = reader.read_all();
            library_bands = read_in_bands(reader, 7);
        }
        DeepExrReader reader(path, part.index, 2);
        EXPECT_TRUE(same_bits(reader.read_all(), library)) << path << " part " << part.index;
        EXPECT_TRUE(same_bits(read_in_bands(reader, 7), library)) << path << " part " << part.index;
        EXPECT_TRUE(same_bits(read_in_bands(reader, 1), library)) << path << " part " << part.index;
        EXPECT_TRUE(same_bits(library_bands, library)) << path << " part " << part.index;
    }
    return fast_parts;
}

// A raw NONE chunk of one scanline with the given running counts and sample bytes.
std::string none_chunk(int y, const std::vector<uint32_t>& running, const std::string& samples,
                       uint64_t unpacked)
{
    std::string chunk(28, '\0');
    const int32_t y32 = y;
    const uint64_t table = running.size() * 4;
    const uint64_t packed = samples.size();
    std::memcpy(&chunk[0], &y32, 4);
    std::memcpy(&chunk[4], &table, 8);
    std::memcpy(&chunk[12], &packed, 8);
    std::memcpy(&chunk[20], &unpacked, 8);
    chunk.append(reinterpret_cast<const char*>(running.data()), table);
    return chunk + samples;
}

} // namespace

TEST(DeepChunkDecoder, RealFilesMatchTheLibraryBitForBit)
{
    int files = 0;
    int fast_parts = 0;
    for (const auto& entry : fs::directory_iterator(fpc_test::data_path("deep"))) {
        if (entry.path().extension() != ".exr")
            continue;
        ++files;
        fast_parts += compare_paths(entry.path().string());
    }
    EXPECT_GE(files, 10);
    EXPECT_GE(fast_parts, 10);
}

TEST(DeepChunkDecoder, WrittenImagesRoundTrip)
{
    const std::string dir = fpc_test::scratch_dir("DeepChunkDecoderRoundTrip");
    const std::vector<Channel> channels = channels_of({{"A", PixelType::Half},
                                                       {"B", PixelType::Half},
                                                       {"G", PixelType::Float},
                                                       {"R", PixelType::Half},
                                                       {"Z", PixelType::Float},
                                                       {"id", PixelType::Uint}});
    const Box2i windows[] = {{0, 0, 0, 0}, {-7, 3, 25, 40}, {100, -50, 100, -20}, {0, 0, 200, 9}};
    unsigned seed = 1;
    for (Compression compression : {Compression::None, Compression::Zips}) {
        for (const Box2i& w : windows) {
            for (uint32_t max_spp : {0u, 1u, 5u, 40u}) {
                const DeepImage image = random_image(w, channels, max_spp, seed++);
                DeepWriteOptions options;
                options.compression = compression;
                const std::string path = dir + "/rt" + std::to_string(seed) + ".exr";
                write_deep_exr(path, image, options);
                DeepExrReader reader(path);
                EXPECT_TRUE(same_bits(reader.read_all(), image)) << path;
                EXPECT_TRUE(same_bits(read_in_bands(reader, 3), image)) << path;
                LibraryPathOnly library_only;
                EXPECT_TRUE(same_bits(DeepExrReader(path).read_all(), image)) << path;
            }
        }
    }
}

TEST(DeepChunkDecoder, ChunksPastTheKeepBudgetAreReadAgain)
{
    // A band too large to keep its raw chunks between the passes reads some of them again.
    for (const char* file : {"Balls_LowResLeftView.exr", "Trunks_Stereo_multipart.exr"}) {
        const std::string path = fpc_test::data_path(std::string("deep/") + file);
        DeepImage library;
        {
            LibraryPathOnly library_only;
            library = DeepExrReader(path).read_all();
        }
        const ExrPartInfo info = read_exr_parts(path).front();
        detail::DeepChunkFormat format;
        format.xmin = info.data_window.xmin;
        format.width = info.data_window.width();
        format.zips = info.compression == "zips";
        for (const Channel& c : info.channels)
            format.types.push_back(c.type);
        for (uint64_t keep : {uint64_t(0), uint64_t(20000), uint64_t(1) << 40}) {
            Imf::MultiPartInputFile exr(path.c_str());
            Imf::DeepScanLineInputPart part(exr, 0);
            detail::DeepChunkBandReader reader(format, fs::file_size(path), 2, keep);
            const Box2i& w = info.data_window;
            std::vector<uint32_t> counts(size_t(w.area()));
            reader.read_counts(part, w.ymin, w.ymax, counts.data());
            DeepImage band(w, info.display_window, info.channels);
            band.set_sample_counts(counts.data());
            reader.read_samples(part, band);
            EXPECT_TRUE(same_bits(band, library)) << file << " keeping " << keep << " bytes";
            DeepImage other({w.xmin, w.ymin, w.xmax, w.ymin}, info.display_window, info.channels);
            EXPECT_THROW(reader.read_samples(part, other), Error);
        }
    }
}

TEST(DeepChunkDecoder, HandMadeChunksDecode)
{
    // Two pixels: 2 samples then 1; channels half "A" and uint "id". The half values include a
    // signalling NaN, which must stay signalling (Imath's conversion).
    detail::DeepChunkFormat format;
    format.xmin = 10;
    format.width = 2;
    format.types = {PixelType::Half, PixelType::Uint};
    const uint16_t halves[3] = {0x3c00, 0x7c01, 0x0001};
    const uint32_t ids[3] = {7, 8, 9};
    std::string samples(reinterpret_cast<const char*>(halves), 6);
    samples.append(reinterpret_cast<const char*>(ids), 12);
    const std::string chunk = none_chunk(5, {2, 3}, samples, 18);
    detail::DeepChunkScratch scratch;
    uint32_t counts[2] = {};
    detail::decode_chunk_counts(format, 5, chunk.data(), chunk.size(), counts, scratch);
    EXPECT_EQ(counts[0], 2u);
    EXPECT_EQ(counts[1], 1u);
    DeepImage band({10, 5, 11, 5}, {0, 0, 20, 20},
                   channels_of({{"A", PixelType::Half}, {"id", PixelType::Uint}}));
    band.set_sample_counts(counts);
    detail::decode_chunk_samples(format, 5, chunk.data(), chunk.size(), band, scratch);
    uint32_t bits[3];
    std::memcpy(bits, band.floats(0), 12);
    EXPECT_EQ(bits[0], 0x3f800000u);
    EXPECT_EQ(bits[1], 0x7f802000u);
    EXPECT_EQ(band.floats(0)[2], std::ldexp(1.0f, -24));
    EXPECT_EQ(band.uints(1)[2], 9u);
}

TEST(DeepChunkDecoder, MalformedChunksNameTheScanline)
{
    detail::DeepChunkFormat format;
    format.width = 2;
    format.types = {PixelType::Float};
    detail::DeepChunkScratch scratch;
    uint32_t counts[2];
    const auto fails = [&](const std::string& chunk, int y, const char* what) {
        try {
            detail::decode_chunk_counts(format, y, chunk.data(), chunk.size(), counts, scratch);
            DeepImage band({0, y, 1, y}, {0, y, 1, y}, channels_of({{"Z", PixelType::Float}}));
            band.set_sample_counts(counts);
            detail::decode_chunk_samples(format, y, chunk.data(), chunk.size(), band, scratch);
            ADD_FAILURE() << what << ": no error";
        } catch (const Error& e) {
            EXPECT_EQ(e.code(), ErrorCode::Corrupt) << what;
            EXPECT_EQ(std::string(e.what()).rfind(
                          "corrupt chunk at scanline " + std::to_string(y) + ": ", 0),
                      0u)
                << e.what();
        }
    };
    const std::string eight(8, '\1');
    fails(none_chunk(3, {1, 2}, eight, 8).substr(0, 20), 3, "truncated header");
    fails(none_chunk(4, {1, 2}, eight, 8), 3, "wrong scanline");
    fails(none_chunk(3, {2, 1}, eight, 8), 3, "decreasing counts");
    fails(none_chunk(3, {1, 2}, eight, 12), 3, "unpacked size not the samples'");
    fails(none_chunk(3, {1, 3}, eight, 12), 3, "sample data shorter than unpacked");
    std::string bad_sizes = none_chunk(3, {1, 2}, eight, 8);
    bad_sizes[12] = 9;
    fails(bad_sizes, 3, "sizes that do not add up");
    format.zips = true;
    std::string not_zlib = none_chunk(6, {1, 3}, eight, 12);
    fails(not_zlib, 6, "packed data that is not zlib");
}

TEST(DeepChunkDecoder, CorruptFilesGiveErrorsNeverCrashes)
{
    const std::string dir = fpc_test::scratch_dir("DeepChunkDecoderCorrupt");
    std::vector<std::string> sources;
    for (const char* f : {"11.deep.exr", "input-crop.deep.exr", "Trunks_LowResLeftView.exr"})
        sources.push_back(read_bytes(fpc_test::data_path(std::string("deep/") + f)));
    {
        DeepWriteOptions none;
        none.compression = Compression::None;
        write_deep_exr(dir + "/none.exr",
                       random_image({-3, 2, 30, 20},
                                    channels_of({{"A", PixelType::Half},
                                                 {"Z", PixelType::Float},
                                                 {"id", PixelType::Uint}}),
                                    6, 99),
                       none);
        sources.push_back(read_bytes(dir + "/none.exr"));
    }
    std::mt19937 rng(2024);
    int errors = 0;
    int reads = 0;
    for (int i = 0; i < 300; ++i) {
        std::string bytes = sources[size_t(i) % sources.size()];
        // Past the header's first bytes: mostly the chunks, where the fast path works.
        std::uniform_int_distribution<size_t> pos(bytes.size() / 8, bytes.size() - 5);
        switch (i % 5) {
        case 0: bytes.resize(pos(rng)); break;
        case 1: bytes[pos(rng)] ^= char(1 << (i % 8)); break;
        case 2:
            for (int k = 0; k < 16; ++k)
                bytes[pos(rng)] = char(rng());
            break;
        case 3: {
            const uint32_t v = uint32_t(rng());
            std::memcpy(&bytes[pos(rng)], &v, 4);
            break;
        }
        case 4: {
            const uint64_t v = rng() % 2 ? uint64_t(rng()) : ~uint64_t(rng() % 64);
            std::memcpy(&bytes[pos(rng)], &v, 8);
            break;
        }
        }
        const std::string path = dir + "/m" + std::to_string(i) + ".exr";
        write_bytes(path, bytes);
        try {
            DeepExrReader reader(path);
            const Box2i w = reader.info().data_window;
            DeepImage band;
            for (int y = w.ymin; y <= w.ymax; y += 16) {
                try {
                    reader.read_rows(y, std::min(w.ymax, y + 15), band);
                    ++reads;
                } catch (const Error&) {
                    ++errors;
                }
            }
        } catch (const Error&) {
            ++errors;
        } catch (const std::exception& e) {
            ADD_FAILURE() << path << ": not an fpc::Error: " << e.what();
        }
        fs::remove(path);
    }
    EXPECT_GT(errors, 100);
    EXPECT_GT(reads, 100);
}
