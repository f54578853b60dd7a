// The non-separable kernels (radial-lanczos3, disk, 2D user tables) evaluated on the device,
// for the 2D gather of resample_cuda.cu. The same formulas, float operations and comparisons
// at the edge of the support as Filter::evaluate (filter.cpp, after OpenImageIO 2.4), rounded
// one operation at a time as on the CPU: resample_cuda.cu is compiled with -fmad=false (no
// contraction into an fma; the __fmul_rn, __fadd_rn below say so where a tap's place in the
// support is decided), and the sine of radial-lanczos3 is taken in double as filter.cpp does.
// CUDA-only header.
#pragma once

#include <fpc/config.h>

#include <cuda_runtime.h>

FPC_NAMESPACE_BEGIN
namespace cuda {
namespace detail {

/// A non-separable kernel, as the device evaluates it.
struct KernelView {
    enum Shape : int { RadialLanczos3, Disk, Table2D };
    int shape = Disk;
    float width = 1.0f, height = 1.0f;  ///< full support, output pixels
    float xscale = 1.0f, yscale = 1.0f; ///< radial-lanczos3: 6 / width, 6 / height
    const float* table = nullptr;       ///< Table2D: rows * columns values, row-major
    int columns = 0, rows = 0;
};

#if defined(__CUDACC__)

__device__ __forceinline__ float lanczos3_of(float t)
{
    constexpr float a = 3.0f;
    constexpr float a_inv = 1.0f / a;
    constexpr float pi = 3.14159265358979323846f;
    t = fabsf(t);
    if (t > a)
        return 0.0f;
    if (t < 0.0001f)
        return 1.0f;
    const float s1 = float(sin(double(t * a_inv * pi))); // as filter.cpp: sin in double
    const float s3 = (-4.0f * s1 * s1 + 3.0f) * s1;
    return a / (t * t * (pi * pi)) * s1 * s3;
}

/// Filter's table_position: where x falls among `count` samples over [-size/2, size/2].
__device__ __forceinline__ float table_position(float x, float size, int count, int& index)
{
    const float pos = __fmul_rn(__fadd_rn(__fdiv_rn(x, size), 0.5f), float(count - 1));
    if (!(pos >= 0.0f && pos <= float(count - 1))) {
        index = -1;
        return 0.0f;
    }
    index = min(int(pos), count - 2);
    return pos - float(index);
}

__device__ __forceinline__ float evaluate_kernel(const KernelView& k, float x, float y)
{
    switch (k.shape) {
    case KernelView::RadialLanczos3: {
        x = __fmul_rn(x, k.xscale);
        y = __fmul_rn(y, k.yscale);
        return lanczos3_of(sqrtf(__fadd_rn(__fmul_rn(x, x), __fmul_rn(y, y))));
    }
    case KernelView::Disk: {
        x = __fdiv_rn(x, __fmul_rn(k.width, 0.5f));
        y = __fdiv_rn(y, __fmul_rn(k.height, 0.5f));
        return __fadd_rn(__fmul_rn(x, x), __fmul_rn(y, y)) < 1.0f ? 1.0f : 0.0f;
    }
    default: {
        int i = 0, j = 0;
        const float fx = table_position(x, k.width, k.columns, i);
        const float fy = table_position(y, k.height, k.rows, j);
        if (i < 0 || j < 0)
            return 0.0f;
        const float* r0 = k.table + j * k.columns;
        const float* r1 = r0 + k.columns;
        const float top = r0[i] + fx * (r0[i + 1] - r0[i]);
        const float bottom = r1[i] + fx * (r1[i + 1] - r1[i]);
        return top + fy * (bottom - top);
    }
    }
}

#endif

} // namespace detail
} // namespace cuda
FPC_NAMESPACE_END
