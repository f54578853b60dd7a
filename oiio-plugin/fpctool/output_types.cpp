#include "command_line_pvt.h"
#include "output_types_pvt.h"

#include <algorithm>
#include <string_view>

FPC_NAMESPACE_BEGIN
namespace oiio {

namespace {

constexpr std::string_view k_type_names[] = {"uint8",  "sint8",  "uint10", "uint12",
                                             "uint16", "sint16", "uint32", "sint32",
                                             "half",   "float",  "double"};

void check_type_name(const std::string& type, const std::string& argument)
{
    if (std::find(std::begin(k_type_names), std::end(k_type_names), type) == std::end(k_type_names))
        throw UsageError("-d \"" + argument + "\": unknown type \"" + type +
                         "\"; expected uint8, sint8, uint10, uint12, uint16, sint16, uint32, "
                         "sint32, half, float or double");
}

} // namespace

std::string OutputTypes::type_of(const std::string& channel) const
{
    for (auto it = channels.rbegin(); it != channels.rend(); ++it)
        if (it->first == channel)
            return it->second;
    return all;
}

void add_output_type(OutputTypes& types, const std::string& argument)
{
    const size_t eq = argument.find('=');
    if (eq == std::string::npos) {
        check_type_name(argument, argument);
        types.all = argument;
        types.channels.clear(); // oiiotool: -d TYPE resets earlier per-channel types
        return;
    }
    const std::string channel = argument.substr(0, eq);
    const std::string type = argument.substr(eq + 1);
    if (channel.empty())
        throw UsageError("-d \"" + argument + "\": no channel name before \"=\"");
    check_type_name(type, argument);
    types.channels.emplace_back(channel, type);
}

PixelType exr_output_type(const OutputTypes& types, const Channel& channel)
{
    const std::string type = types.type_of(channel.name);
    if (channel.type == PixelType::Uint) {
        if (type.empty() || type == "uint32" || type == types.all)
            return PixelType::Uint; // ids stay UINT whatever -d TYPE says for all channels
        throw UsageError("-d " + channel.name + "=" + type + ": \"" + channel.name +
                         "\" is an id channel; EXR ids stay uint32");
    }
    if (type == "half")
        return PixelType::Half;
    if (type.empty() || type == "float")
        return PixelType::Float;
    throw UsageError("-d " + channel.name + "=" + type + ": OpenEXR stores \"" + channel.name +
                     "\" as half or float");
}

void check_exr_types(const OutputTypes& types, const std::string& path)
{
    const auto check = [&](const std::string& type, bool ids_allowed) {
        if (!type.empty() && type != "half" && type != "float" &&
            !(ids_allowed && type == "uint32"))
            throw UsageError("-d " + type + " for \"" + path +
                             "\": OpenEXR stores half or float (uint32 for id channels only)");
    };
    check(types.all, false);
    for (const auto& [channel, type] : types.channels)
        check(type, true);
}

} // namespace oiio
FPC_NAMESPACE_END
