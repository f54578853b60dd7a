// fpc-polygon: the paper's polygon rasterizer, semi-transparent triangles of a mechanical model.
#pragma once

#include "scene.h"
#include "vec3.h"

#include <vector>

namespace fpc_samples {

/// A triangle of a mesh, flat-coloured, with its opacity.
struct Triangle {
    Vec3 v[3];
    Vec3 colour;
    double alpha = 0.5;
};

/// A procedural walking robot (standing in for the paper's AMD Mecha model): torso, cockpit,
/// backpack with thrusters, arms with a cannon, legs, antennae, and --greebles small panels,
/// as closed boxes and cylinders of semi-transparent triangles; rasterized with a perspective
/// camera at pixel centres (top-left rule), every triangle a fragment where it covers a pixel.
class PolygonScene final : public Scene {
public:
    const char* program() const override { return "fpc-polygon"; }
    const char* summary() const override;
    Frame default_frame() const override { return {1024, 768, 1}; }
    void add_options(OptionParser& parser) override;
    FragmentBuffer render(const Frame& frame) const override;

    int greebles = 400;   ///< small panels scattered over the armour
    int segments = 16;    ///< sides of each cylinder
    double yaw = 35.0;    ///< degrees the camera orbits the model
    double opacity = 1.0; ///< scales every part's alpha
};

/// The robot's triangles for a seed (the greebles' places).
std::vector<Triangle> make_mech(int greebles, int segments, uint64_t seed);

} // namespace fpc_samples
