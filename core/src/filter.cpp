// Filter kernels. The formulas, and the float operations and edge comparisons that evaluate
// them, follow OpenImageIO 2.4's Filter2D (libutil/filter.cpp) so that weights agree with it to
// float rounding: a tap that lands exactly on the edge of the support must be in or out as it
// is there (gaussian's `< 1` against box's `<= w/2`).
#include <fpc/error.h>
#include <fpc/filter.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <sstream>

FPC_NAMESPACE_BEGIN

struct Filter::Table {
    std::vector<float> values;
    int columns = 0;
    int rows = 1; ///< 1 for a separable (1D) table
};

namespace {

constexpr float k_pi = float(M_PI);

struct NamedFilter {
    const char* name;
    float width; ///< OpenImageIO 2.4's default (FilterDesc) width
    Filter::Shape shape;
    float a; ///< Cubic's parameter
};

// OpenImageIO 2.4's Filter2D list, in its order.
constexpr NamedFilter k_named[] = {
    {"box", 1, Filter::Shape::Box, 0},
    {"triangle", 2, Filter::Shape::Triangle, 0},
    {"gaussian", 3, Filter::Shape::Gaussian, 0},
    {"sharp-gaussian", 2, Filter::Shape::SharpGaussian, 0},
    {"catmull-rom", 4, Filter::Shape::CatmullRom, 0},
    {"blackman-harris", 3, Filter::Shape::BlackmanHarris, 0},
    {"sinc", 4, Filter::Shape::Sinc, 0},
    {"lanczos3", 6, Filter::Shape::Lanczos3, 0},
    {"radial-lanczos3", 6, Filter::Shape::RadialLanczos3, 0},
    {"nuke-lanczos6", 6, Filter::Shape::Lanczos3, 0},
    {"mitchell", 4, Filter::Shape::Mitchell, 0},
    {"bspline", 4, Filter::Shape::BSpline, 0},
    {"disk", 1, Filter::Shape::Disk, 0},
    {"cubic", 4, Filter::Shape::Cubic, 0.0f},
    {"keys", 4, Filter::Shape::Cubic, -0.5f},
    {"simon", 4, Filter::Shape::Cubic, -0.75f},
    {"rifman", 4, Filter::Shape::Cubic, -1.0f},
};

const NamedFilter& find_named(std::string_view name)
{
    for (const NamedFilter& f : k_named)
        if (name == f.name)
            return f;
    std::string valid;
    for (const NamedFilter& f : k_named)
        valid += std::string(valid.empty() ? "" : ", ") + f.name;
    throw Error(ErrorCode::InvalidArgument,
                "unknown filter \"" + std::string(name) + "\" (valid filters: " + valid + ")");
}

void check_size(float size, const char* what)
{
    if (!std::isfinite(size) || size <= 0.0f)
        throw Error(ErrorCode::InvalidArgument, std::string("filter ") + what + " " +
                                                    std::to_string(size) +
                                                    " must be finite and greater than 0");
}

/// The factor from an offset in output pixels to the shape's own coordinate, as OpenImageIO
/// computes it (in float, from the full support).
float shape_scale(Filter::Shape shape, float size)
{
    switch (shape) {
    case Filter::Shape::Triangle:
    case Filter::Shape::Gaussian:
    case Filter::Shape::SharpGaussian:
    case Filter::Shape::BlackmanHarris:
    case Filter::Shape::Mitchell:
    case Filter::Shape::Cubic: return 2.0f / size;
    case Filter::Shape::CatmullRom:
    case Filter::Shape::BSpline: return 4.0f / size;
    case Filter::Shape::Lanczos3:
    case Filter::Shape::RadialLanczos3: return 6.0f / size;
    default: return 1.0f;
    }
}

float triangle(float t)
{
    t = std::fabs(t);
    return t < 1.0f ? 1.0f - t : 0.0f;
}

/// exp(x) as OpenImageIO's gaussian evaluates it (fmath.h fast_exp: 2^(x / ln 2) by range
/// reduction and a degree-5 polynomial). It differs from std::exp by up to about 1e-5 relative,
/// more than the 1e-6 that weights must agree to.
float oiio_fast_exp(float x)
{
    float y = x * float(1.0 / M_LN2);
    y = std::clamp(y, -126.0f, 126.0f);
    const int m = int(y);
    float f = y - float(m);
    f = 1.0f - (1.0f - f);
    float r = 1.33336498402e-3f;
    for (float c :
         {9.810352697968e-3f, 5.551834031939e-2f, 0.2401793301105f, 0.693144857883f, 1.0f})
        r = f * r + c;
    uint32_t bits = 0;
    std::memcpy(&bits, &r, sizeof bits);
    bits += uint32_t(m) << 23; // times 2^m, in the exponent
    std::memcpy(&r, &bits, sizeof r);
    return r;
}

float gaussian(float t, float k)
{
    t = std::fabs(t);
    return t < 1.0f ? oiio_fast_exp(-k * (t * t)) : 0.0f;
}

float catmull_rom(float t)
{
    t = std::fabs(t);
    const float t2 = t * t;
    const float t3 = t * t2;
    if (t >= 2.0f)
        return 0.0f;
    return t < 1.0f ? 3.0f * t3 - 5.0f * t2 + 2.0f : -t3 + 5.0f * t2 - 8.0f * t + 4.0f;
}

float blackman_harris(float t)
{
    if (t < -1.0f || t > 1.0f)
        return 0.0f;
    // The classic window is over [0, 1]; cos(4 pi x) and cos(6 pi x) from cos(2 pi x) by the
    // double- and triple-angle identities, as OpenImageIO evaluates it.
    const float x = (t + 1.0f) * 0.5f;
    const float c2 = std::cos(2.0f * k_pi * x);
    const float c4 = 2.0f * c2 * c2 - 1.0f;
    const float c6 = c2 * (2.0f * c4 - 1.0f);
    return 0.35875f + -0.48829f * c2 + 0.14128f * c4 + -0.01168f * c6;
}

float sinc(float x, float radius)
{
    x = std::fabs(x);
    if (x > radius)
        return 0.0f;
    return x < 0.0001f ? 1.0f : std::sin(k_pi * x) / (k_pi * x);
}

float lanczos3(float t)
{
    constexpr float a = 3.0f;
    constexpr float a_inv = 1.0f / a;
    t = std::fabs(t);
    if (t > a)
        return 0.0f;
    if (t < 0.0001f)
        return 1.0f;
    // sin(pi t) from sin(pi t / 3) by the triple-angle identity, as OpenImageIO does. The sine
    // in double, rounded once: the correctly rounded sinf, which the CUDA 2D gather
    // (cuda/filter_kernel_pvt.cuh) computes the same way (its sinf may differ by an ulp, and the
    // normalisation of a narrow radial-lanczos3 amplifies that).
    const float s1 = float(std::sin(double(t * a_inv * k_pi)));
    const float s3 = (-4.0f * s1 * s1 + 3.0f) * s1;
    return a / (t * t * (k_pi * k_pi)) * s1 * s3;
}

float mitchell(float t)
{
    t = std::fabs(t);
    if (t > 1.0f)
        return 0.0f;
    const float x = t * 2.0f; // the paper's kernel spans [-2, 2]
    const float x2 = x * x;
    constexpr float b = 1.0f / 3.0f;
    constexpr float c = 1.0f / 3.0f;
    constexpr float sixth = 1.0f / 6.0f;
    if (x >= 1.0f)
        return ((-b - 6.0f * c) * x * x2 + (6.0f * b + 30.0f * c) * x2 +
                (-12.0f * b - 48.0f * c) * x + (8.0f * b + 24.0f * c)) *
               sixth;
    return ((12.0f - 9.0f * b - 6.0f * c) * x * x2 + (-18.0f + 12.0f * b + 6.0f * c) * x2 +
            (6.0f - 2.0f * b)) *
           sixth;
}

float bspline(float t)
{
    const auto b0 = [](float u) { return u * u * u / 6.0f; };
    const auto b1 = [](float u) { return 0.5f * u * (u * (1.0f - u) + 1.0f) + 1.0f / 6.0f; };
    t = std::fabs(t);
    if (t <= 1.0f)
        return b1(1.0f - t);
    return t < 2.0f ? b0(2.0f - t) : 0.0f;
}

float cubic(float t, float a)
{
    t = std::fabs(t);
    if (t > 1.0f)
        return 0.0f;
    const float x = t * 2.0f; // the family spans [-2, 2]
    if (x >= 1.0f)
        return a * (x * (x * (x - 5.0f) + 8.0f) - 4.0f);
    return x * x * ((a + 2.0f) * x - (a + 3.0f)) + 1.0f;
}

/// Linear interpolation of `count` samples spread over [-size/2, size/2], 0 outside.
float table_position(float x, float size, int count, int& index)
{
    const float pos = (x / size + 0.5f) * float(count - 1);
    if (!(pos >= 0.0f && pos <= float(count - 1))) {
        index = -1;
        return 0.0f;
    }
    index = std::min(int(pos), count - 2);
    return pos - float(index);
}

void check_table(const std::vector<float>& values, float width, float height)
{
    check_size(width, "width");
    check_size(height, "height");
    bool any = false;
    for (float v : values) {
        if (!std::isfinite(v))
            throw Error(ErrorCode::InvalidArgument,
                        "filter table value " + std::to_string(v) + " is not finite");
        any = any || v != 0.0f;
    }
    if (!any)
        throw Error(ErrorCode::InvalidArgument, "filter table values are all 0");
}

} // namespace

