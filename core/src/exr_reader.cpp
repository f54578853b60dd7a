// Deep (and flat reference) EXR reading on OpenEXR's C++ API.
//
// A band is read in two passes, as OpenEXR's deep API requires: the sample counts of its rows,
// then (after DeepImage::set_sample_counts has laid out the planar arrays) the samples, through
// a DeepFrameBuffer of per-pixel pointers into those arrays. The library decompresses the
// chunks of one readPixels/readTiles call on its global thread pool.
//
// Deep scanline parts with NONE or ZIPS compression (one scanline per chunk: what real deep files
// use) take a fast path instead (deep_chunk_decoder_pvt.h): each chunk of a band is read raw once,
// its count table decoded, the band laid out, and its samples decoded straight into the planar
// arrays, in parallel on oneTBB.
#include "deep_chunk_decoder_pvt.h"
#include "exr_header_pvt.h"

#include <fpc/exr_reader.h>
#include <fpc/exr_writer.h>

#include <OpenEXR/Iex.h>
#include <OpenEXR/ImfChannelList.h>
#include <OpenEXR/ImfDeepFrameBuffer.h>
#include <OpenEXR/ImfDeepImageStateAttribute.h>
#include <OpenEXR/ImfDeepScanLineInputPart.h>
#include <OpenEXR/ImfDeepTiledInputPart.h>
#include <OpenEXR/ImfFrameBuffer.h>
#include <OpenEXR/ImfInputPart.h>
#include <OpenEXR/ImfMultiPartInputFile.h>
#include <OpenEXR/ImfPartType.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>

FPC_NAMESPACE_BEGIN

using detail::in_quotes;
using detail::part_label;
using detail::slice_base;

