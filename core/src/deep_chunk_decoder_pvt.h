// Decoding raw deep scanline chunks (compression NONE or ZIPS, one scanline per chunk) straight
// into the planar arrays of a DeepImage band: the reader's fast path.
//
// A raw chunk, as Imf::DeepScanLineInputPart::rawPixelData returns it (the part number of a
// multipart file left out), is
//   int32 y, uint64 packed count table size, uint64 packed sample data size,
//   uint64 unpacked sample data size, the count table, the sample data,
// all little-endian. The count table holds, per pixel of the line, the running total of samples
// (uint32). The unpacked sample data holds, channel after channel in header order, every pixel's
// samples (half 2 bytes, float and uint 4). In a ZIPS part, the table and the data are each
// compressed when that makes them smaller (a zlib stream of the bytes after OpenEXR's two-half
// interleave and byte predictor); otherwise, and always for NONE, they are stored as they are.
//
// A band is decoded in two passes, both parallel over its scanlines on the caller's oneTBB arena:
// read_counts() reads every chunk once and decodes its count table; once the caller has laid the
// band out by those counts (and checked that they can be held), read_samples() decodes the sample
// data of the same chunks. Chunks of bands too large to keep are read again in the second pass,
// and their counts must then be the ones the band was laid out by.
#pragma once

#include <fpc/deep_image.h>
#include <fpc/error.h>

#include <OpenEXR/ImfCompression.h>
#include <OpenEXR/ImfForward.h>

#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

FPC_NAMESPACE_BEGIN
namespace detail {

/// A malformed chunk: Error(Corrupt) whose message starts "corrupt chunk at scanline N: ", so the
/// reader adds only the file and part. Never leaves fpc (the reader rethrows it as an Error).
class DeepChunkError : public Error {
public:
    DeepChunkError(int y, const std::string& what);
};

/// What the decoder needs of a deep scanline part: its row width and channel types.
struct DeepChunkFormat {
    int xmin = 0;                 ///< the data window's first column
    int width = 0;                ///< pixels per scanline
    bool zips = false;            ///< ZIPS (true) or NONE (false)
    std::vector<PixelType> types; ///< channel types in the file's (header) order
    /// Bytes of one sample over all channels in the unpacked data.
    size_t bytes_per_sample() const;
};

/// Whether a deep part with this tiling and compression can go through the fast path:
/// scanlines, NONE or ZIPS, on a little-endian host.
bool deep_chunk_fast_path_applies(bool tiled, Imf::Compression compression) noexcept;

/// Whether the reader uses the fast path where it applies (default true). Tests turn it off to
/// compare it with OpenEXR's own decoding; not thread safe with reads in flight.
void set_deep_chunk_fast_path(bool enabled) noexcept;
bool deep_chunk_fast_path_enabled() noexcept;

/// One thread's working memory for decoding: a libdeflate decompressor and buffers, reused from
/// chunk to chunk. Not thread safe: one per thread (the band reader keeps one per TBB thread).
class DeepChunkScratch {
public:
    DeepChunkScratch();
    ~DeepChunkScratch();
    DeepChunkScratch(DeepChunkScratch&&) noexcept;
    DeepChunkScratch& operator=(DeepChunkScratch&&) noexcept;

    struct Impl;
    Impl& impl() { return *m_impl; }

private:
    std::unique_ptr<Impl> m_impl;
};

/// Decodes the count table of the raw chunk of scanline `y` (bytes [chunk, chunk + size)) into
/// `counts` (format.width values, per pixel), and checks the chunk's sizes against them. Throws
/// DeepChunkError for anything malformed.
void decode_chunk_counts(const DeepChunkFormat& format, int y, const char* chunk, size_t size,
                         uint32_t* counts, DeepChunkScratch& scratch);

/// Decodes the sample data of the raw chunk of scanline `y` into `band`, whose row `y` was laid
/// out by the counts of this chunk: channel c's samples go to band's arrays from the row's first
/// sample on. Throws DeepChunkError when the chunk's data does not fill
/// exactly that row's samples or is malformed; writes nothing outside the row's samples.
void decode_chunk_samples(const DeepChunkFormat& format, int y, const char* chunk, size_t size,
                          DeepImage& band, DeepChunkScratch& scratch);

/// Reads and decodes the chunks of a band of rows of one part. Holds the raw chunks between the
/// two passes and reuses its memory across bands. Not thread safe: one per reader.
class DeepChunkBandReader {
public:
    /// Raw chunks a band keeps between the two passes, at most about this many bytes (a band of
    /// a few hundred rows of a 2K image); the second pass reads the others again.
    static constexpr uint64_t default_keep_bytes = uint64_t(256) << 20;

    /// `file_size` bounds the size a chunk may claim; `threads` sizes the decoding arena
    /// (0 = one per core); `keep_bytes` is the budget above.
    DeepChunkBandReader(DeepChunkFormat format, uint64_t file_size, int threads,
                        uint64_t keep_bytes = default_keep_bytes);
    ~DeepChunkBandReader();
    DeepChunkBandReader(const DeepChunkBandReader&) = delete;
    DeepChunkBandReader& operator=(const DeepChunkBandReader&) = delete;

    const DeepChunkFormat& format() const;

    /// Pass 1: reads the chunks of rows [y0, y1] from `part` and writes their sample counts
    /// (width * (y1 - y0 + 1) values, row by row) to `counts`.
    void read_counts(Imf::DeepScanLineInputPart& part, int y0, int y1, uint32_t* counts);
    /// Pass 2: decodes the samples of the rows of the last read_counts() into `band`, laid out
    /// by those counts (its data window is those rows). Frees nothing: the next band reuses it.
    void read_samples(Imf::DeepScanLineInputPart& part, DeepImage& band);

private:
    struct Impl;
    std::unique_ptr<Impl> m_impl;
};

} // namespace detail
FPC_NAMESPACE_END
