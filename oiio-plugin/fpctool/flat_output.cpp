#include "command_line_pvt.h"
#include "flat_output_pvt.h"

#include <fpc/error.h>
#include <fpc/exr_writer.h>

#include <OpenImageIO/imageio.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <filesystem>
#include <system_error>

FPC_NAMESPACE_BEGIN
namespace oiio {

namespace {

/// The channels a non-EXR output may get, in file order.
constexpr const char* k_display_channels[] = {"R", "G", "B", "A"};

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

/// A temporary file next to the destination, with the same extension (so that a writer chosen
/// by extension accepts it), removed unless commit() renames it onto the destination.
class TemporaryFile {
public:
    explicit TemporaryFile(const std::string& destination) : m_destination(destination)
    {
        const std::filesystem::path dest(destination);
        const std::string name = "." + dest.filename().string() + ".fpctool-" +
                                 std::to_string(::getpid()) + dest.extension().string();
        m_path = (dest.parent_path() / name).string();
    }
    ~TemporaryFile()
    {
        if (!m_committed) {
            std::error_code ec;
            std::filesystem::remove(m_path, ec);
        }
    }
    TemporaryFile(const TemporaryFile&) = delete;
    TemporaryFile& operator=(const TemporaryFile&) = delete;

    const std::string& path() const { return m_path; }

    void commit()
    {
        std::error_code ec;
        std::filesystem::rename(m_path, m_destination, ec);
        if (ec)
            throw Error(ErrorCode::Io, "cannot write \"" + m_destination + "\": " + ec.message());
        m_committed = true;
    }

private:
    std::string m_destination;
    std::string m_path;
    bool m_committed = false;
};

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

OutputReport write_with_oiio(const std::string& path, const FlatImage& image)
{
    TemporaryFile temp(path); // declared first: removed after the writer has closed it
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
    OIIO::ImageSpec spec(w.width(), w.height(), nch,
                         any_float ? OIIO::TypeDesc::FLOAT : OIIO::TypeDesc::HALF);
    spec.x = w.xmin;
    spec.y = w.ymin;
    spec.full_x = display.xmin;
    spec.full_y = display.ymin;
    spec.full_width = display.width();
    spec.full_height = display.height();
    spec.channelnames.clear();
    for (int c : channels) {
        spec.channelnames.push_back(image.channels()[c].name);
        report.written.push_back(image.channels()[c].name);
    }
    spec.alpha_channel = alpha;
    spec.attribute("oiio:ColorSpace", "Linear");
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

    if (!out->open(temp.path(), spec) || !out->write_image(OIIO::TypeDesc::FLOAT, pixels.data()) ||
        !out->close())
        throw Error(ErrorCode::Io,
                    "cannot write \"" + path + "\": " + oiio_message(out->geterror()));
    temp.commit();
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
    if (!OIIO::ImageOutput::create(path)) {
        OIIO::geterror(); // clear it: the message below says more
        const std::string ext = lower_extension(path);
        throw UsageError("cannot write \"" + path + "\": " +
                         (ext.empty() ? std::string("the name has no extension to pick a format")
                                      : "OpenImageIO has no writer for \"" + ext + "\" files"));
    }
}

OutputReport write_flat_output(const std::string& path, const FlatImage& image,
                               const ExrHeader& header, PixelType exr_type)
{
    return is_exr(path) ? write_exr(path, image, header, exr_type) : write_with_oiio(path, image);
}

} // namespace oiio
FPC_NAMESPACE_END
