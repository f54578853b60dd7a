// The primaries and white points of the colour spaces fpctool knows by name (EXR's
// chromaticities attribute): Rec.709 / sRGB with D65, ACES AP0 and AP1 with the ACES white.
// Read to find an input's colour space, written after a conversion into EXR outputs.
#pragma once

#include "colour_config_pvt.h"

#include <fpc/config.h>

#include <array>
#include <optional>
#include <string>

FPC_NAMESPACE_BEGIN
namespace oiio {

/// CIE x, y of the red, green, blue primaries and of the white point.
using Chromaticities = std::array<float, 8>;

/// The linear colour space of the config whose primaries are `xy` (within 1e-3): linear
/// Rec.709, ACES2065-1 or ACEScg as the embedded config (and most ACES configs) spell them;
/// empty when none matches or the config lacks it.
std::string linear_space_of(const Chromaticities& xy, const ColourConfig& config);

/// The primaries of `colour_space` (a name of the config), when it is one of the spaces above
/// or an encoding of their primaries (sRGB - Texture, sRGB - Display, ACEScct).
std::optional<Chromaticities> chromaticities_of(const std::string& colour_space,
                                                const ColourConfig& config);

} // namespace oiio
FPC_NAMESPACE_END
