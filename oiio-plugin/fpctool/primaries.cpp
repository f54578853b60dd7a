#include "primaries_pvt.h"

#include <cmath>

FPC_NAMESPACE_BEGIN
namespace oiio {

namespace {

// ITU-R BT.709 (sRGB shares it) with D65; ACES AP0 (SMPTE ST 2065-1) and AP1 (S-2014-004)
// with the ACES white point.
constexpr Chromaticities k_rec709 = {0.64f, 0.33f, 0.30f, 0.60f, 0.15f, 0.06f, 0.3127f, 0.3290f};
constexpr Chromaticities k_ap0 = {0.7347f, 0.2653f, 0.0f,     1.0f,
                                  0.0001f, -0.077f, 0.32168f, 0.33767f};
constexpr Chromaticities k_ap1 = {0.713f, 0.293f, 0.165f,   0.830f,
                                  0.128f, 0.044f, 0.32168f, 0.33767f};

struct KnownSpace {
    const char* name; ///< as the embedded config spells it (a name or an alias)
    const Chromaticities* xy;
    bool linear;
};

constexpr KnownSpace k_known_spaces[] = {
    {"lin_rec709", &k_rec709, true},
    {"ACES2065-1", &k_ap0, true},
    {"ACEScg", &k_ap1, true},
    {"sRGB - Texture", &k_rec709, false},
    {"sRGB - Display", &k_rec709, false},
    {"ACEScct", &k_ap1, false},
};

/// The config's name for `name`, or empty.
std::string config_name(const ColourConfig& config, const char* name)
{
    const OCIO::ConstColorSpaceRcPtr space = config.config->getColorSpace(name);
    return space ? space->getName() : "";
}

} // namespace

std::string linear_space_of(const Chromaticities& xy, const ColourConfig& config)
{
    for (const KnownSpace& known : k_known_spaces) {
        bool same = known.linear;
        for (size_t i = 0; i < xy.size(); ++i)
            same = same && std::abs(xy[i] - (*known.xy)[i]) < 1e-3f;
        if (same && !config_name(config, known.name).empty())
            return known.name;
    }
    return "";
}

std::optional<Chromaticities> chromaticities_of(const std::string& colour_space,
                                                const ColourConfig& config)
{
    const std::string name = config_name(config, colour_space.c_str());
    for (const KnownSpace& known : k_known_spaces)
        if (!name.empty() && config_name(config, known.name) == name)
            return *known.xy;
    return std::nullopt;
}

} // namespace oiio
FPC_NAMESPACE_END