namespace {

constexpr uint32_t exr_magic = 20000630;

// Deflate cannot expand data by more than about 1032:1 and RLE by more than 64:1, so sample
// counts whose pixel data would need more than this many times the file's size are corrupt.
constexpr double max_expansion = 1100;

Box2i to_box(const Imath::Box2i& b)
{
    return {b.min.x, b.min.y, b.max.x, b.max.y};
}

// The library's own message for an empty or foreign file ("Cannot read image file ... is not
// an image file") is vaguer than this early check, which costs one 4-byte read.
// Like every helper below, it throws messages without the file name: the entry points add it.
void check_exr_magic(const std::string& path)
{
    if (std::filesystem::is_directory(path))
        throw Error(ErrorCode::Io, "is a folder, not a file");
    std::ifstream in(path, std::ios::binary);
    if (!in) {
        const int err = errno;
        throw Error(ErrorCode::Io, std::string("cannot open: ") + std::strerror(err));
    }
    unsigned char b[4] = {};
    in.read(reinterpret_cast<char*>(b), sizeof b);
    if (in.gcount() == 0)
        throw Error(ErrorCode::Corrupt, "empty file (0 bytes)");
    const uint32_t magic = b[0] | uint32_t(b[1]) << 8 | uint32_t(b[2]) << 16 | uint32_t(b[3]) << 24;
    if (in.gcount() < 4 || magic != exr_magic)
        throw Error(ErrorCode::Corrupt, "not an OpenEXR file");
}

std::vector<Channel> channel_table(const Imf::ChannelList& list)
{
    std::vector<ChannelSpec> specs;
    for (auto it = list.begin(); it != list.end(); ++it) {
        const int type = it.channel().type;
        if (type < Imf::UINT || type > Imf::FLOAT)
            throw Error(ErrorCode::Corrupt, "channel " + in_quotes(it.name()) +
                                                " has unknown pixel type " + std::to_string(type));
        specs.push_back({it.name(), PixelType(type)});
    }
    return make_channel_table(specs);
}

std::string part_name(const Imf::Header& h)
{
    return h.hasName() ? h.name() : std::string();
}

void read_state(const Imf::Header& h, ExrPartInfo& info)
{
    const auto* attr = h.findTypedAttribute<Imf::DeepImageStateAttribute>("deepImageState");
    info.has_state = attr != nullptr;
    // A value outside the enumeration promises nothing.
    if (attr && int(attr->value()) <= int(DeepState::Tidy))
        info.state = DeepState(attr->value());
}

ExrPartInfo make_part_info(const Imf::Header& h, int index)
{
    ExrPartInfo info;
    info.index = index;
    info.name = part_name(h);
    info.tiled = h.hasType() ? Imf::isTiled(h.type()) : h.hasTileDescription();
    info.type = h.hasType() ? h.type() : info.tiled ? Imf::TILEDIMAGE : Imf::SCANLINEIMAGE;
    info.deep = Imf::isDeepData(info.type);
    if (info.tiled) {
        info.tile_width = int(h.tileDescription().xSize);
        info.tile_height = int(h.tileDescription().ySize);
    }
    info.compression = detail::compression_name(h.compression());
    info.data_window = to_box(h.dataWindow());
    info.display_window = to_box(h.displayWindow());
    info.channels = channel_table(h.channels());
    read_state(h, info);
    info.rows_per_chunk = info.tiled ? info.tile_height : detail::lines_per_chunk(h.compression());
    info.header = detail::make_exr_header(h);
    return info;
}

void check_part_index(int part, int parts)
{
    if (part < 0 || part >= parts)
        throw Error(ErrorCode::InvalidArgument,
                    "part " + std::to_string(part) + " does not exist (the file has " +
                        std::to_string(parts) + (parts == 1 ? " part)" : " parts)"));
}

int find_part(const Imf::MultiPartInputFile& file, std::string_view name)
{
    std::string names;
    for (int p = 0; p < file.parts(); ++p) {
        const std::string existing = part_name(file.header(p));
        if (existing == name)
            return p;
        names += (p ? ", " : "") + in_quotes(existing);
    }
    throw Error(ErrorCode::InvalidArgument,
                "no part named " + in_quotes(std::string(name)) + "; the parts are " + names);
}

// Bytes a read can get: available memory plus free swap, from /proc/meminfo; all physical memory
// where that file cannot be read.
uint64_t memory_limit()
{
    std::ifstream meminfo("/proc/meminfo");
    uint64_t total_kib = 0;
    bool found = false;
    std::string key;
    uint64_t kib = 0;
    std::string unit;
    while (meminfo >> key >> kib >> unit) {
        if (key == "MemAvailable:" || key == "SwapFree:") {
            total_kib += kib;
            found = true;
        }
    }
    if (found)
        return total_kib * 1024;
    return uint64_t(::sysconf(_SC_PHYS_PAGES)) * uint64_t(::sysconf(_SC_PAGE_SIZE));
}

std::string gib(double bytes)
{
    char text[32];
    std::snprintf(text, sizeof text, "%.1f GiB", bytes / double(uint64_t(1) << 30));
    return text;
}

// Bytes of one sample over all channels, in memory (4 each) and in the file.
size_t memory_bytes_per_sample(const std::vector<Channel>& channels)
{
    return 4 * channels.size();
}
size_t file_bytes_per_sample(const std::vector<Channel>& channels)
{
    size_t bytes = 0;
    for (const Channel& c : channels)
        bytes += c.type == PixelType::Half ? 2 : 4;
    return bytes;
}

std::string rows_text(int y0, int y1)
{
    return y0 == y1 ? "scanline " + std::to_string(y0)
                    : "scanlines " + std::to_string(y0) + " to " + std::to_string(y1);
}

// Whether the exception being handled is the library's complaint about the file's contents
// (as opposed to a system error, memory, or one of ours).
bool is_decode_error()
{
    try {
        throw;
    } catch (const Iex::ErrnoExc&) {
        return false;
    } catch (const Iex::BaseExc&) {
        return true;
    } catch (...) {
        return false;
    }
}

// Copies rows [y0, y1] of `src` (full width) into a new image: those rows' samples are one
// contiguous range of every channel array.
DeepImage crop_rows(const DeepImage& src, int y0, int y1)
{
    const Box2i& w = src.data_window();
    DeepImage out({w.xmin, y0, w.xmax, y1}, src.display_window(), src.channels());
    const int64_t first = src.pixel_index(w.xmin, y0);
    std::vector<uint32_t> counts(size_t(out.pixel_count()));
    for (size_t p = 0; p < counts.size(); ++p)
        counts[p] = src.samples_in_pixel(first + int64_t(p));
    out.set_sample_counts(counts.data());
    out.set_state(src.state());
    const uint64_t s0 = src.offsets()[first];
    for (int c = 0; c < src.channel_count(); ++c) {
        if (out.channels()[c].type == PixelType::Uint)
            std::copy_n(src.uints(c) + s0, out.sample_count(), out.uints(c));
        else
            std::copy_n(src.floats(c) + s0, out.sample_count(), out.floats(c));
    }
    return out;
}

} // namespace

