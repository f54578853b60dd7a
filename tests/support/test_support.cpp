#include "test_support.h"

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <sstream>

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

} // namespace fpc_test
