// Deep EXR reading, band by band (OpenEXR; deep scanline and deep tiled, single or multipart).
#pragma once

#include <fpc/box.h>
#include <fpc/channel.h>
#include <fpc/config.h>
#include <fpc/deep_image.h>
#include <fpc/exr_header.h>

#include <cstdint>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

FPC_NAMESPACE_BEGIN

/// What a part of an EXR file is, from its header alone.
struct ExrPartInfo {
    int index = 0;
    std::string name; ///< the part's "name" attribute, empty for single-part files
    std::string type; ///< "deepscanline", "deeptile", "scanlineimage" or "tiledimage"
    bool deep = false;
    bool tiled = false;
    int tile_width = 0; ///< tiled parts only
    int tile_height = 0;
    std::string compression; ///< "none", "rle", "zips", ...
    Box2i data_window;
    Box2i display_window;
    std::vector<Channel> channels; ///< with roles and associated alphas (make_channel_table)
    bool has_state = false;        ///< whether the file carries deepImageState
    DeepState state = DeepState::Messy;
    int rows_per_chunk = 1; ///< scanlines per chunk, or the tile height
    ExrHeader header;       ///< all attributes
};

/// Every part of the file at `path`. Throws Error(Io) / Error(Corrupt) naming the file.
std::vector<ExrPartInfo> read_exr_parts(const std::string& path);

/// How fpc's errors name a part of the file at `path`: "\"in.exr\" part 1 (\"right\")", the
/// name in quotes only for named parts.
std::string part_label(const std::string& path, const ExrPartInfo& info);

/// Reads one deep part of an EXR file in bands of rows. Rows are absolute y coordinates of the
/// data window. Decoding of the chunks of a band runs on `threads` threads (0 = one per core):
/// OpenEXR's global thread pool, which the reader grows to that size for the whole process and
/// never shrinks, since readers and writers on other threads share it. Channels come
/// in the file's order (sorted by name); half channels are read as float. Errors name the file
/// and the part; after a failed read the reader starts afresh, so other rows can still be read.
/// Not thread safe: one reader per thread.
class DeepExrReader {
public:
    /// Opens part `part` (an index). Throws Error(NotDeep) for a flat part.
    DeepExrReader(const std::string& path, int part = 0, int threads = 0);
    /// Opens the part whose name attribute is `part_name`.
    DeepExrReader(const std::string& path, std::string_view part_name, int threads = 0);
    ~DeepExrReader();
    DeepExrReader(DeepExrReader&&) noexcept;
    DeepExrReader& operator=(DeepExrReader&&) noexcept;

    const std::string& path() const;
    const ExrPartInfo& info() const;

    /// Sample counts of rows [y0, y1] (inclusive), width * (y1 - y0 + 1) values, row by row.
    void read_sample_counts(int y0, int y1, uint32_t* counts);
    /// Rows [y0, y1] as a DeepImage whose data window is those rows of the part's data window.
    /// For tiled parts, y0 and y1 + 1 should fall on tile-row boundaries (or the window's end);
    /// otherwise the covering tile rows are decoded and cropped.
    DeepImage read_rows(int y0, int y1);
    /// The same into `band`, reusing its memory (DeepImage::reset): streaming a file through
    /// one or two band images allocates only for the largest band.
    void read_rows(int y0, int y1, DeepImage& band);
    /// The whole part.
    DeepImage read_all();

private:
    struct Impl;
    std::unique_ptr<Impl> m_impl;
};

FPC_NAMESPACE_END