std::vector<ExrPartInfo> read_exr_parts(const std::string& path)
{
    try {
        check_exr_magic(path);
        Imf::MultiPartInputFile file(path.c_str(), 0);
        std::vector<ExrPartInfo> parts;
        for (int p = 0; p < file.parts(); ++p)
            parts.push_back(make_part_info(file.header(p), p));
        return parts;
    } catch (...) {
        detail::rethrow_with_context(in_quotes(path), ErrorCode::Corrupt);
    }
}

namespace {

// The library's objects for one deep part of an open file.
struct OpenPart {
    Imf::MultiPartInputFile file;
    std::unique_ptr<Imf::DeepScanLineInputPart> scanlines; ///< one of these two is set
    std::unique_ptr<Imf::DeepTiledInputPart> tiles;

    OpenPart(const std::string& path, int threads) : file(path.c_str(), threads) {}
    void attach(int part, bool tiled)
    {
        if (tiled)
            tiles = std::make_unique<Imf::DeepTiledInputPart>(file, part);
        else
            scanlines = std::make_unique<Imf::DeepScanLineInputPart>(file, part);
    }
};

} // namespace

struct DeepExrReader::Impl {
    std::string path;
    std::string label; ///< "path" part n ("name"), the start of every message
    ExrPartInfo info;
    uint64_t file_size = 0;
    int threads = 1;
    std::unique_ptr<OpenPart> lib;
    std::unique_ptr<detail::DeepChunkBandReader> fast; ///< set where the fast path applies
    std::vector<char*> pointers;       ///< per-pixel sample pointers of the rows being decoded
    std::vector<uint32_t> step_counts; ///< their sample counts, as the library reads them again

    void open_file(const std::string& p, int thread_request);
    void open_part(int part);
    void recover() noexcept;
    void check_rows(int y0, int y1) const;
    int chunk_first(int y) const;
    int chunk_last(int y) const;
    int region_start(int y) const;
    int region_end(int y) const;
    int tile_row(int y) const;
    void load_counts(const Imf::DeepFrameBuffer& fb, int y0, int y1);
    void read_counts(const Box2i& region, uint32_t* counts);
    void check_sample_total(const std::vector<uint32_t>& counts) const;
    int step_end(int y, int last) const;
    std::vector<detail::SampleArray> sample_arrays(DeepImage* image, int y0) const;
    void read_samples(int y0, int y1);
    void allocate(DeepImage& image, const Box2i& region, const std::vector<uint32_t>& counts) const;
    void decode_step(DeepImage& image, const uint32_t* counts, int s0, int s1);
    bool use_fast_path() const;
    void read_region_fast(int r0, int r1, DeepImage& image);
    void read_region(int r0, int r1, DeepImage& image);
    void read_band(int y0, int y1, DeepImage& band);
    std::string locate_failure(int y0, int y1);
    [[noreturn]] void rethrow_band_error(int y0, int y1);
};

void DeepExrReader::Impl::open_file(const std::string& p, int thread_request)
{
    path = p;
    label = in_quotes(path);
    check_exr_magic(path);
    file_size = std::filesystem::file_size(path);
    threads = detail::set_library_threads(thread_request);
    lib = std::make_unique<OpenPart>(path, threads);
}

