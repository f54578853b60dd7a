// fpctool's OpenImageIO module: writers for non-EXR outputs, loaded on first use (oiio_output.cpp
// is built as the module "fpctool-oiio.so"; oiio_module.cpp loads it).
#pragma once

#include "flat_output_pvt.h"

#include <fpc/flat_image.h>

#include <string>

FPC_NAMESPACE_BEGIN
namespace oiio {

/// What the module provides. Both functions may throw fpc::Error.
struct OiioOutputModule {
    /// Writes R, G, B, A of `image` to `path` through an OpenImageIO ImageOutput (see
    /// write_flat_output), atomically.
    OutputReport (*write)(const std::string& path, const FlatImage& image,
                          const OutputSettings& settings);
    /// Whether OpenImageIO has a writer for the extension of `path`.
    bool (*can_write)(const std::string& path);
};

/// The module, loaded on the first call from beside the fpctool executable (the build tree) or
/// from ../lib/fpc/ (an installed tree). Throws Error(Io) when it cannot be loaded.
const OiioOutputModule& oiio_output_module();

} // namespace oiio
FPC_NAMESPACE_END
