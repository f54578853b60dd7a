#include "cpu/colour_matrix_pvt.h"

#include <fpc/colour_matrix.h>

#include <tbb/parallel_for.h>

FPC_NAMESPACE_BEGIN
namespace cpu {

void apply_colour_matrix(FlatImage& dst, const Box2i& window, const std::array<int, 3>& out,
                         const std::array<double, 9>& m)
{
    float* r = dst.floats(out[0]);
    float* g = dst.floats(out[1]);
    float* b = dst.floats(out[2]);
    tbb::parallel_for(window.ymin, window.ymax + 1, [&](int y) {
        const int64_t first = dst.pixel_index(window.xmin, y);
        for (int64_t p = first; p < first + window.width(); ++p)
            detail::multiply_colour_matrix(m.data(), r[p], g[p], b[p]);
    });
}

} // namespace cpu
FPC_NAMESPACE_END