void DeepExrReader::Impl::open_part(int part)
{
    check_part_index(part, lib->file.parts());
    label = part_label(path, part, part_name(lib->file.header(part)));
    info = make_part_info(lib->file.header(part), part);
    if (!info.deep)
        throw Error(ErrorCode::NotDeep, "not a deep part (type " + in_quotes(info.type) + ")");
    if (info.rows_per_chunk < 1 || info.data_window.empty())
        throw Error(ErrorCode::Corrupt, "invalid tile size or data window");
    lib->attach(part, info.tiled);
    const Imf::Header& header = lib->file.header(part);
    if (detail::deep_chunk_fast_path_applies(info.tiled, header.compression())) {
        detail::DeepChunkFormat format;
        format.xmin = info.data_window.xmin;
        format.width = info.data_window.width();
        format.zips = header.compression() == Imf::ZIPS_COMPRESSION;
        for (const Channel& c : info.channels)
            format.types.push_back(c.type);
        fast = std::make_unique<detail::DeepChunkBandReader>(std::move(format), file_size, threads);
    }
}

// After the library fails inside a read, its part object keeps the failure (a flag in a line
// buffer) and reports it again from the next read, whatever that reads. A fresh file object
// starts clean; if the file cannot be opened again, the old one stays.
void DeepExrReader::Impl::recover() noexcept
{
    try {
        auto fresh = std::make_unique<OpenPart>(path, threads);
        fresh->attach(info.index, info.tiled);
        lib = std::move(fresh);
    } catch (...) {
    }
}

DeepExrReader::DeepExrReader(const std::string& path, int part, int threads)
    : m_impl(std::make_unique<Impl>())
{
    try {
        m_impl->open_file(path, threads);
        m_impl->open_part(part);
    } catch (...) {
        detail::rethrow_with_context(m_impl->label, ErrorCode::Corrupt);
    }
}

DeepExrReader::DeepExrReader(const std::string& path, std::string_view part_name, int threads)
    : m_impl(std::make_unique<Impl>())
{
    try {
        m_impl->open_file(path, threads);
        m_impl->open_part(find_part(m_impl->lib->file, part_name));
    } catch (...) {
        detail::rethrow_with_context(m_impl->label, ErrorCode::Corrupt);
    }
}

DeepExrReader::~DeepExrReader() = default;
DeepExrReader::DeepExrReader(DeepExrReader&&) noexcept = default;
DeepExrReader& DeepExrReader::operator=(DeepExrReader&&) noexcept = default;

const std::string& DeepExrReader::path() const
{
    return m_impl->path;
}
const ExrPartInfo& DeepExrReader::info() const
{
    return m_impl->info;
}

void DeepExrReader::Impl::check_rows(int y0, int y1) const
{
    const Box2i& w = info.data_window;
    if (y0 > y1 || y0 < w.ymin || y1 > w.ymax)
        throw Error(ErrorCode::InvalidArgument,
                    label + ": rows " + std::to_string(y0) + " to " + std::to_string(y1) +
                        " are not inside the data window's rows " + std::to_string(w.ymin) +
                        " to " + std::to_string(w.ymax));
}

// First and last row of the chunk (scanline block or tile row) that holds row y.
int DeepExrReader::Impl::chunk_first(int y) const
{
    const int ymin = info.data_window.ymin;
    return ymin + (y - ymin) / info.rows_per_chunk * info.rows_per_chunk;
}

int DeepExrReader::Impl::chunk_last(int y) const
{
    return std::min(info.data_window.ymax, chunk_first(y) + info.rows_per_chunk - 1);
}

// Rows a read covering row y starts or ends at: whole tile rows for tiled parts; any row for
// scanline parts, whose reader crops partly read chunks itself.
int DeepExrReader::Impl::region_start(int y) const
{
    return info.tiled ? chunk_first(y) : y;
}
int DeepExrReader::Impl::region_end(int y) const
{
    return info.tiled ? chunk_last(y) : y;
}

// Asks the library for the sample counts of rows [y0, y1] (whole tile rows for a tiled part)
// through `fb`, whose sample count slice covers those rows.
void DeepExrReader::Impl::load_counts(const Imf::DeepFrameBuffer& fb, int y0, int y1)
{
    if (info.tiled) {
        lib->tiles->setFrameBuffer(fb);
        lib->tiles->readPixelSampleCounts(0, lib->tiles->numXTiles(0) - 1, tile_row(y0),
                                          tile_row(y1));
    } else {
        lib->scanlines->setFrameBuffer(fb);
        lib->scanlines->readPixelSampleCounts(y0, y1);
    }
}

