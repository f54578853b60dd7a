#include "command_line_pvt.h"
#include "flat_output_pvt.h"
#include "oiio_module_pvt.h"

#include <fpc/error.h>
#include <fpc/exr_writer.h>

#include <algorithm>
#include <cctype>
#include <filesystem>
#include <functional>

FPC_NAMESPACE_BEGIN
namespace oiio {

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

namespace {

/// A copy of `image` whose channels are written as `types` say.
FlatImage retyped(const FlatImage& image, const std::vector<PixelType>& types)
{
    std::vector<Channel> channels = image.channels();
    for (size_t c = 0; c < channels.size(); ++c)
        channels[c].type = types[c];
    FlatImage copy(image.data_window(), image.display_window(), channels);
    const size_t pixels = size_t(image.pixel_count());
    for (int c = 0; c < image.channel_count(); ++c) {
        if (channels[size_t(c)].type == PixelType::Uint)
            std::copy_n(image.uints(c), pixels, copy.uints(c));
        else
            std::copy_n(image.floats(c), pixels, copy.floats(c));
    }
    return copy;
}

OutputReport write_exr(const std::string& path, const FlatImage& image, const ExrHeader& header,
                       const OutputTypes& types)
{
    std::vector<PixelType> wanted;
    for (const Channel& c : image.channels())
        wanted.push_back(exr_output_type(types, c));
    // One type for every half and float channel is the writer's force_type; a mix needs a copy
    // of the image with those types.
    std::vector<PixelType> float_types;
    for (size_t c = 0; c < wanted.size(); ++c)
        if (wanted[c] != PixelType::Uint)
            float_types.push_back(wanted[c]);
    const bool one_type = std::adjacent_find(float_types.begin(), float_types.end(),
                                             std::not_equal_to<>()) == float_types.end();
    FlatWriteOptions options;
    if (one_type) {
        options.force_type = float_types.empty() ? PixelType::Uint : float_types.front();
        write_flat_exr(path, image, &header, options);
    } else {
        write_flat_exr(path, retyped(image, wanted), &header, options);
    }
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
                               const ExrHeader& header, const OutputSettings& settings)
{
    return is_exr(path) ? write_exr(path, image, header, settings.types)
                        : oiio_output_module().write(path, image, settings);
}

} // namespace oiio
FPC_NAMESPACE_END
