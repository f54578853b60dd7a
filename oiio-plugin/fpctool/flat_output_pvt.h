// Writing a flat image: EXR through fpc (metadata kept), any other format through OpenImageIO.
#pragma once

#include "output_types_pvt.h"

#include <fpc/config.h>
#include <fpc/exr_header.h>
#include <fpc/flat_image.h>

#include <string>
#include <vector>

FPC_NAMESPACE_BEGIN
namespace oiio {

/// The extension of `path` in lower case (".exr"), or empty.
std::string lower_extension(const std::string& path);
/// Whether `path` names an EXR file (by its extension).
bool is_exr(const std::string& path);

/// Checks, before any work, that `path` can be written: Error(Io) when its folder does not exist,
/// UsageError when no writer handles its extension. Creates no file.
void check_output_path(const std::string& path);

/// How an output is written.
struct OutputSettings {
    OutputTypes types;         ///< -d
    std::string colorspace;    ///< the pixels' colour space, recorded in the file; empty: unknown
    float pixel_aspect = 1.0f; ///< width / height of a pixel, recorded as PixelAspectRatio
};

/// What write_flat_output wrote, for -v.
struct OutputReport {
    std::string format;               ///< "openexr", "png", ...
    std::vector<std::string> written; ///< channel names, in file order
    std::vector<std::string> dropped; ///< channels of the image the format does not get
    Box2i window;                     ///< pixels written (absolute coordinates)
    std::string note;                 ///< a conversion worth telling, or empty
};

/// Writes `image` to `path`, atomically (a temporary file in the same folder, then a rename):
/// on failure no file is left behind and an existing file at `path` is unchanged.
/// - ".exr": every channel, through write_flat_exr with `header` (the deep part's metadata),
///   half and float channels as -d says (float by default), UINT channels as UINT.
/// - any other extension: R, G, B, A (those present) through an OpenImageIO ImageOutput, linear
///   premultiplied floats converted by OpenImageIO to -d's type or the format's default; formats
///   without display windows get the display window, formats without alpha lose A; the pixel
///   aspect goes in OpenImageIO's "PixelAspectRatio" (TIFF resolutions, PNG pHYs, ...).
/// Throws Error(Io) naming the file.
OutputReport write_flat_output(const std::string& path, const FlatImage& image,
                               const ExrHeader& header, const OutputSettings& settings);

} // namespace oiio
FPC_NAMESPACE_END
