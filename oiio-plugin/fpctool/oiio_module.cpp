#include "oiio_module_pvt.h"

#include <fpc/error.h>

#include <dlfcn.h>

#include <filesystem>
#include <mutex>
#include <vector>

FPC_NAMESPACE_BEGIN
namespace oiio {
namespace {

constexpr const char* k_module_name = "fpctool-oiio.so";

const OiioOutputModule* load_module()
{
    const std::filesystem::path exe = std::filesystem::read_symlink("/proc/self/exe");
    const std::vector<std::filesystem::path> candidates = {
        exe.parent_path() / k_module_name,
        exe.parent_path().parent_path() / "lib" / "fpc" / k_module_name,
    };
    std::string errors;
    for (const auto& path : candidates) {
        void* handle = ::dlopen(path.c_str(), RTLD_NOW | RTLD_LOCAL);
        if (!handle) {
            errors += std::string(errors.empty() ? "" : "; ") + ::dlerror();
            continue;
        }
        using Entry = const OiioOutputModule* (*)();
        if (auto entry = reinterpret_cast<Entry>(::dlsym(handle, "fpctool_oiio_module")))
            return entry();
        errors += "; " + path.string() + " has no fpctool_oiio_module";
    }
    throw Error(ErrorCode::Io, "non-EXR outputs need fpctool's OpenImageIO module, which could "
                               "not be loaded: " +
                                   errors);
}

} // namespace

const OiioOutputModule& oiio_output_module()
{
    static const OiioOutputModule* module = nullptr;
    static std::once_flag once;
    std::call_once(once, [] { module = load_module(); });
    return *module;
}

} // namespace oiio
FPC_NAMESPACE_END
