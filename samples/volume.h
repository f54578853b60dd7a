// fpc-volume: the paper's volume renderer, major-axis slicing of a 256^3 density field.
#pragma once

#include "scene.h"

#include <cstdint>
#include <string>
#include <vector>

namespace fpc_samples {

/// A procedural head (skin, skull with eye sockets, folded brain, neck and spine) standing in
/// for the paper's CT skull, sampled on a voxels^3 grid of 8-bit densities as a CT scan is, and
/// rendered with an orthographic camera by major-axis slicing: one slice per voxel layer across
/// the axis closest to the view direction, one fragment where a pixel's ray crosses a slice
/// whose density is visible. "points" makes point fragments at the slice (the paper), "slabs"
/// volume samples over the slab between the slice's two voxel faces (Z to ZBack).
class VolumeScene final : public Scene {
public:
    const char* program() const override { return "fpc-volume"; }
    const char* summary() const override;
    Frame default_frame() const override { return {256, 256, 1}; }
    void add_options(OptionParser& parser) override;
    FragmentBuffer render(const Frame& frame) const override;

    int voxels = 256;
    double yaw = 10.0;    ///< degrees about the vertical axis
    double pitch = 5.0;   ///< degrees about the horizontal axis
    double density = 1.0; ///< scales every voxel's opacity
    std::string samples = "points";
};

/// The head's density grid, voxels^3 bytes, x fastest, then y (up), then z (front).
std::vector<uint8_t> make_head_density(int voxels, uint64_t seed);

} // namespace fpc_samples