Filter::Filter()
{
    set_size(1.0f, 1.0f);
}

bool Filter::separable() const
{
    return m_shape != Shape::RadialLanczos3 && m_shape != Shape::Disk && m_shape != Shape::Table2D;
}

void Filter::set_size(float width, float height)
{
    m_width = width;
    m_height = height;
    m_xscale = shape_scale(m_shape, width);
    m_yscale = shape_scale(m_shape, height);
}

float Filter::evaluate_1d(float x, float size, float scale) const
{
    const float t = x * scale;
    switch (m_shape) {
    case Shape::Box: return std::fabs(x) <= size * 0.5f ? 1.0f : 0.0f;
    case Shape::Triangle: return triangle(t);
    case Shape::Gaussian: return gaussian(t, 2.0f);
    case Shape::SharpGaussian: return gaussian(t, 4.0f);
    case Shape::CatmullRom: return catmull_rom(t);
    case Shape::BlackmanHarris: return blackman_harris(t);
    case Shape::Sinc: return sinc(x, size / 2.0f);
    case Shape::Lanczos3: return lanczos3(t);
    case Shape::Mitchell: return mitchell(t);
    case Shape::BSpline: return bspline(t);
    case Shape::Cubic: return cubic(t, m_a);
    case Shape::Table1D: {
        int i = 0;
        const float f = table_position(x, size, m_table->columns, i);
        if (i < 0)
            return 0.0f;
        const float* v = m_table->values.data();
        return v[i] + f * (v[i + 1] - v[i]);
    }
    default: return 0.0f; // not separable: evaluate() handles them
    }
}