int DeepExrReader::Impl::tile_row(int y) const
{
    return (y - info.data_window.ymin) / info.tile_height;
}

// The sample counts of `region` (whole rows), through a frame buffer without channels.
void DeepExrReader::Impl::read_counts(const Box2i& region, uint32_t* counts)
{
    load_counts(detail::deep_frame_buffer(region, info.channels, {}, counts, nullptr), region.ymin,
                region.ymax);
}

// Refuses sample counts that cannot be held (OutOfMemory) or that the file is too small to
// hold (Corrupt) before anything is allocated for them.
void DeepExrReader::Impl::check_sample_total(const std::vector<uint32_t>& counts) const
{
    uint64_t total = 0;
    for (uint32_t n : counts)
        total += n;
    // In double: absurd counts must not overflow the product.
    const double need = double(total) * double(memory_bytes_per_sample(info.channels));
    const uint64_t limit = memory_limit();
    if (need > double(limit))
        throw Error(ErrorCode::OutOfMemory, std::to_string(total) + " samples need " + gib(need) +
                                                " but only " + gib(double(limit)) +
                                                " of memory is available");
    if (double(total) * double(file_bytes_per_sample(info.channels)) >
        double(file_size) * max_expansion)
        throw Error(ErrorCode::Corrupt, "sample counts claim " + std::to_string(total) +
                                            " samples, far more than the file's " +
                                            std::to_string(file_size) + " bytes can hold");
}

// Rows are decoded in steps that keep the per-pixel pointer tables within this many bytes (a
// step of a few hundred rows of a 2K image, hundreds of chunks: plenty to keep every decoding
// thread busy), however large the band.
constexpr size_t pointer_budget = size_t(32) << 20;

// Last row of the step that starts at row y, in whole chunks, at most `last`.
int DeepExrReader::Impl::step_end(int y, int last) const
{
    const size_t row_bytes = size_t(info.data_window.width()) *
                             std::max<size_t>(1, info.channels.size()) * sizeof(char*);
    const int chunks = std::max(1, int(pointer_budget / row_bytes) / info.rows_per_chunk);
    return std::min(last, chunk_first(y) + chunks * info.rows_per_chunk - 1);
}

// How the library sees each channel: half and float as FLOAT (it converts half), UINT as UINT.
// `first` points at the sample of row y0's first pixel, or is null without an image.
std::vector<detail::SampleArray> DeepExrReader::Impl::sample_arrays(DeepImage* image, int y0) const
{
    std::vector<detail::SampleArray> arrays;
    const uint64_t first =
        image ? image->offsets()[image->pixel_index(info.data_window.xmin, y0)] : 0;
    for (int c = 0; c < int(info.channels.size()); ++c) {
        const bool uint = info.channels[c].type == PixelType::Uint;
        char* data = nullptr;
        if (image)
            data = uint ? reinterpret_cast<char*>(image->uints(c))
                        : reinterpret_cast<char*>(image->floats(c));
        arrays.push_back({data ? data + first * 4 : nullptr, uint ? Imf::UINT : Imf::FLOAT, 4});
    }
    return arrays;
}

void DeepExrReader::Impl::read_samples(int y0, int y1)
{
    if (info.tiled)
        lib->tiles->readTiles(0, lib->tiles->numXTiles(0) - 1, tile_row(y0), tile_row(y1));
    else
        lib->scanlines->readPixels(y0, y1);
}

// Lays `image` out by `counts`, once they are known to be sane, reusing its memory.
void DeepExrReader::Impl::allocate(DeepImage& image, const Box2i& region,
                                   const std::vector<uint32_t>& counts) const
{
    check_sample_total(counts);
    image.reset(region, info.display_window, info.channels);
    image.set_sample_counts(counts.data());
    image.set_state(info.state);
}

