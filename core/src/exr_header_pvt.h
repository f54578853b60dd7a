// Private side of fpc::ExrHeader and helpers shared by the EXR reader and writers.
#pragma once

#include <fpc/deep_image.h>
#include <fpc/error.h>
#include <fpc/exr_header.h>

#include <OpenEXR/ImfCompression.h>
#include <OpenEXR/ImfDeepFrameBuffer.h>
#include <OpenEXR/ImfHeader.h>

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

FPC_NAMESPACE_BEGIN

/// An ExrHeader holds one immutable Imf::Header, shared between copies.
struct ExrHeader::Impl {
    Imf::Header header;
};

namespace detail {

/// An ExrHeader holding a copy of `header`.
ExrHeader make_exr_header(const Imf::Header& header);

/// Copies every attribute of `from` (when not null) into `to`, except those that describe
/// storage (channels, compression, windows, line order, tiles, type, version, chunkCount) and the
/// deep-only ones (deepImageState, maxSamplesPerPixel): writers set those from the image.
void copy_carried_attributes(const ExrHeader* from, Imf::Header& to);

/// OpenEXR's lower-case name of a compression ("zips", "piz", ...).
const char* compression_name(Imf::Compression compression) noexcept;

/// Scanlines per chunk of a scanline part with this compression.
int lines_per_chunk(Imf::Compression compression) noexcept;

/// `"path"`, the way every message names a file.
std::string in_quotes(const std::string& path);

/// `"path" part 1 ("rgba.right")`; the name is left out when empty.
std::string part_label(const std::string& path, int part, const std::string& name);

/// Rethrows the exception being handled as an fpc::Error whose message starts with `context`.
/// An fpc::Error keeps its code; a system error (Iex::ErrnoExc) becomes Io; bad_alloc becomes
/// OutOfMemory; anything else (an Iex or std exception from OpenEXR) becomes `code`. The library's
/// message is folded onto one line. Call only inside a catch block.
[[noreturn]] void rethrow_with_context(const std::string& context, ErrorCode code);

/// Makes OpenEXR's global thread pool, which decodes and encodes the chunks of one call in
/// parallel, at least `threads` strong (one per core for 0), and returns that count for the file
/// at hand. The pool never shrinks: other threads may be using it. Thread-safe.
int set_library_threads(int threads);

/// Base pointer of a frame-buffer slice whose element (x0, y0) is at `first`, for rows `width`
/// elements long: OpenEXR addresses element (x, y) at base + (x + y * width) * stride. The
/// library writes through it when reading and only reads through it when writing, so writers may
/// pass const data.
char* slice_base(const void* first, int x0, int y0, int width, size_t stride);

/// Where one channel's samples of the rows being read or written lie: `first` is the first
/// sample of the first of those rows; `type` and `stride` say how the library sees them.
struct SampleArray {
    char* first = nullptr;
    Imf::PixelType type = Imf::FLOAT;
    size_t stride = 4;
};

/// Points tables[c * npix + p] at pixel p's first sample in arrays[c], for the `npix` pixels
/// whose offsets start at `offsets`. A plain loop: no per-sample work.
void fill_pointer_tables(const uint64_t* offsets, size_t npix,
                         const std::vector<SampleArray>& arrays, char** tables);

/// A frame buffer over the pixels of `rows` (whole rows of a data window). Its sample count slice
/// is `counts`, one value per pixel; channel c's slice is the pointer table at tables + c * npix,
/// of arrays[c].type with a sample stride of arrays[c].stride. The library reads the tables only
/// when it reads or writes samples, so they may be filled after the frame buffer is made.
Imf::DeepFrameBuffer deep_frame_buffer(const Box2i& rows, const std::vector<Channel>& channels,
                                       const std::vector<SampleArray>& arrays, uint32_t* counts,
                                       char** tables);

} // namespace detail

FPC_NAMESPACE_END
