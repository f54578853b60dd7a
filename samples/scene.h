// fpc_samples::Scene: one fragment source (particles, volume, polygon, reyes, sweep), and the
// command line and outputs every sample program shares.
#pragma once

#include "fragments.h"
#include "options.h"

#include <cstdint>
#include <string>
#include <vector>

namespace fpc_samples {

/// The final image a scene renders: size in pixels and the random seed.
struct Frame {
    int width = 512;
    int height = 512;
    uint64_t seed = 1;
};

/// A fragment source. Its settings are its own options, bound by add_options().
class Scene {
public:
    virtual ~Scene() = default;
    /// The program's name ("fpc-particles") and what it renders, for --help.
    virtual const char* program() const = 0;
    virtual const char* summary() const = 0;
    /// The frame of the paper-like default setting.
    virtual Frame default_frame() const = 0;
    virtual void add_options(OptionParser& parser) = 0;
    /// Subpixels per pixel along x and y: the fragment image is this much larger than the frame.
    virtual int supersampling() const { return 1; }
    /// Renders the frame. Deterministic: the same settings and seed give the same fragments.
    /// Throws fpc::Error(InvalidArgument) for settings that cannot work together.
    virtual FragmentBuffer render(const Frame& frame) const = 0;
};

/// The options every sample program takes besides its scene's.
struct GeneratorSettings {
    Frame frame;
    std::string output;          ///< the deep EXR
    std::string beauty;          ///< the painter's-order composite, at the fragment resolution
    std::string filtered_beauty; ///< the beauty box-filtered to the frame (supersampled scenes)
    bool as_rendered = false;    ///< store samples in the renderer's order rather than sorted
};

/// Parses the shared options and the scene's from `args` (no program name). Returns false when
/// --help was asked for, after printing the help to stdout. Throws fpc::Error(InvalidArgument).
bool parse_generator_options(Scene& scene, const std::vector<std::string>& args,
                             GeneratorSettings& settings);

/// The whole program: parses the options, renders, writes the deep EXR (ZIPS) and the beauty,
/// and prints what it made. Errors print one line to stderr and give exit status 1.
int generator_main(Scene& scene, int argc, const char* const* argv);

} // namespace fpc_samples
