// Deep and flat EXR writing on OpenEXR's C++ API, atomically (fpc/atomic_file.h).
#include "exr_header_pvt.h"

#include <fpc/atomic_file.h>
#include <fpc/exr_writer.h>

#include <Imath/half.h>
#include <OpenEXR/Iex.h>
#include <OpenEXR/ImfChannelList.h>
#include <OpenEXR/ImfDeepFrameBuffer.h>
#include <OpenEXR/ImfDeepImageStateAttribute.h>
#include <OpenEXR/ImfDeepScanLineOutputPart.h>
#include <OpenEXR/ImfDeepTiledOutputPart.h>
#include <OpenEXR/ImfFrameBuffer.h>
#include <OpenEXR/ImfMultiPartOutputFile.h>
#include <OpenEXR/ImfOutputPart.h>
#include <OpenEXR/ImfPartType.h>
#include <OpenEXR/ImfStdIO.h>
#include <OpenEXR/ImfTileDescription.h>

#include <algorithm>
#include <fstream>
#include <iterator>

FPC_NAMESPACE_BEGIN

using detail::in_quotes;

namespace {

constexpr const char* compression_names[] = {"none",  "rle", "zips", "zip",  "piz",
                                             "pxr24", "b44", "b44a", "dwaa", "dwab"};

// fpc's Compression lists OpenEXR's methods in OpenEXR's order.
static_assert(int(Compression::None) == Imf::NO_COMPRESSION &&
              int(Compression::Zips) == Imf::ZIPS_COMPRESSION &&
              int(Compression::Zip) == Imf::ZIP_COMPRESSION &&
              int(Compression::Dwab) == Imf::DWAB_COMPRESSION);
Imf::Compression to_imf(Compression c)
{
    return Imf::Compression(int(c));
}

Imath::Box2i to_imath(const Box2i& b)
{
    return Imath::Box2i({b.xmin, b.ymin}, {b.xmax, b.ymax});
}

// Rows written per call: about 64 chunks, enough to keep every encoding thread busy.
constexpr int chunks_per_step = 64;

// The attributes every part gets: the carried ones, then the windows, compression and line order
// that describe this image's storage.
Imf::Header base_header(const Box2i& data_window, const Box2i& display_window,
                        const ExrHeader* attributes, Compression compression)
{
    Imf::Header h(to_imath(display_window), to_imath(data_window));
    detail::copy_carried_attributes(attributes, h);
    h.displayWindow() = to_imath(display_window);
    h.dataWindow() = to_imath(data_window);
    h.compression() = to_imf(compression);
    h.lineOrder() = Imf::INCREASING_Y;
    return h;
}

Imf::Header deep_header(const DeepPart& part, const DeepWriteOptions& options)
{
    const DeepImage& image = *part.image;
    Imf::Header h = base_header(image.data_window(), image.display_window(), part.attributes,
                                options.compression);
    for (const Channel& c : image.channels())
        h.channels().insert(c.name, Imf::Channel(Imf::PixelType(int(c.type))));
    h.setType(options.tiled ? Imf::DEEPTILE : Imf::DEEPSCANLINE);
    if (options.tiled)
        h.setTileDescription(Imf::TileDescription(unsigned(std::max(0, options.tile_width)),
                                                  unsigned(std::max(0, options.tile_height))));
    if (image.state() != DeepState::Messy)
        h.insert("deepImageState",
                 Imf::DeepImageStateAttribute(Imf::DeepImageState(int(image.state()))));
    if (!part.name.empty())
        h.setName(part.name);
    return h;
}

// What one step of a deep write needs to live while the library encodes it.
struct WriteStep {
    std::vector<uint32_t> counts;
    std::vector<std::vector<half>> halves; ///< half copies of half channels: OpenEXR's writers
                                           ///< do not convert, unlike its readers
    std::vector<char*> pointers;
};

// The frame buffer for rows [y0, y1] of `image`.
Imf::DeepFrameBuffer step_frame_buffer(const DeepImage& image, int y0, int y1, WriteStep& step)
{
    const Box2i& w = image.data_window();
    const int64_t first = image.pixel_index(w.xmin, y0);
    const size_t npix = size_t(w.width()) * size_t(y1 - y0 + 1);
    const uint64_t* offsets = image.offsets() + first;
    step.counts.resize(npix);
    for (size_t p = 0; p < npix; ++p)
        step.counts[p] = uint32_t(offsets[p + 1] - offsets[p]);

    const uint64_t s0 = offsets[0], s1 = offsets[npix];
    step.halves.resize(image.channels().size());
    std::vector<detail::SampleArray> arrays;
    for (int c = 0; c < image.channel_count(); ++c) {
        switch (image.channels()[c].type) {
        case PixelType::Half:
            step.halves[c].assign(image.floats(c) + s0, image.floats(c) + s1);
            arrays.push_back({reinterpret_cast<char*>(step.halves[c].data()), Imf::HALF, 2});
            break;
        case PixelType::Float:
            arrays.push_back(
                {const_cast<char*>(reinterpret_cast<const char*>(image.floats(c) + s0)), Imf::FLOAT,
                 4});
            break;
        case PixelType::Uint:
            arrays.push_back({const_cast<char*>(reinterpret_cast<const char*>(image.uints(c) + s0)),
                              Imf::UINT, 4});
            break;
        }
    }
    step.pointers.resize(npix * arrays.size());
    detail::fill_pointer_tables(offsets, npix, arrays, step.pointers.data());
    return detail::deep_frame_buffer({w.xmin, y0, w.xmax, y1}, image.channels(), arrays,
                                     step.counts.data(), step.pointers.data());
}

void write_deep_scanlines(Imf::MultiPartOutputFile& file, int part, const DeepImage& image)
{
    Imf::DeepScanLineOutputPart out(file, part);
    const int rows = chunks_per_step * detail::lines_per_chunk(out.header().compression());
    WriteStep step;
    const Box2i& w = image.data_window();
    for (int y0 = w.ymin; y0 <= w.ymax; y0 += rows) {
        const int y1 = std::min(w.ymax, y0 + rows - 1);
        out.setFrameBuffer(step_frame_buffer(image, y0, y1, step));
        out.writePixels(y1 - y0 + 1);
    }
}

void write_deep_tiles(Imf::MultiPartOutputFile& file, int part, const DeepImage& image)
{
    Imf::DeepTiledOutputPart out(file, part);
    const int tile_rows = std::max(1, chunks_per_step / out.numXTiles(0));
    const int tile_height = int(out.tileYSize());
    WriteStep step;
    const Box2i& w = image.data_window();
    for (int ty = 0; ty < out.numYTiles(0); ty += tile_rows) {
        const int ty1 = std::min(out.numYTiles(0) - 1, ty + tile_rows - 1);
        const int y0 = w.ymin + ty * tile_height;
        const int y1 = std::min(w.ymax, w.ymin + (ty1 + 1) * tile_height - 1);
        out.setFrameBuffer(step_frame_buffer(image, y0, y1, step));
        out.writeTiles(0, out.numXTiles(0) - 1, ty, ty1);
    }
}

// Writes the parts described by `headers` to a temporary file beside `path`, with `write`
// filling in the pixels, and renames it onto `path` once everything is on disk.
template <class WritePixels>
void write_atomically(const std::string& path, const std::vector<Imf::Header>& headers,
                      WritePixels&& write)
{
    AtomicFile target(path);
    std::ofstream os(target.temp_path(), std::ios::binary | std::ios::trunc);
    if (!os)
        throw Error(ErrorCode::Io, "cannot open " + in_quotes(target.temp_path()) + " for writing");
    {
        Imf::StdOFStream stream(os, target.temp_path().c_str());
        Imf::MultiPartOutputFile file(stream, headers.data(), int(headers.size()), false,
                                      detail::set_library_threads(0));
        write(file);
    }
    // The file's destructor writes the chunk offset table and swallows any error while doing
    // so; the stream's sticky failure state still tells.
    os.close();
    if (os.fail())
        throw Error(ErrorCode::Io, "writing " + in_quotes(target.temp_path()) + " failed");
    target.commit();
}

// The library reports bad headers (windows, tile sizes, compressions a deep part cannot use,
// duplicate part names) as Iex::ArgExc: the caller's arguments, not the disk, are at fault.
bool is_argument_error()
{
    try {
        throw;
    } catch (const Iex::ArgExc&) {
        return true;
    } catch (...) {
        return false;
    }
}

[[noreturn]] void rethrow_write_error(const std::string& path)
{
    detail::rethrow_with_context(in_quotes(path),
                                 is_argument_error() ? ErrorCode::InvalidArgument : ErrorCode::Io);
}

void check_parts(const std::vector<DeepPart>& parts)
{
    if (parts.empty())
        throw Error(ErrorCode::InvalidArgument, "no parts to write");
    for (size_t p = 0; p < parts.size(); ++p) {
        if (!parts[p].image)
            throw Error(ErrorCode::InvalidArgument, "part " + std::to_string(p) + " has no image");
        if (parts.size() > 1 && parts[p].name.empty())
            throw Error(ErrorCode::InvalidArgument,
                        "part " + std::to_string(p) +
                            " has no name (multipart files need one per part)");
    }
}

Imf::PixelType flat_type(PixelType stored, PixelType forced)
{
    if (stored == PixelType::Uint || forced == PixelType::Uint)
        return Imf::PixelType(int(stored));
    return Imf::PixelType(int(forced));
}

} // namespace

