// fpc::Filter against OpenImageIO 2.4's Filter2D (linked by this test only), and user tables
// against hand-computed values.
#include "test_support.h"

#include <fpc/error.h>
#include <fpc/filter.h>

#include <OpenImageIO/filter.h>

#include <cmath>
#include <fstream>
#include <memory>

namespace {

using OIIO::Filter2D;

std::unique_ptr<Filter2D, void (*)(Filter2D*)> oiio_filter(const std::string& name, float w,
                                                           float h)
{
    return {Filter2D::create(name, w, h), Filter2D::destroy};
}

/// Offsets where a resampler evaluates kernels: a fine grid over the support and past it, the
/// exact support edges, and the tap offsets OpenImageIO's resize uses for several ratios.
std::vector<float> probe_offsets(float w)
{
    std::vector<float> xs;
    for (int i = -400; i <= 400; ++i)
        xs.push_back(float(i) * (w * 0.6f) / 400.0f);
    for (float s : {-1.0f, 1.0f}) {
        xs.push_back(s * w * 0.5f);
        xs.push_back(std::nextafter(s * w * 0.5f, 0.0f));
        xs.push_back(std::nextafter(s * w * 0.5f, s * 100.0f));
    }
    for (float ratio : {0.25f, 1.0f / 3.0f, 0.5f, 0.7f, 1.0f, 1.3f, 2.0f, 3.0f}) {
        const int radius = int(std::ceil(w / 2.0f / ratio));
        for (float frac : {0.0f, 0.25f, 0.5f, 0.75f, 0.1f})
            for (int i = 0; i <= 2 * radius; ++i)
                xs.push_back(ratio * (float(i - radius) - (frac - 0.5f)));
    }
    return xs;
}

struct Case {
    std::string name;
    float width; ///< 0: the default
};

std::vector<Case> all_cases()
{
    std::vector<Case> cases;
    for (const std::string& name : fpc::filter_names())
        for (float w : {0.0f, 0.5f, 1.0f, 1.7f, 2.0f, 3.0f, 4.5f, 6.0f, 8.0f})
            cases.push_back({name, w});
    return cases;
}

TEST(Filter, NamesAndDefaultWidthsAreOiio24s)
{
    const std::vector<std::string> names = fpc::filter_names();
    ASSERT_EQ(int(names.size()), Filter2D::num_filters());
    for (int i = 0; i < Filter2D::num_filters(); ++i) {
        const OIIO::FilterDesc& desc = Filter2D::get_filterdesc(i);
        EXPECT_EQ(names[size_t(i)], desc.name);
        EXPECT_EQ(fpc::default_filter_width(names[size_t(i)]), desc.width) << desc.name;
        const fpc::Filter f = fpc::make_filter(names[size_t(i)]);
        EXPECT_EQ(f.width(), desc.width) << desc.name;
        EXPECT_EQ(f.height(), desc.width) << desc.name;
        EXPECT_FALSE(f.explicit_size());
        EXPECT_EQ(f.name(), desc.name);
    }
}

TEST(Filter, WeightsEqualFilter2DAtManyOffsetsAndWidths)
{
    constexpr double tol = 1e-6;
    for (const Case& c : all_cases()) {
        const fpc::Filter f = fpc::make_filter(c.name, c.width);
        const float w = f.width();
        auto ref = oiio_filter(c.name, w, w);
        ASSERT_TRUE(ref) << c.name;
        EXPECT_EQ(f.separable(), ref->separable()) << c.name;
        EXPECT_EQ(f.explicit_size(), c.width > 0.0f);
        const std::vector<float> xs = probe_offsets(w);
        int checked = 0;
        for (float x : xs) {
            if (f.separable()) {
                ASSERT_NEAR(f.evaluate_x(x), ref->xfilt(x), tol)
                    << c.name << " w=" << w << " x=" << x;
                ASSERT_NEAR(f.evaluate_y(x), ref->yfilt(x), tol)
                    << c.name << " w=" << w << " y=" << x;
            }
            for (size_t j = 0; j < xs.size(); j += 37) {
                const float y = xs[j];
                ASSERT_NEAR(f.evaluate(x, y), (*ref)(x, y), tol)
                    << c.name << " w=" << w << " at (" << x << ", " << y << ")";
                ++checked;
            }
        }
        EXPECT_GT(checked, 10000);
    }
}

TEST(Filter, NonSquareSizesEqualFilter2D)
{
    for (const std::string& name : fpc::filter_names()) {
        const float w = 1.5f * fpc::default_filter_width(name), h = 0.75f * w;
        const fpc::Filter f = fpc::make_filter(name).with_size(w, h);
        EXPECT_TRUE(f.explicit_size());
        auto ref = oiio_filter(name, w, h);
        for (float x : probe_offsets(w))
            for (float y : {0.0f, 0.3f, -0.5f * h, 0.5f * h, 0.49f * h, -1.1f}) {
                ASSERT_NEAR(f.evaluate(x, y), (*ref)(x, y), 1e-6)
                    << name << " (" << x << ", " << y << ")";
                if (f.separable()) {
                    ASSERT_NEAR(f.evaluate_y(y), ref->yfilt(y), 1e-6) << name;
                }
            }
    }
}

TEST(Filter, UnknownNameListsTheValidOnes)
{
    try {
        fpc::make_filter("lanczos4");
        FAIL() << "no error";
    } catch (const fpc::Error& e) {
        EXPECT_EQ(e.code(), fpc::ErrorCode::InvalidArgument);
        const std::string message = e.what();
        EXPECT_NE(message.find("\"lanczos4\""), std::string::npos) << message;
        for (const std::string& name : fpc::filter_names())
            EXPECT_NE(message.find(name), std::string::npos) << message;
    }
    EXPECT_THROW(fpc::default_filter_width("nope"), fpc::Error);
}

TEST(Filter, BadWidthsAreRejected)
{
    EXPECT_THROW(fpc::make_filter("box", -1.0f), fpc::Error);
    EXPECT_THROW(fpc::make_filter("box", NAN), fpc::Error);
    EXPECT_THROW(fpc::make_filter("box", INFINITY), fpc::Error);
    EXPECT_THROW(fpc::make_filter("box").with_size(0.0f, 1.0f), fpc::Error);
}

TEST(Filter, DefaultFilterIsTheUnitBox)
{
    const fpc::Filter f;
    EXPECT_EQ(f.name(), "box");
    EXPECT_EQ(f.width(), 1.0f);
    EXPECT_EQ(f.evaluate(0.5f, -0.5f), 1.0f); // the edge is inside, as in OpenImageIO
    EXPECT_EQ(f.evaluate(0.51f, 0.0f), 0.0f);
}

TEST(FilterTable, SeparableTableInterpolatesLinearly)
{
    // Samples at x = -1, -0.5, 0, 0.5, 1 (width 2).
    const fpc::Filter f = fpc::make_filter_table({0.0f, 0.5f, 2.0f, 1.0f, 0.0f}, 2.0f, "mine");
    EXPECT_EQ(f.name(), "mine");
    EXPECT_TRUE(f.separable());
    EXPECT_FALSE(f.explicit_size());
    EXPECT_FLOAT_EQ(f.evaluate_x(0.0f), 2.0f);
    EXPECT_FLOAT_EQ(f.evaluate_x(-0.75f), 0.25f); // halfway from 0 to 0.5
    EXPECT_FLOAT_EQ(f.evaluate_x(0.25f), 1.5f);   // halfway from 2 to 1
    EXPECT_FLOAT_EQ(f.evaluate_x(1.0f), 0.0f);
    EXPECT_EQ(f.evaluate_x(1.01f), 0.0f);
    EXPECT_EQ(f.evaluate_x(-1.01f), 0.0f);
    EXPECT_FLOAT_EQ(f.evaluate(0.25f, -0.75f), 1.5f * 0.25f);
    // Stretched to width 4 the sample at x = 0.5 moves to x = 1.
    EXPECT_FLOAT_EQ(f.with_size(4.0f, 4.0f).evaluate_y(1.0f), 1.0f);
}

TEST(FilterTable, TriangleTableEqualsOiioTriangle)
{
    const fpc::Filter f = fpc::make_filter_table({0.0f, 1.0f, 0.0f}, 3.0f);
    auto ref = oiio_filter("triangle", 3.0f, 3.0f);
    for (float x : probe_offsets(3.0f))
        ASSERT_NEAR(f.evaluate_x(x), ref->xfilt(x), 1e-6) << x;
}

TEST(FilterTable, TwoDimensionalTableIsBilinear)
{
    // 3 columns x 2 rows over [-1, 1] x [-0.5, 0.5]: row 0 at y = -0.5, row 1 at y = 0.5.
    const fpc::Filter f =
        fpc::make_filter_table_2d({0.0f, 1.0f, 0.0f, 2.0f, 4.0f, 2.0f}, 3, 2, 2.0f, 1.0f);
    EXPECT_FALSE(f.separable());
    EXPECT_FLOAT_EQ(f.evaluate(0.0f, -0.5f), 1.0f);
    EXPECT_FLOAT_EQ(f.evaluate(0.0f, 0.5f), 4.0f);
    EXPECT_FLOAT_EQ(f.evaluate(0.0f, 0.0f), 2.5f);                  // (1 + 4) / 2
    EXPECT_FLOAT_EQ(f.evaluate(-0.5f, 0.0f), (0.5f + 3.0f) / 2.0f); // rows give 0.5 and 3
    EXPECT_EQ(f.evaluate(0.0f, 0.6f), 0.0f);
    EXPECT_EQ(f.evaluate(1.1f, 0.0f), 0.0f);
}

TEST(FilterTable, BadTablesAreRejected)
{
    EXPECT_THROW(fpc::make_filter_table({1.0f}, 1.0f), fpc::Error);
    EXPECT_THROW(fpc::make_filter_table({0.0f, 0.0f}, 1.0f), fpc::Error);
    EXPECT_THROW(fpc::make_filter_table({1.0f, NAN}, 1.0f), fpc::Error);
    EXPECT_THROW(fpc::make_filter_table({1.0f, 1.0f}, 0.0f), fpc::Error);
    EXPECT_THROW(fpc::make_filter_table_2d({1.0f, 1.0f, 1.0f}, 2, 2, 1.0f, 1.0f), fpc::Error);
}

std::string write_file(const std::string& dir, const std::string& name, const std::string& text)
{
    const std::string path = dir + "/" + name;
    std::ofstream(path) << text;
    return path;
}

TEST(FilterFile, SeparableAnd2DFilesLoad)
{
    const std::string dir = fpc_test::scratch_dir("filter_file_load");
    const fpc::Filter sep = fpc::load_filter_table(
        write_file(dir, "tri.txt", "# a triangle\nfpc-filter 1\nseparable 2 # width\n0 1\n0\n"));
    EXPECT_EQ(sep.name(), "tri.txt");
    EXPECT_TRUE(sep.separable());
    EXPECT_FLOAT_EQ(sep.evaluate_x(0.5f), 0.5f);
    const fpc::Filter two = fpc::load_filter_table(
        write_file(dir, "plus.txt", "fpc-filter 1\n2d 3 3 3 3\n0 1 0\n1 2 1\n0 1 0\n"));
    EXPECT_FALSE(two.separable());
    EXPECT_EQ(two.width(), 3.0f);
    EXPECT_FLOAT_EQ(two.evaluate(0.0f, 0.0f), 2.0f);
    EXPECT_FLOAT_EQ(two.evaluate(0.0f, 1.5f), 1.0f);
    EXPECT_FLOAT_EQ(two.evaluate(0.75f, 0.0f), 1.5f); // halfway from 2 to 1
}

void expect_file_error(const std::string& path, fpc::ErrorCode code, const std::string& needle)
{
    try {
        fpc::load_filter_table(path);
        ADD_FAILURE() << "no error for " << path;
    } catch (const fpc::Error& e) {
        EXPECT_EQ(e.code(), code) << e.what();
        const std::string message = e.what();
        EXPECT_NE(message.find("\"" + path + "\""), std::string::npos) << message;
        EXPECT_NE(message.find(needle), std::string::npos) << message;
    }
}

TEST(FilterFile, MalformedFilesNameFileAndLine)
{
    const std::string dir = fpc_test::scratch_dir("filter_file_bad");
    expect_file_error(dir + "/missing.txt", fpc::ErrorCode::Io, "cannot open");
    expect_file_error(write_file(dir, "magic.txt", "filter 1\n"), fpc::ErrorCode::InvalidArgument,
                      "line 1");
    expect_file_error(write_file(dir, "version.txt", "fpc-filter 2\nseparable 1 1 1\n"),
                      fpc::ErrorCode::InvalidArgument, "version");
    expect_file_error(write_file(dir, "kind.txt", "fpc-filter 1\n\nround 1 1 1\n"),
                      fpc::ErrorCode::InvalidArgument, "line 3");
    expect_file_error(write_file(dir, "value.txt", "fpc-filter 1\nseparable 2\n0 1\n0 x\n"),
                      fpc::ErrorCode::InvalidArgument, "line 4");
    expect_file_error(write_file(dir, "count.txt", "fpc-filter 1\n2d 3 3 1 1\n1 2 3\n"),
                      fpc::ErrorCode::InvalidArgument, "columns * rows");
    expect_file_error(write_file(dir, "short.txt", "fpc-filter 1\nseparable\n"),
                      fpc::ErrorCode::InvalidArgument, "end of the file");
    expect_file_error(write_file(dir, "zeros.txt", "fpc-filter 1\nseparable 1 0 0 0\n"),
                      fpc::ErrorCode::InvalidArgument, "all 0");
}

} // namespace