// Decodes rows [s0, s1] of `image`, whose arrays were laid out by `counts` (one per pixel of the
// image), through a frame buffer of its own.
void DeepExrReader::Impl::decode_step(DeepImage& image, const uint32_t* counts, int s0, int s1)
{
    const Box2i rows{info.data_window.xmin, s0, info.data_window.xmax, s1};
    const size_t npix = size_t(rows.area());
    const int64_t first = image.pixel_index(rows.xmin, s0);
    const std::vector<detail::SampleArray> arrays = sample_arrays(&image, s0);
    pointers.resize(npix * arrays.size());
    detail::fill_pointer_tables(image.offsets() + first, npix, arrays, pointers.data());
    step_counts.resize(npix);
    // setFrameBuffer makes the library forget the counts it has read, so they are read again
    // through this frame buffer. They must be the counts the arrays were laid out by, or
    // samples would land outside them (the file may have changed since).
    load_counts(
        detail::deep_frame_buffer(rows, info.channels, arrays, step_counts.data(), pointers.data()),
        s0, s1);
    if (!std::equal(step_counts.begin(), step_counts.end(), counts + first))
        throw Error(ErrorCode::Corrupt,
                    "the sample counts of " + rows_text(s0, s1) + " changed between two reads");
    read_samples(s0, s1);
}

bool DeepExrReader::Impl::use_fast_path() const
{
    return fast && lib->scanlines && detail::deep_chunk_fast_path_enabled();
}

// Rows [r0, r1] of a scanline part through the fast path: every chunk read once.
void DeepExrReader::Impl::read_region_fast(int r0, int r1, DeepImage& image)
{
    const Box2i region{info.data_window.xmin, r0, info.data_window.xmax, r1};
    std::vector<uint32_t> counts(size_t(region.area()));
    fast->read_counts(*lib->scanlines, r0, r1, counts.data());
    allocate(image, region, counts);
    fast->read_samples(*lib->scanlines, image);
}

// Rows [r0, r1], which for a tiled part must be whole tile rows. When they fit one step, the
// counts are read once, through the frame buffer that then reads the samples (its pointer
// tables are filled in between); otherwise they are read for the whole region first, to lay the
// image out, and again step by step.
void DeepExrReader::Impl::read_region(int r0, int r1, DeepImage& image)
{
    if (use_fast_path()) {
        read_region_fast(r0, r1, image);
        return;
    }
    const Box2i region{info.data_window.xmin, r0, info.data_window.xmax, r1};
    std::vector<uint32_t> counts(size_t(region.area()));
    if (step_end(r0, r1) == r1) {
        std::vector<detail::SampleArray> arrays = sample_arrays(nullptr, r0);
        pointers.resize(counts.size() * arrays.size());
        load_counts(detail::deep_frame_buffer(region, info.channels, arrays, counts.data(),
                                              pointers.data()),
                    r0, r1);
        allocate(image, region, counts);
        arrays = sample_arrays(&image, r0);
        detail::fill_pointer_tables(image.offsets(), counts.size(), arrays, pointers.data());
        read_samples(r0, r1);
        return;
    }
    read_counts(region, counts.data());
    allocate(image, region, counts);
    for (int s0 = r0; s0 <= r1; s0 = step_end(s0, r1) + 1)
        decode_step(image, counts.data(), s0, step_end(s0, r1));
}

void DeepExrReader::Impl::read_band(int y0, int y1, DeepImage& band)
{
    const int r0 = region_start(y0);
    const int r1 = region_end(y1);
    if (r0 == y0 && r1 == y1) {
        read_region(r0, r1, band);
        return;
    }
    DeepImage region;
    read_region(r0, r1, region);
    band = crop_rows(region, y0, y1);
}

// Decodes rows [y0, y1] chunk by chunk (tile row by tile row) to name the first one that fails,
// starting afresh before and after (see recover()).
std::string DeepExrReader::Impl::locate_failure(int y0, int y1)
{
    recover();
    for (int y = y0; y <= y1; y = chunk_last(y) + 1) {
        try {
            DeepImage scratch;
            read_region(region_start(y), info.tiled ? chunk_last(y) : std::min(chunk_last(y), y1),
                        scratch);
        } catch (...) {
            recover();
            return (info.tiled ? "corrupt tile row at " : "corrupt chunk at ") +
                   rows_text(chunk_first(y), chunk_last(y));
        }
    }
    return "corrupt data in " + rows_text(y0, y1);
}