const char* to_string(Compression c) noexcept
{
    const auto i = size_t(c);
    return i < std::size(compression_names) ? compression_names[i] : "unknown";
}

Compression parse_compression(const std::string& name)
{
    for (size_t i = 0; i < std::size(compression_names); ++i)
        if (name == compression_names[i])
            return Compression(i);
    std::string known;
    for (const char* n : compression_names)
        known += std::string(known.empty() ? "" : ", ") + n;
    throw Error(ErrorCode::InvalidArgument,
                "unknown compression " + in_quotes(name) + " (expected one of " + known + ")");
}

void write_deep_exr(const std::string& path, const DeepImage& image,
                    const DeepWriteOptions& options, const ExrHeader* attributes)
{
    write_deep_exr(path, {DeepPart{&image, std::string(), attributes}}, options);
}

void write_deep_exr(const std::string& path, const std::vector<DeepPart>& parts,
                    const DeepWriteOptions& options)
{
    try {
        check_parts(parts);
        std::vector<Imf::Header> headers;
        for (const DeepPart& part : parts)
            headers.push_back(deep_header(part, options));
        write_atomically(path, headers, [&](Imf::MultiPartOutputFile& file) {
            for (size_t p = 0; p < parts.size(); ++p) {
                if (options.tiled)
                    write_deep_tiles(file, int(p), *parts[p].image);
                else
                    write_deep_scanlines(file, int(p), *parts[p].image);
            }
        });
    } catch (...) {
        rethrow_write_error(path);
    }
}

