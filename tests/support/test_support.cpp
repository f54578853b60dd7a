#include "test_support.h"

#include <fpc/flatten.h>
#include <fpc/flatten_reference.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <sstream>
#include <stdexcept>

namespace fpc_test {

std::string data_path(const std::string& relative)
{
    const char* env = std::getenv("FPC_TEST_DATA");
    const std::string root = env && *env ? env : FPC_TEST_DATA_DIR;
    return root + "/" + relative;
}

std::string scratch_dir(const std::string& name)
{
    const std::filesystem::path dir = std::filesystem::current_path() / "scratch" / name;
    std::filesystem::remove_all(dir);
    std::filesystem::create_directories(dir);
    return dir.string();
}

std::string test_dir()
{
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    std::string name = std::string(info->test_suite_name()) + "." + info->name();
    std::replace(name.begin(), name.end(), '/', '_');
    return scratch_dir(name);
}

namespace {

bool values_match(double got, double ref, Tolerance tol)
{
    if (std::isnan(ref) || std::isnan(got))
        return std::isnan(ref) && std::isnan(got);
    if (std::isinf(ref) || std::isinf(got))
        return got == ref;
    return std::fabs(got - ref) <= tol.abs + tol.rel * std::fabs(ref);
}

} // namespace

::testing::AssertionResult flat_near(const fpc::FlatImage& got, const fpc::FlatImage& ref,
                                     Tolerance tol, const std::vector<std::string>& channels)
{
    if (!got.data_window().contains(ref.data_window()))
        return ::testing::AssertionFailure()
               << "data window of the result does not contain the reference's";
    std::ostringstream report;
    int64_t mismatches = 0;
    double worst = 0.0;
    const fpc::Box2i& w = ref.data_window();
    for (int rc = 0; rc < ref.channel_count(); ++rc) {
        const fpc::Channel& rch = ref.channels()[rc];
        if (!channels.empty() &&
            std::find(channels.begin(), channels.end(), rch.name) == channels.end())
            continue;
        const int gc = got.find_channel(rch.name);
        if (gc < 0)
            return ::testing::AssertionFailure() << "result has no channel \"" << rch.name << "\"";
        const bool uints = rch.type == fpc::PixelType::Uint;
        for (int y = w.ymin; y <= w.ymax; ++y) {
            for (int x = w.xmin; x <= w.xmax; ++x) {
                const int64_t rp = ref.pixel_index(x, y);
                const int64_t gp = got.pixel_index(x, y);
                const double r = uints ? double(ref.uints(rc)[rp]) : double(ref.floats(rc)[rp]);
                const double g = uints ? double(got.uints(gc)[gp]) : double(got.floats(gc)[gp]);
                if (values_match(g, r, uints ? Tolerance{} : tol))
                    continue;
                worst = std::max(worst, std::fabs(g - r));
                if (mismatches++ < 8)
                    report << "\n  pixel (" << x << ", " << y << ") channel \"" << rch.name
                           << "\": ref " << r << " got " << g << " (diff " << (g - r) << ")";
            }
        }
    }
    if (mismatches == 0)
        return ::testing::AssertionSuccess();
    return ::testing::AssertionFailure()
           << mismatches << " values differ (tolerance abs " << tol.abs << " rel " << tol.rel
           << ", worst " << worst << "):" << report.str();
}

::testing::AssertionResult deep_near(const fpc::DeepImage& got, const fpc::DeepImage& ref,
                                     Tolerance tol)
{
    if (!(got.data_window() == ref.data_window()))
        return ::testing::AssertionFailure() << "data windows differ";
    if (got.channel_count() != ref.channel_count())
        return ::testing::AssertionFailure() << "channel counts differ";
    for (int c = 0; c < ref.channel_count(); ++c)
        if (got.channels()[c].name != ref.channels()[c].name)
            return ::testing::AssertionFailure()
                   << "channel " << c << " is \"" << got.channels()[c].name << "\", expected \""
                   << ref.channels()[c].name << "\"";
    const fpc::Box2i& w = ref.data_window();
    for (int64_t p = 0; p < ref.pixel_count(); ++p)
        if (got.samples_in_pixel(p) != ref.samples_in_pixel(p))
            return ::testing::AssertionFailure()
                   << "pixel (" << w.xmin + p % w.width() << ", " << w.ymin + p / w.width()
                   << ") has " << got.samples_in_pixel(p) << " samples, expected "
                   << ref.samples_in_pixel(p);
    std::ostringstream report;
    int64_t mismatches = 0;
    for (int64_t p = 0; p < ref.pixel_count(); ++p) {
        for (uint32_t k = 0; k < ref.samples_in_pixel(p); ++k) {
            const uint64_t i = ref.offsets()[p] + k;
            for (int c = 0; c < ref.channel_count(); ++c) {
                const fpc::Channel& ch = ref.channels()[c];
                const bool uints = ch.type == fpc::PixelType::Uint;
                const bool exact =
                    uints || ch.role == fpc::ChannelRole::Z || ch.role == fpc::ChannelRole::ZBack;
                const double r = uints ? double(ref.uints(c)[i]) : double(ref.floats(c)[i]);
                const double g = uints ? double(got.uints(c)[i]) : double(got.floats(c)[i]);
                if (values_match(g, r, exact ? Tolerance{} : tol))
                    continue;
                if (mismatches++ < 8)
                    report << "\n  pixel (" << w.xmin + p % w.width() << ", "
                           << w.ymin + p / w.width() << ") sample " << k << " channel \"" << ch.name
                           << "\": ref " << r << " got " << g;
            }
        }
    }
    if (mismatches == 0)
        return ::testing::AssertionSuccess();
    return ::testing::AssertionFailure() << mismatches << " values differ:" << report.str();
}

void multiply_by_matrix(fpc::FlatImage& image, const std::array<double, 9>& m,
                        const std::array<std::string, 3>& rgb)
{
    float* c[3];
    for (size_t k = 0; k < 3; ++k) {
        const int index = image.find_channel(rgb[k]);
        if (index < 0)
            throw std::runtime_error("multiply_by_matrix: no channel " + rgb[k]);
        c[k] = image.floats(index);
    }
    for (int64_t p = 0; p < image.pixel_count(); ++p) {
        const double in[3] = {c[0][p], c[1][p], c[2][p]};
        for (size_t r = 0; r < 3; ++r)
            c[r][p] = float(m[3 * r] * in[0] + m[3 * r + 1] * in[1] + m[3 * r + 2] * in[2]);
    }
}

fpc::FlatImage reference_of(const fpc::DeepImage& deep, const fpc::FlattenOptions& options)
{
    fpc::FlatImage flat = fpc::make_flat_image(deep, options);
    fpc::flatten_reference(flat, deep, options);
    return flat;
}

fpc::DeepImage make_deep(const std::vector<fpc::ChannelSpec>& specs,
                         const std::vector<PixelSamples>& pixels, int xmin)
{
    const fpc::Box2i window{xmin, 0, xmin + int(pixels.size()) - 1, 0};
    fpc::DeepImage image(window, window, fpc::make_channel_table(specs));
    std::vector<uint32_t> counts;
    for (const PixelSamples& p : pixels)
        counts.push_back(uint32_t(p.size()));
    image.set_sample_counts(counts.data());
    for (size_t p = 0; p < pixels.size(); ++p) {
        for (size_t s = 0; s < pixels[p].size(); ++s) {
            const SampleValues& values = pixels[p][s];
            EXPECT_EQ(values.size(), specs.size()) << "pixel " << p << " sample " << s;
            const uint64_t i = image.offsets()[p] + s;
            for (size_t c = 0; c < specs.size(); ++c) {
                if (specs[c].type == fpc::PixelType::Uint)
                    image.uints(int(c))[i] = uint32_t(values[c]);
                else
                    image.floats(int(c))[i] = float(values[c]);
            }
        }
    }
    return image;
}

/// Rows [y0, y1] of an image as a band of its own.
fpc::DeepImage band_of(const fpc::DeepImage& image, int y0, int y1)
{
    const fpc::Box2i& w = image.data_window();
    const fpc::Box2i rows{w.xmin, y0, w.xmax, y1};
    fpc::DeepImage band(rows, image.display_window(), image.channels());
    const int64_t first_pixel = image.pixel_index(w.xmin, y0);
    std::vector<uint32_t> counts(size_t(rows.area()));
    for (size_t p = 0; p < counts.size(); ++p)
        counts[p] = image.samples_in_pixel(first_pixel + int64_t(p));
    band.set_sample_counts(counts.data());
    const uint64_t first = image.offsets()[first_pixel];
    for (int c = 0; c < image.channel_count(); ++c) {
        if (image.channels()[c].type == fpc::PixelType::Uint)
            std::copy_n(image.uints(c) + first, band.sample_count(), band.uints(c));
        else
            std::copy_n(image.floats(c) + first, band.sample_count(), band.floats(c));
    }
    return band;
}

namespace {

/// The channels `from` of `image` (their specs `kept`), with another display window.
fpc::DeepImage copy_channels(const fpc::DeepImage& image, const fpc::Box2i& display,
                             const std::vector<fpc::ChannelSpec>& kept,
                             const std::vector<int>& from)
{
    fpc::DeepImage out(image.data_window(), display, fpc::make_channel_table(kept));
    std::vector<uint32_t> counts(size_t(image.pixel_count()));
    for (int64_t p = 0; p < image.pixel_count(); ++p)
        counts[size_t(p)] = image.samples_in_pixel(p);
    out.set_sample_counts(counts.data());
    const size_t n = image.sample_count();
    for (size_t k = 0; k < from.size(); ++k) {
        if (kept[k].type == fpc::PixelType::Uint)
            std::memcpy(out.uints(int(k)), image.uints(from[k]), n * sizeof(uint32_t));
        else
            std::memcpy(out.floats(int(k)), image.floats(from[k]), n * sizeof(float));
    }
    return out;
}

/// The channels of `image` that `keep` accepts, with another display window.
template <class Keep>
fpc::DeepImage copy_channels_if(const fpc::DeepImage& image, const fpc::Box2i& display, Keep keep)
{
    std::vector<fpc::ChannelSpec> kept;
    std::vector<int> from;
    for (int c = 0; c < image.channel_count(); ++c) {
        const fpc::Channel& ch = image.channels()[size_t(c)];
        if (keep(ch)) {
            kept.push_back({ch.name, ch.type});
            from.push_back(c);
        }
    }
    return copy_channels(image, display, kept, from);
}

} // namespace

fpc::DeepImage with_display(const fpc::DeepImage& image, const fpc::Box2i& display)
{
    fpc::DeepImage out = copy_channels_if(image, display, [](const fpc::Channel&) { return true; });
    out.set_state(image.state());
    return out;
}

fpc::DeepImage without_depth(const fpc::DeepImage& image, const fpc::Box2i& display)
{
    return copy_channels_if(image, display, [](const fpc::Channel& ch) {
        return ch.role != fpc::ChannelRole::Z && ch.role != fpc::ChannelRole::ZBack;
    });
}

} // namespace fpc_test