float Filter::evaluate_x(float x) const
{
    return evaluate_1d(x, m_width, m_xscale);
}

float Filter::evaluate_y(float y) const
{
    return evaluate_1d(y, m_height, m_yscale);
}

float Filter::evaluate(float x, float y) const
{
    switch (m_shape) {
    case Shape::Box:
        return std::fabs(x) <= m_width * 0.5f && std::fabs(y) <= m_height * 0.5f ? 1.0f : 0.0f;
    case Shape::RadialLanczos3: {
        x *= m_xscale;
        y *= m_yscale;
        return lanczos3(std::sqrt(x * x + y * y));
    }
    case Shape::Disk: {
        x /= m_width * 0.5f;
        y /= m_height * 0.5f;
        return x * x + y * y < 1.0f ? 1.0f : 0.0f;
    }
    case Shape::Table2D: {
        int i = 0, j = 0;
        const float fx = table_position(x, m_width, m_table->columns, i);
        const float fy = table_position(y, m_height, m_table->rows, j);
        if (i < 0 || j < 0)
            return 0.0f;
        const float* r0 = m_table->values.data() + size_t(j) * size_t(m_table->columns);
        const float* r1 = r0 + m_table->columns;
        const float top = r0[i] + fx * (r0[i + 1] - r0[i]);
        const float bottom = r1[i] + fx * (r1[i + 1] - r1[i]);
        return top + fy * (bottom - top);
    }
    default: return evaluate_x(x) * evaluate_y(y);
    }
}

const std::vector<float>& Filter::table_values() const
{
    static const std::vector<float> none;
    return m_table ? m_table->values : none;
}

int Filter::table_columns() const
{
    return m_table ? m_table->columns : 0;
}

Filter Filter::with_size(float width, float height) const
{
    check_size(width, "width");
    check_size(height, "height");
    Filter f = *this;
    f.set_size(width, height);
    f.m_explicit_size = true;
    return f;
}

std::vector<std::string> filter_names()
{
    std::vector<std::string> names;
    for (const NamedFilter& f : k_named)
        names.emplace_back(f.name);
    return names;
}

float default_filter_width(std::string_view name)
{
    return find_named(name).width;
}

Filter make_filter(std::string_view name, float width)
{
    const NamedFilter& named = find_named(name);
    if (width != 0.0f)
        check_size(width, "width");
    Filter f;
    f.m_name = named.name;
    f.m_shape = named.shape;
    f.m_a = named.a;
    f.m_explicit_size = width > 0.0f;
    const float size = width > 0.0f ? width : named.width;
    f.set_size(size, size);
    return f;
}

Filter make_filter_table(std::vector<float> values, float width, std::string name)
{
    if (values.size() < 2)
        throw Error(ErrorCode::InvalidArgument,
                    "a separable filter table needs at least 2 values, got " +
                        std::to_string(values.size()));
    check_table(values, width, width);
    auto table = std::make_shared<Filter::Table>();
    table->columns = int(values.size());
    table->values = std::move(values);
    Filter f;
    f.m_name = std::move(name);
    f.m_shape = Filter::Shape::Table1D;
    f.m_table = std::move(table);
    f.set_size(width, width);
    return f;
}

