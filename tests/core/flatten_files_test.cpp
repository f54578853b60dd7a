// Flatten of every real deep EXR in tests/data/deep: equals the reference everywhere, and equals
// stock oiiotool's flatten (tests/data/deep/ref) where oiiotool is right (SPEC.md section 8).
#include "test_support.h"

#include <fpc/exr_reader.h>
#include <fpc/exr_writer.h>
#include <fpc/flatten.h>
#include <fpc/flatten_file.h>

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numeric>
#include <ostream>
#include <string>
#include <vector>

using namespace fpc;

namespace {

struct RealFile {
    const char* file;
    int part;
    const char* oiio_ref; ///< oiiotool's flatten, or nullptr when there is none
    int ref_part;
    std::vector<std::string> oiio_right; ///< channels where oiiotool follows the spec
};

std::vector<RealFile> real_files()
{
    const std::vector<std::string> rgba = {"R", "G", "B", "A"};
    return {
        {"11.deep.exr", 0, "11.deep.flat.exr", 0, rgba},
        {"Balls_LowResLeftView.exr", 0, "Balls_LowResLeftView.flat.exr", 0, rgba},
        {"Trunks_LowResLeftView.exr", 0, "Trunks_LowResLeftView.flat.exr", 0, rgba},
        {"Trunks_Stereo_multipart.exr", 0, "Trunks_Stereo_multipart.flat.exr", 0, rgba},
        {"Trunks_Stereo_multipart.exr", 1, "Trunks_Stereo_multipart.flat.exr", 1, rgba},
        {"deepResampleRGBError.exr", 0, "deepResampleRGBError.flat.exr", 0, rgba},
        {"deepalpha_tiled.exr", 0, "deepalpha_tiled.flat.exr", 0, {"A"}},
        // RA/GA/BA: oiiotool composites R, G, B with A instead of RA, GA, BA; A is still right.
        {"input-crop.deep.exr", 0, "input-crop.deep.flat.exr", 0, {"A"}},
        {"multivariate.deep.exr", 0, "multivariate.deep.flat.exr", 0, rgba},
        {"representativeDeepImage.exr", 0, "representativeDeepImage.flat.exr", 0, rgba},
        {"tinydeep.exr", 0, "tinydeep.flat.exr", 0, {"A"}},
    };
}

/// Names the file in test logs instead of printing the parameter's bytes.
void PrintTo(const RealFile& f, std::ostream* os)
{
    *os << f.file << " part " << f.part;
}

std::string label(const RealFile& f)
{
    return std::string(f.file) + " part " + std::to_string(f.part);
}

/// Pixels where oiiotool's stored-order composite is not the spec's: samples out of order,
/// coincident samples (the spec merges them) or overlapping volumes (the spec splits them).
std::vector<uint8_t> pixels_oiiotool_gets_wrong(const DeepImage& deep)
{
    std::vector<uint8_t> wrong(size_t(deep.pixel_count()), 0);
    const int z = deep.find_channel("Z");
    const int zb = deep.find_channel("ZBack");
    for (int64_t p = 0; p < deep.pixel_count(); ++p) {
        const uint64_t first = deep.offsets()[p];
        for (uint64_t i = first + 1; i < deep.offsets()[p + 1]; ++i) {
            const float z0 = deep.floats(z)[i - 1], z1 = deep.floats(z)[i];
            const float back0 = zb >= 0 ? std::max(z0, deep.floats(zb)[i - 1]) : z0;
            if (z1 <= z0 || z1 < back0)
                wrong[size_t(p)] = 1;
        }
    }
    return wrong;
}

class RealFiles : public ::testing::TestWithParam<RealFile> {};

} // namespace

TEST_P(RealFiles, FlattenEqualsReference)
{
    const RealFile& f = GetParam();
    const std::string path = fpc_test::data_path(std::string("deep/") + f.file);
    FlattenFileOptions options;
    options.part = f.part;
    options.band_samples = 4096; // many bands, to exercise streaming
    const FlattenFileResult result = flatten_exr_file(path, options, Exec{Backend::Cpu, 2});
    const DeepImage deep = DeepExrReader(path, f.part).read_all();
    EXPECT_TRUE(fpc_test::flat_near(result.image, fpc_test::reference_of(deep), {1e-5, 1e-5}))
        << label(f);
}

TEST_P(RealFiles, RgbaEqualsOiiotoolWhereOiiotoolIsRight)
{
    const RealFile& f = GetParam();
    const std::string path = fpc_test::data_path(std::string("deep/") + f.file);
    const DeepImage deep = DeepExrReader(path, f.part).read_all();
    FlatImage ours = make_flat_image(deep);
    flatten(ours, deep, {}, Exec{Backend::Cpu, 2});
    const FlatImage oiio =
        read_flat_exr(fpc_test::data_path(std::string("deep/ref/") + f.oiio_ref), f.ref_part);
    const std::vector<uint8_t> skip = pixels_oiiotool_gets_wrong(deep);
    const int64_t skipped = std::accumulate(skip.begin(), skip.end(), int64_t(0));
    ASSERT_LE(skipped, deep.pixel_count() / 20) << "too few pixels left to compare";

    int64_t compared = 0, mismatches = 0;
    std::string report;
    for (const std::string& name : f.oiio_right) {
        const int oc = ours.find_channel(name), rc = oiio.find_channel(name);
        ASSERT_GE(oc, 0) << name;
        ASSERT_GE(rc, 0) << name;
        // Some references were written as half: allow half rounding there, float rounding else.
        const bool half = oiio.channels()[rc].type == PixelType::Half;
        const double rel = half ? 1e-3 : 1e-5, abs = half ? 1e-4 : 1e-6;
        const Box2i& w = deep.data_window();
        for (int y = w.ymin; y <= w.ymax; ++y) {
            for (int x = w.xmin; x <= w.xmax; ++x) {
                const int64_t p = deep.pixel_index(x, y);
                if (skip[size_t(p)] || !oiio.data_window().contains(x, y))
                    continue;
                const double a = ours.floats(oc)[ours.pixel_index(x, y)];
                const double b = oiio.floats(rc)[oiio.pixel_index(x, y)];
                ++compared;
                if (std::fabs(a - b) > abs + rel * std::fabs(b) && mismatches++ < 5)
                    report += "\n  (" + std::to_string(x) + ", " + std::to_string(y) + ") \"" +
                              name + "\": oiiotool " + std::to_string(b) + " fpc " +
                              std::to_string(a);
            }
        }
    }
    EXPECT_GT(compared, 0);
    EXPECT_EQ(mismatches, 0) << label(f) << report;
}

INSTANTIATE_TEST_SUITE_P(Data, RealFiles, ::testing::ValuesIn(real_files()),
                         [](const ::testing::TestParamInfo<RealFile>& file) {
                             std::string name = file.param.file;
                             name = name.substr(0, name.find('.'));
                             std::replace(name.begin(), name.end(), '-', '_');
                             return name + "_part" + std::to_string(file.param.part);
                         });
