// A 3x3 colour matrix folded into a flatten (FlattenOptions::colour_matrix): a linear-to-linear
// colour conversion (ACEScg to linear Rec.709, ...) run in the flatten's finish stage, on the
// CPU and on the GPU (CUDA: colour_matrix_kernel after the finish).
//
// Exact by linearity: every composited colour is a weighted sum of its samples' premultiplied
// colours with weights that depend on depth and alpha only (flatten.h), so the matrix of the
// composite equals the composite of the matrix applied to every sample. That holds when the
// three channels are composited with the same weights: they must be colour channels under the
// composite policy associated with one alpha channel (checked by flatten, Error(InvalidArgument)
// otherwise).
#pragma once

#include <fpc/config.h>

#include <array>
#include <string>

FPC_NAMESPACE_BEGIN

struct ColourMatrix {
    /// The channels it reads and writes, in the order of the matrix's rows and columns.
    std::array<std::string, 3> channels = {"R", "G", "B"};
    /// Row major: out[r] = sum over c of m[3 * r + c] * in[c].
    std::array<double, 9> m = {1, 0, 0, 0, 1, 0, 0, 0, 1};
};

namespace detail {

/// rgb = m * rgb, in double, rounded to float once: one formula for the CPU and CUDA finishes.
FPC_HD inline void multiply_colour_matrix(const double* m, float& r, float& g, float& b)
{
    const double x = r, y = g, z = b;
    r = float(m[0] * x + m[1] * y + m[2] * z);
    g = float(m[3] * x + m[4] * y + m[5] * z);
    b = float(m[6] * x + m[7] * y + m[8] * z);
}

} // namespace detail

FPC_NAMESPACE_END
