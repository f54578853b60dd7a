#include "commands_pvt.h"
#include "flat_output_pvt.h"
#include "primaries_pvt.h"

#include <fpc/error.h>
#include <fpc/exr_writer.h>

#include <algorithm>
#include <chrono>
#include <iomanip>
#include <ostream>

FPC_NAMESPACE_BEGIN
namespace oiio {

namespace {

using Clock = std::chrono::steady_clock;

std::string join(const std::vector<std::string>& names)
{
    std::string text;
    for (const std::string& n : names)
        text += (text.empty() ? "" : ", ") + n;
    return text;
}

/// `image`, or a copy of it with the channel types -d asks for (deep outputs keep the input's
/// types unless -d says otherwise).
DeepImage deep_retyped(const DeepImage& image, const OutputTypes& types)
{
    std::vector<Channel> channels = image.channels();
    for (Channel& c : channels)
        if (c.type != PixelType::Uint && !types.type_of(c.name).empty())
            c.type = exr_output_type(types, c);
        else if (c.type == PixelType::Uint)
            exr_output_type(types, c); // rejects -d ID=half
    DeepImage copy(image.data_window(), image.display_window(), channels);
    std::vector<uint32_t> counts(size_t(image.pixel_count()));
    for (int64_t p = 0; p < image.pixel_count(); ++p)
        counts[size_t(p)] = image.samples_in_pixel(p);
    copy.set_sample_counts(counts.data());
    const size_t samples = size_t(image.sample_count());
    for (int c = 0; c < image.channel_count(); ++c) {
        if (channels[size_t(c)].type == PixelType::Uint)
            std::copy_n(image.uints(c), samples, copy.uints(c));
        else
            std::copy_n(image.floats(c), samples, copy.floats(c));
    }
    copy.set_state(image.state());
    return copy;
}

bool types_change(const std::vector<Channel>& channels, const OutputTypes& types)
{
    return std::any_of(channels.begin(), channels.end(), [&](const Channel& c) {
        return c.type != PixelType::Uint && !types.type_of(c.name).empty() &&
               exr_output_type(types, c) != c.type;
    });
}

} // namespace

void write_image(StackImage& image, const std::string& path, const OutputTypes& types,
                 const Settings& settings, std::ostream& log)
{
    const Clock::time_point start = Clock::now();
    OutputReport report;
    ExrHeader header = image.header();
    if (image.colour_converted()) {
        // The input's chromaticities no longer describe the pixels; the output space's do,
        // when fpctool knows them.
        header = header.without_attribute("chromaticities")
                     .with_string_attribute("oiio:ColorSpace", image.colorspace());
        if (const auto xy =
                chromaticities_of(image.colorspace(), colour_config(settings.colorconfig)))
            header = header.with_chromaticities(*xy);
    }
    if (image.is_deep()) {
        if (!is_exr(path))
            throw UsageError("-o \"" + path + "\": " + image.label() +
                             " is deep; only EXR stores deep images (add --flatten before -o)");
        const DeepImage& deep = image.deep(settings.threads);
        if (types_change(deep.channels(), types))
            write_deep_exr(path, deep_retyped(deep, types), {}, &header);
        else
            write_deep_exr(path, deep, {}, &header);
        report.format = "openexr (deep)";
        for (const Channel& c : deep.channels())
            report.written.push_back(c.name);
    } else {
        OutputSettings output;
        output.types = types;
        output.colorspace = image.colorspace();
        output.pixel_aspect = header.pixel_aspect();
        report = write_flat_output(path, image.flat(), header, output);
    }
    if (!settings.verbose)
        return;
    log << std::fixed << std::setprecision(1) << "write \"" << path << "\" (" << report.format
        << "): " << join(report.written);
    if (!report.dropped.empty())
        log << "; dropped " << join(report.dropped) << " (not stored by this format)";
    log << ": " << std::chrono::duration<double, std::milli>(Clock::now() - start).count()
        << " ms\n";
    if (!report.note.empty())
        log << "  " << report.note << "\n";
}

} // namespace oiio
FPC_NAMESPACE_END
