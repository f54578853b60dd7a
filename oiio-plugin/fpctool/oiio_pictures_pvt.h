// --heatmap and --histogram pictures, drawn with OpenImageIO's ImageBufAlgo (colour maps, boxes,
// lines and text) in fpctool's OpenImageIO module.
#pragma once

#include "oiio_module_pvt.h"

#include <fpc/config.h>

#include <cstdint>
#include <string>

FPC_NAMESPACE_BEGIN
namespace oiio {

/// See OiioOutputModule::write_heatmap.
void write_heatmap_picture(const std::string& path, const SampleCounts& counts, uint32_t scale_max);
/// See OiioOutputModule::write_histogram.
void write_histogram_picture(const std::string& path, const SampleCounts& counts);

} // namespace oiio
FPC_NAMESPACE_END
