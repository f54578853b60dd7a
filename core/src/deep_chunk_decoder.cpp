// Decoding raw deep scanline chunks (NONE, ZIPS) into planar DeepImage arrays; see the _pvt.h.
//
// ZIPS undoes what OpenEXR's Zip::compress does, exactly as Zip::uncompress (ImfZip.cpp) undoes
// it: zlib inflate (libdeflate here), then the byte predictor t[i] = t[i-1] + t[i] - 128, then
// the interleave that put the even bytes of the raw data in the first (n + 1) / 2 bytes and the
// odd ones after them. Half samples become float through Imath's conversion (bit for bit what
// the library gives), or F16C where the CPU has it, for finite values (NaN and Inf go through
// Imath's, which keeps signalling NaNs signalling).
#include "deep_chunk_decoder_pvt.h"

#include <Imath/half.h>
#include <OpenEXR/ImfDeepScanLineInputPart.h>
#include <libdeflate.h>
#include <tbb/blocked_range.h>
#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <atomic>
#include <cstring>
#include <limits>
#include <new>
#include <string>

#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__))
#include <immintrin.h>
#define FPC_DECODER_X86 1
#else
#define FPC_DECODER_X86 0
#endif

FPC_NAMESPACE_BEGIN
namespace detail {
namespace {

constexpr size_t chunk_header_bytes = 4 + 3 * 8;

constexpr bool little_endian_host()
{
#if defined(__BYTE_ORDER__) && defined(__ORDER_LITTLE_ENDIAN__)
    return __BYTE_ORDER__ == __ORDER_LITTLE_ENDIAN__;
#else
    return false;
#endif
}

std::atomic<bool> g_fast_path{true};

template <class T> T load(const unsigned char* p)
{
    T v;
    std::memcpy(&v, p, sizeof v);
    return v;
}

[[noreturn]] void corrupt(int y, const std::string& what)
{
    throw DeepChunkError(y, what);
}

struct ChunkHeader {
    uint64_t table_size = 0;
    uint64_t packed_size = 0;
    uint64_t unpacked_size = 0;
    const unsigned char* table = nullptr;
    const unsigned char* data = nullptr;
};

ChunkHeader parse_header(int y, const char* chunk, size_t size)
{
    if (size < chunk_header_bytes)
        corrupt(y, "chunk of " + std::to_string(size) + " bytes is shorter than its header");
    const auto* p = reinterpret_cast<const unsigned char*>(chunk);
    const int32_t chunk_y = load<int32_t>(p);
    if (chunk_y != y)
        corrupt(y, "the chunk says it holds scanline " + std::to_string(chunk_y));
    ChunkHeader h;
    h.table_size = load<uint64_t>(p + 4);
    h.packed_size = load<uint64_t>(p + 12);
    h.unpacked_size = load<uint64_t>(p + 20);
    const uint64_t body = size - chunk_header_bytes;
    if (h.table_size > body || h.packed_size != body - h.table_size)
        corrupt(y, "the chunk's sizes (count table " + std::to_string(h.table_size) +
                       ", sample data " + std::to_string(h.packed_size) +
                       " bytes) do not add up to its " + std::to_string(body) + " bytes");
    h.table = p + chunk_header_bytes;
    h.data = h.table + h.table_size;
    return h;
}

// Undoes the predictor in place: out[0] = t[0], out[i] = out[i-1] + t[i] - 128 (mod 256), which
// is the running sum of (t[i] - 128), plus 128.
void unpredict(unsigned char* t, size_t n)
{
    size_t i = 0;
#if defined(__SSE2__)
    const __m128i bias = _mm_set1_epi8(char(0x80));
    __m128i carry = _mm_setzero_si128();
    for (; i + 16 <= n; i += 16) {
        __m128i v = _mm_sub_epi8(_mm_loadu_si128(reinterpret_cast<const __m128i*>(t + i)), bias);
        v = _mm_add_epi8(v, _mm_slli_si128(v, 1));
        v = _mm_add_epi8(v, _mm_slli_si128(v, 2));
        v = _mm_add_epi8(v, _mm_slli_si128(v, 4));
        v = _mm_add_epi8(v, _mm_slli_si128(v, 8));
        v = _mm_add_epi8(v, carry);
        __m128i last = _mm_srli_si128(v, 15);
        last = _mm_unpacklo_epi8(last, last);
        last = _mm_shufflelo_epi16(last, 0);
        carry = _mm_shuffle_epi32(last, 0);
        _mm_storeu_si128(reinterpret_cast<__m128i*>(t + i), _mm_add_epi8(v, bias));
    }
#endif
    for (i = std::max<size_t>(i, 1); i < n; ++i)
        t[i] = static_cast<unsigned char>(t[i - 1] + t[i] - 128);
}

// out[2k] = t[k], out[2k+1] = t[(n+1)/2 + k].
void deinterleave(const unsigned char* t, size_t n, unsigned char* out)
{
    const unsigned char* t1 = t;
    const unsigned char* t2 = t + (n + 1) / 2;
    const size_t pairs = n / 2;
    size_t k = 0;
#if defined(__SSE2__)
    for (; k + 16 <= pairs; k += 16) {
        const __m128i a = _mm_loadu_si128(reinterpret_cast<const __m128i*>(t1 + k));
        const __m128i b = _mm_loadu_si128(reinterpret_cast<const __m128i*>(t2 + k));
        _mm_storeu_si128(reinterpret_cast<__m128i*>(out + 2 * k), _mm_unpacklo_epi8(a, b));
        _mm_storeu_si128(reinterpret_cast<__m128i*>(out + 2 * k + 16), _mm_unpackhi_epi8(a, b));
    }
#endif
    for (; k < pairs; ++k) {
        out[2 * k] = t1[k];
        out[2 * k + 1] = t2[k];
    }
    if (n % 2)
        out[n - 1] = t1[pairs];
}

void halves_to_floats_scalar(const unsigned char* src, size_t n, float* dst)
{
    for (size_t i = 0; i < n; ++i)
        dst[i] = imath_half_to_float(load<uint16_t>(src + 2 * i));
}

#if FPC_DECODER_X86
__attribute__((target("avx,f16c"))) void halves_to_floats_f16c(const unsigned char* src, size_t n,
                                                               float* dst)
{
    const __m128i exponent = _mm_set1_epi16(0x7c00);
    size_t i = 0;
    for (; i + 8 <= n; i += 8) {
        const __m128i h = _mm_loadu_si128(reinterpret_cast<const __m128i*>(src + 2 * i));
        const __m128i special = _mm_cmpeq_epi16(_mm_and_si128(h, exponent), exponent);
        if (_mm_movemask_epi8(special) != 0)
            halves_to_floats_scalar(src + 2 * i, 8, dst + i);
        else
            _mm256_storeu_ps(dst + i, _mm256_cvtph_ps(h));
    }
    halves_to_floats_scalar(src + 2 * i, n - i, dst + i);
}

bool cpu_has_f16c()
{
    __builtin_cpu_init();
    return __builtin_cpu_supports("avx") && __builtin_cpu_supports("f16c");
}
#endif

void halves_to_floats(const unsigned char* src, size_t n, float* dst)
{
#if FPC_DECODER_X86
    static const bool f16c = cpu_has_f16c();
    if (f16c) {
        halves_to_floats_f16c(src, n, dst);
        return;
    }
#endif
    halves_to_floats_scalar(src, n, dst);
}

// Memory for raw chunks: grown (uninitialised: the library fills it), never shrunk.
class ChunkBuffer {
public:
    char* data() const { return m_bytes.get(); }
    size_t size() const { return m_size; }
    void grow(size_t n)
    {
        m_bytes.reset(new char[n]);
        m_size = n;
    }

private:
    std::unique_ptr<char[]> m_bytes;
    size_t m_size = 0;
};

size_t type_bytes(PixelType type)
{
    return type == PixelType::Half ? 2 : 4;
}

} // namespace

struct DeepChunkScratch::Impl {
    struct FreeDecompressor {
        void operator()(libdeflate_decompressor* d) const { libdeflate_free_decompressor(d); }
    };
    std::unique_ptr<libdeflate_decompressor, FreeDecompressor> decompressor;
    std::vector<unsigned char> inflated; ///< zlib output, before the predictor and interleave
    std::vector<unsigned char> table;    ///< a decoded count table
    std::vector<unsigned char> samples;  ///< decoded sample data
    ChunkBuffer chunk;                   ///< a raw chunk read again by the second pass
    std::vector<uint32_t> counts;        ///< its counts

