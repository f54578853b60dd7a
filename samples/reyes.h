// fpc-reyes: the paper's Reyes-style micropolygon renderer, a field of grass.
#pragma once

#include "scene.h"

namespace fpc_samples {

/// Grass blades as bicubic Bezier patches (curved, tapering, cupped across), each diced into a
/// grid of micropolygons about --shading-rate pixels across, shaded at the grid's vertices and
/// sampled at one jittered (stochastic) position per subpixel. The deep image holds the
/// subpixels: it is --supersample times the frame along each axis, for a filtered flatten back
/// to the frame (the paper's subpixels and filter step).
class ReyesScene final : public Scene {
public:
    const char* program() const override { return "fpc-reyes"; }
    const char* summary() const override;
    Frame default_frame() const override { return {256, 192, 1}; }
    void add_options(OptionParser& parser) override;
    int supersampling() const override { return supersample; }
    FragmentBuffer render(const Frame& frame) const override;

    int blades = 2900;
    int supersample = 4;
    double shading_rate = 1.0; ///< micropolygon size, pixels
    double wind = 0.5;         ///< how far the blades bend, as a fraction of their height
};

} // namespace fpc_samples
