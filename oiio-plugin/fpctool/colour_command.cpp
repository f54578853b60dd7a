#include "commands_pvt.h"
#include "primaries_pvt.h"

#include <fpc/error.h>

#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

FPC_NAMESPACE_BEGIN
namespace oiio {

namespace {

/// The value of a string attribute of an EXR header, or empty.
std::string string_attribute(const ExrHeader& header, const std::string& name)
{
    const std::string prefix = "string: \"";
    for (const auto& [key, value] : header.describe())
        if (key == name && value.rfind(prefix, 0) == 0 && value.size() > prefix.size())
            return value.substr(prefix.size(), value.size() - prefix.size() - 1);
    return "";
}

/// The linear colour space the header's chromaticities attribute names ("red (0.64 0.33)
/// green (0.3 0.6) blue (0.15 0.06) white (0.3127 0.329)" is Rec.709, and so on), or empty.
std::string colour_space_of_chromaticities(const ExrHeader& header, const ColourConfig& config)
{
    for (const auto& [key, value] : header.describe()) {
        Chromaticities xy;
        if (key == "chromaticities" &&
            std::sscanf(value.c_str(),
                        "chromaticities: red (%f %f) green (%f %f) blue (%f %f) white (%f %f)",
                        &xy[0], &xy[1], &xy[2], &xy[3], &xy[4], &xy[5], &xy[6], &xy[7]) == 8)
            return linear_space_of(xy, config);
    }
    return "";
}

/// The colour space the image is in: set by a command, else the file's oiio:ColorSpace, else
/// the colour space its chromaticities name (Rec.709, AP0, AP1), else the config's scene_linear
/// (EXR colour is scene-linear unless the file says otherwise).
std::string current_colour_space(StackImage& image, const ColourConfig& config,
                                 const std::string& what)
{
    if (!image.colorspace().empty())
        return image.colorspace();
    const std::string tagged = string_attribute(image.header(), "oiio:ColorSpace");
    if (!tagged.empty() && config.config->getColorSpace(tagged.c_str()))
        return colour_space_name(config, tagged, what);
    const std::string primaries = colour_space_of_chromaticities(image.header(), config);
    if (!primaries.empty())
        return colour_space_name(config, primaries, what);
    return colour_space_name(config, OCIO::ROLE_SCENE_LINEAR, what);
}

bool unpremult(const Command& command)
{
    return command.flag("unpremult");
}

std::vector<std::string> comma_list(const std::string& text)
{
    std::vector<std::string> items;
    size_t start = 0;
    for (size_t comma = text.find(','); comma != std::string::npos; comma = text.find(',', start)) {
        items.push_back(text.substr(start, comma - start));
        start = comma + 1;
    }
    items.push_back(text.substr(start));
    return items;
}

/// :key=K1,K2:value=V1,V2, oiiotool's OpenColorIO context variables (UsageError unless every key
/// has a name and a value; oiiotool ignores lists of different lengths).
ContextVars context_vars(const Command& command)
{
    const std::string keys = command.modifier("key"), values = command.modifier("value");
    if (keys.empty() && values.empty())
        return {};
    const std::vector<std::string> k = comma_list(keys), v = comma_list(values);
    const std::string written = command.name + ":key=" + keys + ":value=" + values;
    if (keys.empty() || k.size() != v.size())
        throw UsageError(written + ": expected one value for each key, comma separated (keys: " +
                         std::to_string(keys.empty() ? 0 : k.size()) +
                         ", values: " + std::to_string(v.size()) + ")");
    ContextVars vars;
    for (size_t i = 0; i < k.size(); ++i) {
        if (k[i].empty())
            throw UsageError(written + ": key " + std::to_string(i + 1) + " has no name");
        vars.emplace_back(k[i], v[i]);
    }
    return vars;
}

/// The colour space named by `key` (:from=, :to=), else `fallback`.
std::string space_modifier(const Command& command, const std::string& key,
                           const ColourConfig& config, const std::string& fallback)
{
    const std::string name = command.modifier(key);
    return name.empty() ? fallback : colour_space_name(config, name, command.name);
}

} // namespace

void check_colour_command(const Command& command, const Settings& settings)
{
    try {
        const ColourConfig& config = colour_config(settings.colorconfig);
        unpremult(command);
        context_vars(command);
        switch (command.id) {
        case CommandId::IsColorSpace:
        case CommandId::ToColorSpace:
            colour_space_name(config, command.args[0], command.name);
            break;
        case CommandId::ColorConvert:
            colour_space_name(config, command.args[0], command.name);
            colour_space_name(config, command.args[1], command.name);
            break;
        case CommandId::OcioDisplay:
            check_display_view(config, command.args[0], command.args[1]);
            space_modifier(command, "from", config, "");
            if (const std::string looks = command.modifier("looks"); !looks.empty())
                check_looks(config, looks, context_vars(command), command.name + ":looks");
            break;
        case CommandId::OcioLook:
            check_looks(config, command.args[0], context_vars(command), command.name);
            space_modifier(command, "from", config, "");
            space_modifier(command, "to", config, "");
            command.flag("inverse");
            break;
        default: break;
        }
    } catch (const Error& e) {
        throw UsageError(e.what());
    }
}

void run_colour_command(StackImage& image, const Command& command, const Settings& settings)
{
    const ColourConfig& config = colour_config(settings.colorconfig);
    const std::string& what = command.name;
    switch (command.id) {
    case CommandId::IsColorSpace:
        image.set_colorspace(colour_space_name(config, command.args[0], what));
        break;
    case CommandId::ToColorSpace:
        image.convert_colour(colour_conversion(config, current_colour_space(image, config, what),
                                               colour_space_name(config, command.args[0], what),
                                               context_vars(command), unpremult(command)));
        break;
    case CommandId::ColorConvert:
        image.convert_colour(colour_conversion(config,
                                               colour_space_name(config, command.args[0], what),
                                               colour_space_name(config, command.args[1], what),
                                               context_vars(command), unpremult(command)));
        break;
    case CommandId::OcioDisplay: {
        const std::string from = command.modifier("from");
        image.convert_colour(
            display_conversion(config,
                               from.empty() ? current_colour_space(image, config, what)
                                            : colour_space_name(config, from, what),
                               command.args[0], command.args[1], command.modifier("looks"),
                               context_vars(command), unpremult(command)));
        break;
    }
    case CommandId::OcioLook: {
        // oiiotool's defaults: from the image's colour space, to the same space.
        const std::string from = command.modifier("from").empty()
                                     ? current_colour_space(image, config, what)
                                     : space_modifier(command, "from", config, "");
        const std::string to = space_modifier(command, "to", config, from);
        image.convert_colour(look_conversion(config, from, to, command.args[0],
                                             command.flag("inverse"), context_vars(command),
                                             unpremult(command)));
        break;
    }
    default: break;
    }
}

} // namespace oiio
FPC_NAMESPACE_END