    // The `raw_size` bytes that `size` stored bytes of a chunk part hold: the stored bytes when
    // they are the raw data, else decompressed into `out`.
    const unsigned char* unpack(const DeepChunkFormat& format, int y, const char* what,
                                const unsigned char* stored, uint64_t size, uint64_t raw_size,
                                std::vector<unsigned char>& out)
    {
        if (size == raw_size)
            return stored;
        if (!format.zips || size > raw_size)
            corrupt(y, std::string("the ") + what + " is " + std::to_string(size) +
                           " bytes where " + std::to_string(raw_size) + " are expected");
        if (!decompressor) {
            decompressor.reset(libdeflate_alloc_decompressor());
            if (!decompressor)
                throw std::bad_alloc();
        }
        inflated.resize(size_t(raw_size));
        out.resize(size_t(raw_size));
        if (libdeflate_zlib_decompress(decompressor.get(), stored, size_t(size), inflated.data(),
                                       size_t(raw_size), nullptr) != LIBDEFLATE_SUCCESS)
            corrupt(y, std::string("the ") + what + " does not decompress to its " +
                           std::to_string(raw_size) + " bytes");
        unpredict(inflated.data(), inflated.size());
        deinterleave(inflated.data(), inflated.size(), out.data());
        return out.data();
    }
};

DeepChunkScratch::DeepChunkScratch() : m_impl(std::make_unique<Impl>()) {}
DeepChunkScratch::~DeepChunkScratch() = default;
DeepChunkScratch::DeepChunkScratch(DeepChunkScratch&&) noexcept = default;
DeepChunkScratch& DeepChunkScratch::operator=(DeepChunkScratch&&) noexcept = default;

DeepChunkError::DeepChunkError(int y, const std::string& what)
    : Error(ErrorCode::Corrupt, "corrupt chunk at scanline " + std::to_string(y) + ": " + what)
{
}

size_t DeepChunkFormat::bytes_per_sample() const
{
    size_t bytes = 0;
    for (PixelType t : types)
        bytes += type_bytes(t);
    return bytes;
}

bool deep_chunk_fast_path_applies(bool tiled, Imf::Compression compression) noexcept
{
    return little_endian_host() && !tiled &&
           (compression == Imf::NO_COMPRESSION || compression == Imf::ZIPS_COMPRESSION);
}

void set_deep_chunk_fast_path(bool enabled) noexcept
{
    g_fast_path = enabled;
}

bool deep_chunk_fast_path_enabled() noexcept
{
    return g_fast_path;
}

void decode_chunk_counts(const DeepChunkFormat& format, int y, const char* chunk, size_t size,
                         uint32_t* counts, DeepChunkScratch& scratch)
{
    const ChunkHeader h = parse_header(y, chunk, size);
    const size_t width = size_t(format.width);
    DeepChunkScratch::Impl& s = scratch.impl();
    const unsigned char* table = s.unpack(format, y, "sample count table", h.table, h.table_size,
                                          uint64_t(width) * 4, s.table);
    uint32_t previous = 0;
    for (size_t x = 0; x < width; ++x) {
        const uint32_t running = load<uint32_t>(table + 4 * x);
        if (running < previous)
            corrupt(y, "the running sample count decreases at pixel " +
                           std::to_string(format.xmin + int64_t(x)) + " (" +
                           std::to_string(running) + " after " + std::to_string(previous) + ")");
        counts[x] = running - previous;
        previous = running;
    }
    const uint64_t need = uint64_t(previous) * format.bytes_per_sample();
    if (h.unpacked_size != need)
        corrupt(y, "the unpacked sample data is " + std::to_string(h.unpacked_size) +
                       " bytes, but " + std::to_string(previous) + " samples of " +
                       std::to_string(format.bytes_per_sample()) + " bytes need " +
                       std::to_string(need));
    // The sample data's own size is checked when it is decoded, after the reader has checked
    // that the counts can be held at all (OutOfMemory first, as the library path reports).
}

void decode_chunk_samples(const DeepChunkFormat& format, int y, const char* chunk, size_t size,
                          DeepImage& band, DeepChunkScratch& scratch)
{
    const Box2i& w = band.data_window();
    if (y < w.ymin || y > w.ymax || w.width() != format.width ||
        band.channel_count() != int(format.types.size()))
        throw Error(ErrorCode::InvalidArgument,
                    "scanline " + std::to_string(y) + " is not a row of the band being decoded");
    const ChunkHeader h = parse_header(y, chunk, size);
    const int64_t row = y - w.ymin;
    const uint64_t first = band.offsets()[row * format.width];
    const uint64_t samples = band.offsets()[(row + 1) * format.width] - first;
    if (h.unpacked_size != samples * format.bytes_per_sample())
        corrupt(y, "the unpacked sample data is " + std::to_string(h.unpacked_size) +
                       " bytes where the row's " + std::to_string(samples) + " samples need " +
                       std::to_string(samples * format.bytes_per_sample()));
    DeepChunkScratch::Impl& s = scratch.impl();
    const unsigned char* data =
        s.unpack(format, y, "sample data", h.data, h.packed_size, h.unpacked_size, s.samples);
    for (int c = 0; c < band.channel_count(); ++c) {
        const PixelType type = format.types[size_t(c)];
        if (band.channels()[size_t(c)].type != type)
            throw Error(ErrorCode::InvalidArgument,
                        "the band's channel types differ from the part's");
        const size_t n = size_t(samples);
        switch (type) {
        case PixelType::Half: halves_to_floats(data, n, band.floats(c) + first); break;
        case PixelType::Float: std::memcpy(band.floats(c) + first, data, n * 4); break;
        case PixelType::Uint: std::memcpy(band.uints(c) + first, data, n * 4); break;
        }
        data += n * type_bytes(type);
    }
}

namespace {

// Reads the raw chunk of scanline y into `buf` (grown as needed, never shrunk) through the
// library, which seeks under its stream lock: safe from several threads. Returns its size.
size_t read_raw_chunk(Imf::DeepScanLineInputPart& part, int y, uint64_t file_size, ChunkBuffer& buf)
{
    uint64_t size = buf.size();
    part.rawPixelData(y, buf.data(), size);
    if (size <= buf.size())
        return size_t(size);
    // The library reads a chunk with one int-sized read.
    if (size > file_size || size > uint64_t(std::numeric_limits<int>::max()))
        corrupt(y, "the chunk claims " + std::to_string(size) + " bytes, more than the file's " +
                       std::to_string(file_size));
    // With slack, so that the chunks of the next bands (of similar sizes) fit.
    buf.grow(size_t(size + size / 8));
    uint64_t again = buf.size();
    part.rawPixelData(y, buf.data(), again);
    if (again != size)
        corrupt(y, "the chunk's size changed between two reads");
    return size_t(size);
}

} // namespace

struct DeepChunkBandReader::Impl {
    struct RawChunk {
        ChunkBuffer bytes;
        size_t size = 0;
        bool kept = false;
    };

