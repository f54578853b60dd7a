#include "colour_config_pvt.h"
#include "nearest_name_pvt.h"

#include <fpc/error.h>

#include <algorithm>
#include <cstdlib>
#include <map>
#include <mutex>
#include <sstream>
#include <vector>

FPC_NAMESPACE_BEGIN
namespace oiio {

namespace {

ColourConfig load(const std::string& flag)
{
    ColourConfig result;
    const char* env = std::getenv("OCIO");
    const std::string file = !flag.empty() ? flag : (env && *env ? env : "");
    result.source = !flag.empty()  ? "--colorconfig \"" + flag + "\""
                    : file.empty() ? "embedded"
                                   : "$OCIO \"" + file + "\"";
    try {
        if (file.empty()) {
            std::istringstream text(k_embedded_ocio_config);
            result.config = OCIO::Config::CreateFromStream(text);
        } else {
            result.config = OCIO::Config::CreateFromFile(file.c_str());
        }
        result.config->validate();
    } catch (const OCIO::Exception& e) {
        std::string message = e.what();
        std::replace(message.begin(), message.end(), '\n', ' ');
        throw Error(ErrorCode::Io, "OpenColorIO config (" + result.source + "): " + message);
    }
    return result;
}

} // namespace

const ColourConfig& colour_config(const std::string& colorconfig_flag)
{
    static std::mutex mutex;
    static std::map<std::string, ColourConfig> loaded;
    std::lock_guard<std::mutex> lock(mutex);
    auto it = loaded.find(colorconfig_flag);
    if (it == loaded.end())
        it = loaded.emplace(colorconfig_flag, load(colorconfig_flag)).first;
    return it->second;
}

std::string colour_space_name(const ColourConfig& config, const std::string& name,
                              const std::string& what)
{
    if (OCIO::ConstColorSpaceRcPtr space = config.config->getColorSpace(name.c_str()))
        return space->getName();
    std::vector<std::string> names;
    std::string all;
    const int count =
        config.config->getNumColorSpaces(OCIO::SEARCH_REFERENCE_SPACE_ALL, OCIO::COLORSPACE_ALL);
    for (int i = 0; i < count; ++i) {
        names.push_back(config.config->getColorSpaceNameByIndex(OCIO::SEARCH_REFERENCE_SPACE_ALL,
                                                                OCIO::COLORSPACE_ALL, i));
        all += (all.empty() ? "\"" : ", \"") + names.back() + "\"";
    }
    const std::string best = nearest_name(name, names, 3);
    throw Error(ErrorCode::InvalidArgument,
                what + ": no colour space \"" + name + "\" in the OpenColorIO config (" +
                    config.source + ")" + (best.empty() ? "" : "; did you mean \"" + best + "\"?") +
                    " It has " + all);
}

} // namespace oiio
FPC_NAMESPACE_END
