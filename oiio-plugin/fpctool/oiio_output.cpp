// The OpenImageIO half of fpctool, a module loaded only when an output is not EXR: linking
// Debian's OpenImageIO into fpctool itself loads about 260 shared libraries at every start,
// 0.35-0.5 s and 120 MiB before main(), a fifth of a 40M-sample flatten.
#include "oiio_module_pvt.h"
#include "oiio_pictures_pvt.h"

#include <fpc/atomic_file.h>
#include <fpc/error.h>

#include <OpenImageIO/imageio.h>

#include <algorithm>
#include <cctype>

FPC_NAMESPACE_BEGIN
namespace oiio {
namespace {

/// The channels a non-EXR output may get, in file order.
constexpr const char* k_display_channels[] = {"R", "G", "B", "A"};

std::string oiio_message(const std::string& message)
{
    std::string m = message.empty() ? std::string("unknown OpenImageIO error") : message;
    std::replace(m.begin(), m.end(), '\n', ' ');
    while (!m.empty() && m.back() == ' ')
        m.pop_back();
    return m;
}

Box2i intersect(const Box2i& a, const Box2i& b)
{
    return {std::max(a.xmin, b.xmin), std::max(a.ymin, b.ymin), std::min(a.xmax, b.xmax),
            std::min(a.ymax, b.ymax)};
}

std::string describe(const Box2i& b)
{
    return "(" + std::to_string(b.xmin) + ", " + std::to_string(b.ymin) + ") - (" +
           std::to_string(b.xmax) + ", " + std::to_string(b.ymax) + ")";
}

/// -d's type name as OpenImageIO's TypeDesc (the names are oiiotool's, so TypeDesc parses them).
OIIO::TypeDesc type_named(const std::string& name, OIIO::TypeDesc fallback)
{
    return name.empty() ? fallback : OIIO::TypeDesc(name);
}

OutputReport write_with_oiio(const std::string& path, const FlatImage& image,
                             const OutputSettings& settings)
{
    AtomicFile temp(path); // declared first: removed after the writer has closed it
    auto out = OIIO::ImageOutput::create(path);
    if (!out)
        throw Error(ErrorCode::Io,
                    "cannot write \"" + path + "\": " + oiio_message(OIIO::geterror()));
    OutputReport report;
    report.format = out->format_name();

    std::vector<int> channels; // indices into image
    int alpha = -1;            // index into channels
    for (const char* name : k_display_channels) {
        const int c = image.find_channel(name);
        if (c < 0 || image.channels()[c].type == PixelType::Uint)
            continue;
        if (image.channels()[c].role == ChannelRole::Alpha) {
            if (!channels.empty() && !out->supports("alpha"))
                continue;
            alpha = int(channels.size());
        }
        channels.push_back(c);
    }
    if (channels.empty())
        throw Error(ErrorCode::Io, "cannot write \"" + path +
                                       "\": the image has none of the "
                                       "channels R, G, B, A");
    if (channels.size() == 1)
        alpha = -1; // a lone alpha is written as a grey image of it
    for (int c = 0; c < image.channel_count(); ++c)
        if (std::find(channels.begin(), channels.end(), c) == channels.end())
            report.dropped.push_back(image.channels()[c].name);

    const Box2i& data = image.data_window();
    const Box2i& display = image.display_window();
    report.window = out->supports("displaywindow") || display.empty() ? data : display;
    if (report.window != data)
        report.note = "written over the display window " + describe(display) +
                      " (the format has no data window; data window " + describe(data) + ")";

    bool any_float = false;
    for (int c : channels)
        any_float = any_float || image.channels()[c].type == PixelType::Float;
    const Box2i& w = report.window;
    const int nch = int(channels.size());
    const OIIO::TypeDesc default_type =
        type_named(settings.types.all, any_float ? OIIO::TypeDesc::FLOAT : OIIO::TypeDesc::HALF);
    OIIO::ImageSpec spec(w.width(), w.height(), nch, default_type);
    spec.x = w.xmin;
    spec.y = w.ymin;
    spec.full_x = display.xmin;
    spec.full_y = display.ymin;
    spec.full_width = display.width();
    spec.full_height = display.height();
    spec.channelnames.clear();
    bool per_channel = false;
    for (int c : channels) {
        const std::string& name = image.channels()[c].name;
        spec.channelnames.push_back(name);
        spec.channelformats.push_back(type_named(settings.types.type_of(name), default_type));
        per_channel = per_channel || spec.channelformats.back() != default_type;
        report.written.push_back(name);
    }
    if (!per_channel)
        spec.channelformats.clear();
    spec.alpha_channel = alpha;
    spec.attribute("oiio:ColorSpace",
                   settings.colorspace.empty() ? std::string("Linear") : settings.colorspace);
    spec.attribute("PixelAspectRatio", settings.pixel_aspect);
    spec.attribute("Software", "fpctool " FPC_VERSION_STRING);

    std::vector<float> pixels(size_t(w.area()) * size_t(nch), 0.0f);
    const Box2i common = intersect(w, data);
    for (int y = common.ymin; y <= common.ymax; ++y)
        for (int x = common.xmin; x <= common.xmax; ++x) {
            float* dst = &pixels[(size_t(y - w.ymin) * size_t(w.width()) + size_t(x - w.xmin)) *
                                 size_t(nch)];
            const int64_t p = image.pixel_index(x, y);
            for (int k = 0; k < nch; ++k)
                dst[k] = image.floats(channels[k])[p];
        }

    if (!out->open(temp.temp_path(), spec) ||
        !out->write_image(OIIO::TypeDesc::FLOAT, pixels.data()) || !out->close())
        throw Error(ErrorCode::Io,
                    "cannot write \"" + path + "\": " + oiio_message(out->geterror()));
    temp.commit();
    return report;
}

bool can_write(const std::string& path)
{
    if (OIIO::ImageOutput::create(path))
        return true;
    OIIO::geterror(); // clear it: the caller's message says more
    return false;
}

const OiioOutputModule k_module = {&write_with_oiio, &can_write, &write_heatmap_picture,
                                   &write_histogram_picture};

} // namespace
} // namespace oiio
FPC_NAMESPACE_END

extern "C" __attribute__((visibility("default"))) const fpc::oiio::OiioOutputModule*
fpctool_oiio_module()
{
    // OpenImageIO sizes OpenEXR's process-wide thread pool at its first EXR output (a heatmap to
    // .exr), to its own count: below fpc's with --threads above the core count, a shrink under
    // the other frames' reads and writes, which can hang them (exr_header.cpp). -1 makes
    // OpenImageIO leave the pool alone (its set_exr_threads() then asks for the 0 threads it
    // assumes were set) and fpc keeps sizing it. Set here, before OpenImageIO touches an EXR.
    OIIO::attribute("exr_threads", -1);
    return &fpc::oiio::k_module;
}