    DeepChunkFormat format;
    uint64_t file_size = 0;
    uint64_t keep_bytes = 0;
    tbb::task_arena arena;
    tbb::enumerable_thread_specific<DeepChunkScratch> scratch;
    std::vector<RawChunk> chunks; ///< one per row of the band
    int y0 = 0;
    int y1 = -1;

    Impl(DeepChunkFormat f, uint64_t size, int threads, uint64_t keep)
        : format(std::move(f)), file_size(size), keep_bytes(keep),
          arena(threads > 0 ? threads : tbb::task_arena::automatic)
    {
    }
};

DeepChunkBandReader::DeepChunkBandReader(DeepChunkFormat format, uint64_t file_size, int threads,
                                         uint64_t keep_bytes)
    : m_impl(std::make_unique<Impl>(std::move(format), file_size, threads, keep_bytes))
{
}

DeepChunkBandReader::~DeepChunkBandReader() = default;

const DeepChunkFormat& DeepChunkBandReader::format() const
{
    return m_impl->format;
}

// Grain of the parallel loops over a band's scanlines.
constexpr int grain_rows = 4;

void DeepChunkBandReader::read_counts(Imf::DeepScanLineInputPart& part, int y0, int y1,
                                      uint32_t* counts)
{
    Impl& m = *m_impl;
    m.y0 = y0;
    m.y1 = -1; // until every chunk has been read
    const int rows = y1 - y0 + 1;
    if (m.chunks.size() < size_t(rows))
        m.chunks.resize(size_t(rows));
    std::atomic<uint64_t> kept_bytes{0};
    const size_t width = size_t(m.format.width);
    m.arena.execute([&] {
        tbb::parallel_for(tbb::blocked_range<int>(0, rows, grain_rows),
                          [&](const tbb::blocked_range<int>& r) {
                              DeepChunkScratch& s = m.scratch.local();
                              for (int i = r.begin(); i != r.end(); ++i) {
                                  Impl::RawChunk& c = m.chunks[size_t(i)];
                                  c.kept = kept_bytes.load() < m.keep_bytes;
                                  ChunkBuffer& buf = c.kept ? c.bytes : s.impl().chunk;
                                  c.size = read_raw_chunk(part, y0 + i, m.file_size, buf);
                                  kept_bytes += c.kept ? c.size : 0;
                                  decode_chunk_counts(m.format, y0 + i, buf.data(), c.size,
                                                      counts + size_t(i) * width, s);
                              }
                          });
    });
    m.y1 = y1;
}

void DeepChunkBandReader::read_samples(Imf::DeepScanLineInputPart& part, DeepImage& band)
{
    Impl& m = *m_impl;
    const Box2i& w = band.data_window();
    if (m.y1 < m.y0 || w.ymin != m.y0 || w.ymax != m.y1 || w.width() != m.format.width)
        throw Error(ErrorCode::InvalidArgument,
                    "the band to decode is not the rows whose counts were read");
    const int rows = m.y1 - m.y0 + 1;
    const int y0 = m.y0;
    const size_t width = size_t(m.format.width);
    m.arena.execute([&] {
        tbb::parallel_for(
            tbb::blocked_range<int>(0, rows, grain_rows), [&](const tbb::blocked_range<int>& r) {
                DeepChunkScratch& s = m.scratch.local();
                DeepChunkScratch::Impl& si = s.impl();
                for (int i = r.begin(); i != r.end(); ++i) {
                    const Impl::RawChunk& c = m.chunks[size_t(i)];
                    const int y = y0 + i;
                    if (c.kept) {
                        decode_chunk_samples(m.format, y, c.bytes.data(), c.size, band, s);
                        continue;
                    }
                    // Read again: its counts must be those the band was laid out by.
                    const size_t size = read_raw_chunk(part, y, m.file_size, si.chunk);
                    si.counts.resize(width);
                    decode_chunk_counts(m.format, y, si.chunk.data(), size, si.counts.data(), s);
                    const int64_t p0 = int64_t(i) * int64_t(width);
                    for (size_t x = 0; x < width; ++x)
                        if (band.samples_in_pixel(p0 + int64_t(x)) != si.counts[x])
                            corrupt(y, "the sample counts changed between two reads");
                    decode_chunk_samples(m.format, y, si.chunk.data(), size, band, s);
                }
            });
    });
}

} // namespace detail
FPC_NAMESPACE_END