void DeepExrReader::Impl::rethrow_band_error(int y0, int y1)
{
    try {
        throw;
    } catch (const detail::DeepChunkError&) {
        // The fast path's own message already names the chunk.
        detail::rethrow_with_context(label, ErrorCode::Corrupt);
    } catch (...) {
    }
    const std::string where =
        is_decode_error() ? locate_failure(y0, y1) : "reading " + rows_text(y0, y1);
    detail::rethrow_with_context(label + ": " + where, ErrorCode::Corrupt);
}

void DeepExrReader::read_sample_counts(int y0, int y1, uint32_t* counts)
{
    m_impl->check_rows(y0, y1);
    const Box2i& w = m_impl->info.data_window;
    try {
        const Box2i region{w.xmin, m_impl->region_start(y0), w.xmax, m_impl->region_end(y1)};
        if (region.ymin == y0 && region.ymax == y1) {
            m_impl->read_counts(region, counts);
            return;
        }
        std::vector<uint32_t> all(size_t(region.area()));
        m_impl->read_counts(region, all.data());
        std::copy_n(all.data() + size_t(y0 - region.ymin) * size_t(region.width()),
                    size_t(y1 - y0 + 1) * size_t(region.width()), counts);
    } catch (...) {
        m_impl->recover();
        detail::rethrow_with_context(m_impl->label + ": reading the sample counts of " +
                                         rows_text(y0, y1),
                                     ErrorCode::Corrupt);
    }
}

DeepImage DeepExrReader::read_rows(int y0, int y1)
{
    DeepImage band;
    read_rows(y0, y1, band);
    return band;
}

void DeepExrReader::read_rows(int y0, int y1, DeepImage& band)
{
    m_impl->check_rows(y0, y1);
    try {
        m_impl->read_band(y0, y1, band);
    } catch (...) {
        m_impl->rethrow_band_error(y0, y1);
    }
}

DeepImage DeepExrReader::read_all()
{
    return read_rows(m_impl->info.data_window.ymin, m_impl->info.data_window.ymax);
}

namespace {

FlatImage read_flat_part(Imf::MultiPartInputFile& file, int part)
{
    const ExrPartInfo info = make_part_info(file.header(part), part);
    if (info.deep)
        throw Error(ErrorCode::InvalidArgument, "a deep part; read it with DeepExrReader");
    const Imf::ChannelList& list = file.header(part).channels();
    for (auto it = list.begin(); it != list.end(); ++it)
        if (it.channel().xSampling != 1 || it.channel().ySampling != 1)
            throw Error(ErrorCode::InvalidInput, "channel " + in_quotes(it.name()) +
                                                     " is subsampled, which fpc does not read");
    FlatImage image(info.data_window, info.display_window, info.channels);
    const Box2i& w = info.data_window;
    Imf::FrameBuffer fb;
    for (int c = 0; c < image.channel_count(); ++c) {
        const bool uint = image.channels()[c].type == PixelType::Uint;
        void* data =
            uint ? static_cast<void*>(image.uints(c)) : static_cast<void*>(image.floats(c));
        fb.insert(image.channels()[c].name,
                  Imf::Slice(uint ? Imf::UINT : Imf::FLOAT,
                             slice_base(data, w.xmin, w.ymin, w.width(), 4), 4,
                             size_t(4) * size_t(w.width())));
    }
    Imf::InputPart in(file, part);
    in.setFrameBuffer(fb);
    in.readPixels(w.ymin, w.ymax);
    return image;
}

} // namespace

std::string part_label(const std::string& path, const ExrPartInfo& info)
{
    return detail::part_label(path, info.index, info.name);
}

FlatImage read_flat_exr(const std::string& path, int part)
{
    std::string label = in_quotes(path);
    try {
        check_exr_magic(path);
        Imf::MultiPartInputFile file(path.c_str(), detail::set_library_threads(0));
        check_part_index(part, file.parts());
        label = part_label(path, part, part_name(file.header(part)));
        return read_flat_part(file, part);
    } catch (...) {
        detail::rethrow_with_context(label, ErrorCode::Corrupt);
    }
}

FPC_NAMESPACE_END
