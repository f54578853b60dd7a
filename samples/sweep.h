// fpc-sweep: the synthetic fragment generator of the paper's Figure 4.
#pragma once

#include "scene.h"

namespace fpc_samples {

/// A fixed number of fragments at random positions over a centred screen region whose size sets
/// the mean depth complexity (region = fragments / depth pixels), at random depths.
class SweepScene final : public Scene {
public:
    const char* program() const override { return "fpc-sweep"; }
    const char* summary() const override;
    Frame default_frame() const override { return {1024, 1024, 1}; }
    void add_options(OptionParser& parser) override;
    FragmentBuffer render(const Frame& frame) const override;

    uint64_t fragments = uint64_t(1) << 20; ///< the paper's 1M
    double depth = 16.0;                    ///< mean fragments per covered pixel
};

} // namespace fpc_samples