void write_flat_exr(const std::string& path, const FlatImage& image, const ExrHeader* attributes,
                    const FlatWriteOptions& options)
{
    try {
        Imf::Header h = base_header(image.data_window(), image.display_window(), attributes,
                                    options.compression);
        h.setType(Imf::SCANLINEIMAGE);
        const Box2i& w = image.data_window();
        std::vector<std::vector<half>> halves(image.channels().size());
        Imf::FrameBuffer fb;
        for (int c = 0; c < image.channel_count(); ++c) {
            const Channel& ch = image.channels()[c];
            const Imf::PixelType type = flat_type(ch.type, options.force_type);
            h.channels().insert(ch.name, Imf::Channel(type));
            const void* data = ch.type == PixelType::Uint ? static_cast<const void*>(image.uints(c))
                                                          : image.floats(c);
            size_t stride = 4;
            if (type == Imf::HALF) { // OpenEXR's writers do not convert
                halves[c].assign(image.floats(c), image.floats(c) + image.pixel_count());
                data = halves[c].data();
                stride = 2;
            }
            fb.insert(ch.name,
                      Imf::Slice(type, detail::slice_base(data, w.xmin, w.ymin, w.width(), stride),
                                 stride, stride * size_t(w.width())));
        }
        write_atomically(path, {h}, [&](Imf::MultiPartOutputFile& file) {
            Imf::OutputPart out(file, 0);
            out.setFrameBuffer(fb);
            out.writePixels(w.height());
        });
    } catch (...) {
        rethrow_write_error(path);
    }
}

FPC_NAMESPACE_END
