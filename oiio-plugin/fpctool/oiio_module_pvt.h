// fpctool's OpenImageIO module: writers for non-EXR outputs, loaded on first use (oiio_output.cpp
// is built as the module "fpctool-oiio.so"; oiio_module.cpp loads it).
#pragma once

#include "flat_output_pvt.h"

#include <fpc/box.h>
#include <fpc/flat_image.h>

#include <cstdint>
#include <string>
#include <vector>

FPC_NAMESPACE_BEGIN
namespace oiio {

/// The samples per pixel of a deep image, for --heatmap and --histogram.
struct SampleCounts {
    Box2i data_window;
    Box2i display_window;
    std::vector<uint32_t> counts; ///< one per pixel of the data window, row by row
    std::string name;             ///< the image, for the picture's title
};

/// What the module provides. Every function may throw fpc::Error.
struct OiioOutputModule {
    /// Writes R, G, B, A of `image` to `path` through an OpenImageIO ImageOutput (see
    /// write_flat_output), atomically.
    OutputReport (*write)(const std::string& path, const FlatImage& image,
                          const OutputSettings& settings);
    /// Whether OpenImageIO has a writer for the extension of `path`.
    bool (*can_write)(const std::string& path);
    /// Writes a picture of the samples per pixel over the display window: a colour map on a
    /// log scale from 1 to `scale_max` samples (0: the image's maximum), empty pixels black, a
    /// legend, atomically.
    void (*write_heatmap)(const std::string& path, const SampleCounts& counts, uint32_t scale_max);
    /// Writes a bar chart of how many pixels hold each number of samples, on a log axis,
    /// atomically.
    void (*write_histogram)(const std::string& path, const SampleCounts& counts);
};

/// The module, loaded on the first call from beside the fpctool executable (the build tree) or
/// from ../lib/fpc/ (an installed tree). Throws Error(Io) when it cannot be loaded.
const OiioOutputModule& oiio_output_module();

} // namespace oiio
FPC_NAMESPACE_END
