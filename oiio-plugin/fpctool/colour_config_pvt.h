// Which OpenColorIO config fpctool uses: --colorconfig FILE, else $OCIO, else the embedded one
// (fpctool_config.ocio: ACES2065-1, ACEScg, ACEScct, linear Rec.709, sRGB texture, the sRGB
// display with ACES and un-tone-mapped views, Raw, the ACES 1.3 gamut compression look;
// BuiltinTransforms only, since OpenColorIO 2.1 has no built-in configs).
#pragma once

#include <fpc/config.h>

#include <OpenColorIO/OpenColorIO.h>

#include <string>

FPC_NAMESPACE_BEGIN
namespace oiio {

namespace OCIO = OCIO_NAMESPACE;

/// The YAML text of the embedded config.
extern const char* const k_embedded_ocio_config;

/// A config and where it came from ("--colorconfig FILE", "$OCIO FILE", "embedded").
struct ColourConfig {
    OCIO::ConstConfigRcPtr config;
    std::string source;
};

/// Loads the config (once per process; the result is shared by every frame). Throws Error(Io)
/// naming the file when it cannot be read or does not validate.
const ColourConfig& colour_config(const std::string& colorconfig_flag);

/// The config's name for `name` (a colour space, alias or role, any case). Throws
/// Error(InvalidArgument) naming `what` (the command), with the nearest known name.
std::string colour_space_name(const ColourConfig& config, const std::string& name,
                              const std::string& what);

} // namespace oiio
FPC_NAMESPACE_END
