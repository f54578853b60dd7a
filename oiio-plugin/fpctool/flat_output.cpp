#include "command_line_pvt.h"
#include "flat_output_pvt.h"
#include "oiio_module_pvt.h"

#include <fpc/error.h>
#include <fpc/exr_writer.h>

#include <algorithm>
#include <cctype>
#include <filesystem>

FPC_NAMESPACE_BEGIN
namespace oiio {

namespace {

std::string lower_extension(const std::string& path)
{
    std::string ext = std::filesystem::path(path).extension().string();
    std::transform(ext.begin(), ext.end(), ext.begin(),
                   [](unsigned char c) { return char(std::tolower(c)); });
    return ext;
}

bool is_exr(const std::string& path)
{
    return lower_extension(path) == ".exr";
}

OutputReport write_exr(const std::string& path, const FlatImage& image, const ExrHeader& header,
                       PixelType type)
{
    FlatWriteOptions options;
    options.force_type = type;
    write_flat_exr(path, image, &header, options);
    OutputReport report;
    report.format = "openexr";
    for (const Channel& c : image.channels())
        report.written.push_back(c.name);
    report.window = image.data_window();
    return report;
}

} // namespace

void check_output_path(const std::string& path)
{
    const std::filesystem::path folder = std::filesystem::path(path).parent_path();
    std::error_code ec;
    if (!folder.empty() && !std::filesystem::is_directory(folder, ec))
        throw Error(ErrorCode::Io, "cannot write \"" + path + "\": folder \"" + folder.string() +
                                       "\" does not exist");
    if (is_exr(path))
        return;
    if (!oiio_output_module().can_write(path)) {
        const std::string ext = lower_extension(path);
        throw UsageError("cannot write \"" + path + "\": " +
                         (ext.empty() ? std::string("the name has no extension to pick a format")
                                      : "OpenImageIO has no writer for \"" + ext + "\" files"));
    }
}

OutputReport write_flat_output(const std::string& path, const FlatImage& image,
                               const ExrHeader& header, PixelType exr_type)
{
    return is_exr(path) ? write_exr(path, image, header, exr_type)
                        : oiio_output_module().write(path, image);
}

} // namespace oiio
FPC_NAMESPACE_END
