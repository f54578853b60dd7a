// fpc-particles: the paper's smoke-like particle system of camera-facing billboards.
#pragma once

#include "scene.h"

#include <string>

namespace fpc_samples {

/// Particles stream out of the origin along +z, spreading and swirling around the axis like a
/// smoke jet, each drawn as a camera-facing disc with a noisy alpha texture. Orthographic views:
/// "front" looks down the jet (head-on: deep pixels), "side" looks across it.
class ParticlesScene final : public Scene {
public:
    const char* program() const override { return "fpc-particles"; }
    const char* summary() const override;
    Frame default_frame() const override { return {512, 512, 1}; }
    void add_options(OptionParser& parser) override;
    FragmentBuffer render(const Frame& frame) const override;

    int count = 3000;
    double radius = 0.4;  ///< billboard radius of a particle of middle age, world units
    double opacity = 0.3; ///< peak alpha of a young particle's texture
    double time = 0.0;    ///< animation time: particles move out along the jet
    std::string view = "front";
};

} // namespace fpc_samples
