#include "sweep.h"

#include "rng.h"

#include <fpc/error.h>

#include <algorithm>
#include <cmath>
#include <string>

namespace fpc_samples {

const char* SweepScene::summary() const
{
    return "The synthetic fragment generator of the paper's Figure 4: --fragments point fragments\n"
           "scattered uniformly over a centred screen region of fragments/depth pixels, at\n"
           "uniform random depths in [1, 1000), with random colours and alpha in [0.02, 0.3).\n"
           "A fixed fragment count over a smaller region gives a higher depth complexity.";
}

void SweepScene::add_options(OptionParser& parser)
{
    parser.add_uint64("--fragments", "N", &fragments, 1, uint64_t(1) << 32, "fragments to scatter");
    parser.add_double("--depth", "D", &depth, 1.0, 1e9,
                      "mean depth complexity: the region covers fragments/D pixels");
}

FragmentBuffer SweepScene::render(const Frame& frame) const
{
    const double area = double(fragments) / depth;
    const int region_width = std::min(frame.width, int(std::ceil(std::sqrt(area))));
    const int region_height = std::min(frame.height, int(std::ceil(area / region_width)));
    if (double(region_width) * double(region_height) < area * 0.999)
        throw fpc::Error(fpc::ErrorCode::InvalidArgument,
                         "--depth " + number_text(depth) + " spreads " + std::to_string(fragments) +
                             " fragments over " + number_text(std::ceil(area)) +
                             " pixels, more than " + std::to_string(frame.width) + "x" +
                             std::to_string(frame.height));
    const int x0 = (frame.width - region_width) / 2;
    const int y0 = (frame.height - region_height) / 2;

    FragmentBuffer buffer(frame.width, frame.height);
    Rng rng = stream_rng(frame.seed, 1);
    for (uint64_t i = 0; i < fragments; ++i) {
        const int x = x0 + int(rng.below(uint32_t(region_width)));
        const int y = y0 + int(rng.below(uint32_t(region_height)));
        const double z = rng.uniform(1.0, 1000.0);
        const Vec3 colour{rng.uniform(), rng.uniform(), rng.uniform()};
        buffer.add_point(x, y, z, colour, rng.uniform(0.02, 0.3));
    }
    return buffer;
}

} // namespace fpc_samples