Filter make_filter_table_2d(std::vector<float> values, int columns, int rows, float width,
                            float height, std::string name)
{
    if (columns < 2 || rows < 2 || values.size() != size_t(columns) * size_t(rows))
        throw Error(ErrorCode::InvalidArgument,
                    "a 2D filter table needs columns, rows >= 2 and columns * rows values, got " +
                        std::to_string(columns) + " x " + std::to_string(rows) + " and " +
                        std::to_string(values.size()) + " values");
    check_table(values, width, height);
    auto table = std::make_shared<Filter::Table>();
    table->columns = columns;
    table->rows = rows;
    table->values = std::move(values);
    Filter f;
    f.m_name = std::move(name);
    f.m_shape = Filter::Shape::Table2D;
    f.m_table = std::move(table);
    f.set_size(width, height);
    return f;
}

namespace {

/// The words of a filter file with the line each came from, comments removed.
struct Word {
    std::string text;
    int line;
};

std::vector<Word> read_words(const std::string& path)
{
    std::ifstream in(path);
    if (!in)
        throw Error(ErrorCode::Io, "\"" + path + "\": cannot open the filter file");
    std::vector<Word> words;
    std::string line;
    for (int number = 1; std::getline(in, line); ++number) {
        std::istringstream tokens(line.substr(0, line.find('#')));
        for (std::string w; tokens >> w;)
            words.push_back({w, number});
    }
    if (in.bad())
        throw Error(ErrorCode::Io, "\"" + path + "\": cannot read the filter file");
    return words;
}

/// Walks the words of a filter file; every error names the file and the line.
class WordReader {
public:
    WordReader(std::string path, std::vector<Word> words)
        : m_path(std::move(path)), m_words(std::move(words))
    {
    }
    bool done() const { return m_next == m_words.size(); }
    [[noreturn]] void fail(const std::string& what) const
    {
        // The line of the word read last (the offending one), or of the file's end.
        const int line = m_next > 0 ? m_words[m_next - 1].line : 1;
        throw Error(ErrorCode::InvalidArgument,
                    "\"" + m_path + "\" line " + std::to_string(line) + ": " + what);
    }
    const std::string& word(const char* expected)
    {
        if (done())
            fail(std::string("expected ") + expected + ", found the end of the file");
        return m_words[m_next++].text;
    }
    float number(const char* expected)
    {
        const std::string& w = word(expected);
        size_t used = 0;
        float value = 0.0f;
        try {
            value = std::stof(w, &used);
        } catch (const std::exception&) {
            used = 0;
        }
        if (used != w.size())
            fail(std::string("expected ") + expected + ", found \"" + w + "\"");
        return value;
    }
    int count(const char* expected)
    {
        const float v = number(expected);
        if (v != std::floor(v) || v < 2.0f || v > 65536.0f)
            fail(std::string(expected) + " must be a whole number from 2 to 65536");
        return int(v);
    }

private:
    std::string m_path;
    std::vector<Word> m_words;
    size_t m_next = 0;
};

} // namespace

Filter load_filter_table(const std::string& path)
{
    WordReader reader(path, read_words(path));
    if (reader.word("\"fpc-filter\"") != "fpc-filter")
        reader.fail("not an fpc filter file (it must start with \"fpc-filter 1\")");
    if (reader.number("the format version") != 1.0f)
        reader.fail("unsupported format version (expected 1)");
    const std::string kind = reader.word("\"separable\" or \"2d\"");
    const std::string name = path.substr(path.find_last_of('/') + 1);
    try {
        if (kind == "separable") {
            const float width = reader.number("the width");
            std::vector<float> values;
            while (!reader.done())
                values.push_back(reader.number("a sample value"));
            return make_filter_table(std::move(values), width, name);
        }
        if (kind == "2d") {
            const int columns = reader.count("the number of columns");
            const int rows = reader.count("the number of rows");
            const float width = reader.number("the width");
            const float height = reader.number("the height");
            std::vector<float> values;
            while (!reader.done())
                values.push_back(reader.number("a sample value"));
            return make_filter_table_2d(std::move(values), columns, rows, width, height, name);
        }
    } catch (const Error& e) {
        if (e.code() != ErrorCode::InvalidArgument || std::string(e.what()).rfind("\"", 0) == 0)
            throw;
        throw Error(e.code(), "\"" + path + "\": " + e.what());
    }
    reader.fail("unknown kind \"" + kind + "\" (expected \"separable\" or \"2d\")");
}

FPC_NAMESPACE_END
