// fpc::Filter: reconstruction filter kernels for resampling (SPEC.md section 4, "Filter").
//
// Conventions, the same as OpenImageIO 2.4's Filter2D so that fpc's resample lines up with
// `oiiotool --resize` (../shared/research/mechanics.md section 2):
// - A kernel is evaluated at an offset (x, y) measured in *output* pixels from the centre of the
//   output pixel. width() and height() are the full support (diameter): the kernel is 0 beyond
//   +-width/2 and +-height/2.
// - Kernels are not normalised (catmull-rom is 2 per axis at the centre, mitchell 0.79): the
//   resampler divides by the sum of the taps it uses.
// - A separable kernel is f(x, y) = evaluate_x(x) * evaluate_y(y).
// - Every kernel is evaluated in float with the same operations, constants and comparisons at
//   the support's edge as OpenImageIO 2.4, so weights agree to float rounding (tested to 1e-6
//   against Filter2D). The core does not link OpenImageIO.
#pragma once

#include <fpc/config.h>

#include <memory>
#include <string>
#include <string_view>
#include <vector>

FPC_NAMESPACE_BEGIN

/// A reconstruction kernel: one of OpenImageIO's named filters, or a user table. Copyable and
/// cheap to copy (a table is shared, immutable); safe to evaluate from many threads.
class Filter {
public:
    /// The shapes a Filter can have. Named shapes follow OpenImageIO 2.4's formulas.
    enum class Shape {
        Box,
        Triangle,
        Gaussian,
        SharpGaussian,
        CatmullRom,
        BlackmanHarris,
        Sinc,
        Lanczos3, ///< also "nuke-lanczos6", which OpenImageIO 2.4 evaluates as lanczos3
        RadialLanczos3,
        Mitchell,
        BSpline,
        Disk,
        Cubic, ///< Keys' family with a = 0; keys (-0.5), simon (-0.75), rifman (-1) set `a`
        Table1D,
        Table2D,
    };

    /// A box of width 1 (the identity at the input resolution).
    Filter();

    const std::string& name() const { return m_name; }
    Shape shape() const { return m_shape; }
    /// Full support along x and y, in output pixels.
    float width() const { return m_width; }
    float height() const { return m_height; }
    /// Whether the width was chosen by the caller (make_filter with width > 0, with_size). When
    /// it was not, resample widens the kernel by the enlargement ratio of each axis, as
    /// `oiiotool --resize` does with a filter's default width.
    bool explicit_size() const { return m_explicit_size; }
    bool separable() const;

    /// The separable factors (only meaningful when separable()).
    float evaluate_x(float x) const;
    float evaluate_y(float y) const;
    /// The kernel at (x, y); for separable kernels evaluate_x(x) * evaluate_y(y).
    float evaluate(float x, float y) const;

    /// A user table's samples, row-major (row 0 at y = -height/2; a separable table is one
    /// row), and its number of columns; empty and 0 for a named shape.
    const std::vector<float>& table_values() const;
    int table_columns() const;

    /// The same kernel stretched to the given full support (output pixels), marked explicit.
    /// Throws Error(InvalidArgument) unless both are finite and > 0.
    Filter with_size(float width, float height) const;

    struct Table; ///< samples of a user kernel (filter.cpp)

private:
    friend Filter make_filter(std::string_view name, float width);
    friend Filter make_filter_table(std::vector<float> values, float width, std::string name);
    friend Filter make_filter_table_2d(std::vector<float> values, int columns, int rows,
                                       float width, float height, std::string name);
    void set_size(float width, float height);
    float evaluate_1d(float t, float size, float scale) const;

    std::string m_name = "box";
    Shape m_shape = Shape::Box;
    float m_width = 1.0f;
    float m_height = 1.0f;
    float m_a = 0.0f; ///< Cubic's parameter
    /// Per-axis factors from offsets to the shape's own coordinate, computed in float exactly as
    /// OpenImageIO does (2/width, 4/width, 6/width ... depending on the shape).
    float m_xscale = 1.0f;
    float m_yscale = 1.0f;
    bool m_explicit_size = false;
    std::shared_ptr<const Table> m_table;
};

/// The names make_filter accepts, in OpenImageIO 2.4's order (Filter2D's 17 filters): box,
/// triangle, gaussian, sharp-gaussian, catmull-rom, blackman-harris, sinc, lanczos3,
/// radial-lanczos3, nuke-lanczos6, mitchell, bspline, disk, cubic, keys, simon, rifman.
std::vector<std::string> filter_names();

/// The default full width of a named filter (OpenImageIO 2.4's FilterDesc width), e.g. 3 for
/// blackman-harris. Throws like make_filter for an unknown name.
float default_filter_width(std::string_view name);

/// The named filter with full support `width` x `width` output pixels; 0 takes the filter's
/// default width (then explicit_size() is false). Throws Error(InvalidArgument) for an unknown
/// name (the message lists the valid ones) or a width that is negative or not finite.
Filter make_filter(std::string_view name, float width = 0.0f);

/// A user kernel as a separable table: `values` sample f uniformly over [-width/2, width/2]
/// (first and last values at the ends, at least 2 values); f is linear between samples, 0
/// outside, and the same along y. explicit_size() is false: resample widens it when enlarging,
/// as for a named filter at its default width. Throws Error(InvalidArgument) for fewer than 2
/// values, a non-finite value, values that are all 0, or a width that is not finite and > 0.
Filter make_filter_table(std::vector<float> values, float width, std::string name = "table");

/// A user kernel as a 2D table of `rows` rows of `columns` values, row-major, sampling
/// [-width/2, width/2] x [-height/2, height/2] (row 0 at y = -height/2); bilinear between
/// samples, 0 outside; not separable. Same checks as make_filter_table, plus
/// values.size() == columns * rows with columns, rows >= 2.
Filter make_filter_table_2d(std::vector<float> values, int columns, int rows, float width,
                            float height, std::string name = "table");

/// Reads a user kernel from a text file. Format (whitespace-separated; `#` starts a comment that
/// runs to the end of the line):
///
///     fpc-filter 1            # magic word and format version, first
///     separable 4             # kind and full width in output pixels ...
///     0 0.25 1 0.25 0         # ... then the samples (make_filter_table)
///
/// or, for a 2D table:
///
///     fpc-filter 1
///     2d 3 3 4 4              # columns rows width height ...
///     0 1 0                   # ... then rows * columns samples, row 0 at y = -height/2
///     1 2 1
///     0 1 0
///
/// The filter's name is the file name without its folders. Throws Error(Io) when the file cannot
/// be read and Error(InvalidArgument) naming the file and the line for anything malformed.
Filter load_filter_table(const std::string& path);

FPC_NAMESPACE_END
