// The CPU sweep's pieces (cpu/sample_sweep_pvt.h) on the GPU, shared by the CUDA tidy and
// holdout. Per chunk of rows of a deep image:
// 1. Records: a front record per sample at its Z and a back record at its back depth, sorted by
//    (pixel, depth, back depth of the sample) with two stable radix sorts, so that the front
//    records come in the CPU's sorted order (Z, ZBack, stored). Equal (pixel, depth) keys form
//    a group: one distinct depth. Segmented scans give each group its point samples and the
//    number of volumes active after it.
// 2. Pieces: a group makes a point piece when it holds points, and an interval piece when
//    volumes are active up to the pixel's next depth. An exclusive scan numbers the pieces in
//    pixel order, each pixel's in depth order: the output layout.
// 3. Parts: every volume adds itself to each interval it crosses (a scan of the counts, one
//    thread per part); a radix sort on (piece, sorted rank) lists each interval's active
//    volumes in the CPU's order. A point piece's parts are its group's point records.
// Then for_each_part walks a piece's parts and merge_group merges them per alpha group exactly
// as merge_parts does. CUDA-only header.
#pragma once

#include "channel_groups_pvt.h"
#include "cuda/band_pvt.cuh"
#include "cuda/cuda_check_pvt.cuh"
#include "cuda/workspace_pvt.cuh"

#include <fpc/deep_image.h>
#include <fpc/detail/sample_math.h>

#include <cstdint>
#include <vector>

FPC_NAMESPACE_BEGIN
namespace cuda {
namespace detail {

// ---- device views ----------------------------------------------------------------------------

/// The uploaded chunk: offsets rebased to it, depths (nullptr: Z = 0, ZBack = Z).
struct ChunkView {
    int npix = 0;
    uint32_t nsamp = 0;
    const uint32_t* off = nullptr;
    const float* z = nullptr;
    const float* zback = nullptr;
};

#if defined(__CUDACC__)

__device__ __forceinline__ float front_of(const ChunkView& c, uint32_t j)
{
    return c.z ? c.z[j] : 0.0f;
}

/// The back depth with OpenEXR's rule: ZBack below Z (or no ZBack) is a point at Z.
__device__ __forceinline__ float back_of(const ChunkView& c, uint32_t j)
{
    const float front = front_of(c, j);
    if (!c.zback)
        return front;
    const float back = c.zback[j];
    return back > front ? back : front;
}

__device__ __forceinline__ bool is_volume(const ChunkView& c, uint32_t j)
{
    return back_of(c, j) > front_of(c, j);
}

#endif

/// Records, groups and pieces of a swept chunk.
struct SweepView {
    const uint64_t* key = nullptr;    ///< record r: (pixel << 32) | depth key
    const uint32_t* val = nullptr;    ///< record r: (sample << 1) | is_back
    const uint32_t* gfirst = nullptr; ///< group g: its first and last record
    const uint32_t* glast = nullptr;
    const uint32_t* pgroup = nullptr; ///< piece k: its group
    const uint32_t* pfirst = nullptr; ///< piece k: first part (intervals)
    const uint32_t* pcount = nullptr; ///< piece k: part count (0: a point piece)
    const uint32_t* ppixel = nullptr; ///< piece k: its pixel in the chunk
    const uint32_t* part_sample = nullptr;
};

#if defined(__CUDACC__)

__device__ __forceinline__ uint32_t thread_index()
{
    return blockIdx.x * blockDim.x + threadIdx.x;
}

/// Front depth of piece k.
__device__ __forceinline__ double piece_front(const SweepView& s, uint32_t k)
{
    return double(key_float(uint32_t(s.key[s.glast[s.pgroup[k]]])));
}

/// Back depth of piece k: the next depth of its pixel for an interval, its depth for a point.
__device__ __forceinline__ double piece_back(const SweepView& s, uint32_t k)
{
    const uint32_t r = s.glast[s.pgroup[k]] + (s.pcount[k] == 0 ? 0u : 1u);
    return double(key_float(uint32_t(s.key[r])));
}

/// The parts of piece k: calls f(sample, fraction) in the CPU's order.
template <class F>
__device__ void for_each_part(const ChunkView& c, const SweepView& s, uint32_t k, double here,
                              double there, F f)
{
    const uint32_t g = s.pgroup[k];
    if (s.pcount[k] == 0) {
        for (uint32_t r = s.gfirst[g]; r <= s.glast[g]; ++r) {
            const uint32_t v = s.val[r];
            if ((v & 1u) == 0 && !is_volume(c, v >> 1))
                f(v >> 1, 1.0);
        }
        return;
    }
    for (uint32_t q = s.pfirst[k]; q < s.pfirst[k] + s.pcount[k]; ++q) {
        const uint32_t j = s.part_sample[q];
        const double front = front_of(c, j), back = back_of(c, j);
        const bool whole = front == here && back == there;
        f(j, whole ? 1.0 : (there - here) / (back - front));
    }
}

/// merge_parts (cpu/sample_sweep.cpp) of one alpha group: the merged alpha, and through
/// coefficient(alpha, fraction) the weight of each part's colour.
struct GroupMerge {
    double alpha = 0.0;
    int opaque = 0;
    bool single = false; ///< a lone whole sample: coefficient 1
    double w = 1.0;

    __device__ double coefficient(float a, double fraction) const
    {
        if (opaque > 0)
            return ::fpc::detail::is_opaque(a) ? 1.0 / double(opaque) : 0.0;
        if (single)
            return 1.0;
        return w * fraction * ::fpc::detail::emission_weight(double(a));
    }
};

__device__ inline GroupMerge merge_group(const ChunkView& c, const SweepView& s, uint32_t k,
                                         double here, double there, const float* alpha)
{
    GroupMerge m;
    int parts = 0;
    double first_fraction = 0.0;
    uint32_t first_sample = 0;
    double depth = 0.0;
    for_each_part(c, s, k, here, there, [&](uint32_t j, double fraction) {
        if (parts++ == 0) {
            first_fraction = fraction;
            first_sample = j;
        }
        m.opaque += ::fpc::detail::is_opaque(alpha[j]) ? 1 : 0;
        depth += fraction * ::fpc::detail::optical_depth(double(alpha[j]));
    });
    if (m.opaque > 0) {
        m.alpha = 1.0;
    } else if (parts == 1 && first_fraction == 1.0) {
        m.single = true;
        m.alpha = alpha[first_sample];
    } else {
        m.alpha = ::fpc::detail::alpha_of_depth(depth);
        m.w = ::fpc::detail::merge_weight(m.alpha, depth);
    }
    return m;
}

#endif

inline unsigned blocks(uint64_t n, unsigned threads = 256)
{
    return unsigned((n + threads - 1) / threads);
}

// ---- host side -------------------------------------------------------------------------------

/// Device buffers and a stream, kept per thread across calls (thread_sweep_context()).
struct SweepContext {
    cudaStream_t stream = nullptr;
    DeviceBuffer input, records, pieces, parts, finish, output, temp;

    SweepContext();
    ~SweepContext();
    SweepContext(const SweepContext&) = delete;
    SweepContext& operator=(const SweepContext&) = delete;

    /// Runs a CUB call twice: once for its temporary size, once with the storage.
    template <class Call> void cub(Call call)
    {
        size_t bytes = 0;
        FPC_CUDA_CHECK(call(nullptr, bytes));
        void* storage = temp.reserve(bytes, stream);
        FPC_CUDA_CHECK(call(storage, bytes));
    }

    /// One value from the device (synchronises).
    template <class T> T read(const T* device_value)
    {
        T value;
        FPC_CUDA_CHECK(
            cudaMemcpyAsync(&value, device_value, sizeof(T), cudaMemcpyDeviceToHost, stream));
        FPC_CUDA_CHECK(cudaStreamSynchronize(stream));
        return value;
    }
};

/// The calling thread's context. Throws Error(NoDevice) without a usable device.
SweepContext& thread_sweep_context();

/// Per-channel device arrays (float or UINT by channel type).
struct ChannelArrays {
    std::vector<float*> floats;   ///< nullptr for UINT channels
    std::vector<uint32_t*> uints; ///< nullptr for float channels
};

/// Carves one array per channel of `count` values.
ChannelArrays channel_arrays(Layout& layout, const std::vector<Channel>& channels, size_t count);

/// One alpha group of the output: its alpha and its colours [first_colour, first_colour +
/// colour_count) of ChannelTables::colours. `in` arrays are the chunk's, `out` arrays per piece.
struct GroupView {
    const float* alpha_in;
    float* alpha_out;
    int first_colour;
    int colour_count;
};
struct ColourView {
    const float* in;
    float* out;
};
struct IdView {
    const uint32_t* in;
    uint32_t* out;
};
/// The channel tables of a write pass, on the device.
struct ChannelTables {
    const GroupView* groups = nullptr;
    int group_count = 0;
    const ColourView* colours = nullptr;
    const IdView* ids = nullptr;
    int id_count = 0;
    const ColourView* masks = nullptr; ///< OpenDCX mask and flag bits: copied like ids
    int mask_count = 0;
};

#if defined(__CUDACC__)

/// Piece k's ids and OpenDCX mask and flag bits, copied from sample `from` (never blended: the
/// masks are bit patterns, weighting them would rewrite the bits).
__device__ inline void copy_unblended(const ChannelTables& t, uint32_t from, uint32_t k)
{
    for (int q = 0; q < t.id_count; ++q)
        t.ids[q].out[k] = t.ids[q].in[from];
    for (int q = 0; q < t.mask_count; ++q)
        t.masks[q].out[k] = t.masks[q].in[from];
}

#endif

/// Device bytes the tables of an image with `channels` channels take.
size_t channel_table_bytes(size_t channels);

/// Uploads the tables of `groups` (alpha groups with their colours, ids and masks) from `in` to
/// `out` into the device memory at `at` (channel_table_bytes long); waits for the copies.
ChannelTables upload_channel_tables(SweepContext& ctx, void* at,
                                    const ::fpc::detail::ChannelGroups& groups,
                                    const ChannelArrays& in, const ChannelArrays& out);

/// Compacts the pieces with keep[k] != 0 of `arrays` (npieces values per channel) into
/// ctx.output and counts them per pixel; returns the kept count. `kidx` and `pix_kept` are
/// npieces and npix of scratch.
uint32_t compact_pieces(SweepContext& ctx, const std::vector<Channel>& channels, int npix,
                        uint32_t npieces, const uint32_t* ppixel, const uint32_t* keep,
                        uint32_t* kidx, uint32_t* pix_kept, ChannelArrays& arrays);

/// The tidy or held-out samples of one chunk, on the host.
struct ChunkResult {
    std::vector<uint32_t> counts;             ///< per pixel of the chunk
    std::vector<std::vector<float>> floats;   ///< per channel (empty for UINT)
    std::vector<std::vector<uint32_t>> uints; ///< per channel (empty for float)
};

/// Copies `counts` (npix) and `kept` values of every channel of `arrays` into a ChunkResult.
ChunkResult download_chunk(SweepContext& ctx, const std::vector<Channel>& channels, int npix,
                           const uint32_t* counts, const ChannelArrays& arrays, uint32_t kept);

/// Steps 1 to 3 for pixels [p0, p1) of an image: upload, records, pieces, parts.
class ChunkSweep {
public:
    explicit ChunkSweep(SweepContext& ctx) : m_ctx(ctx) {}

    /// Uploads and sweeps pixels [p0, p1) of src with depth channels z and zback (-1: absent);
    /// returns the piece count. Throws Error(OutOfMemory) beyond what one pass takes.
    uint32_t run(const DeepImage& src, int z, int zback, int64_t p0, int64_t p1);

    const ChunkView& chunk() const { return m_chunk; }
    const SweepView& view() const { return m_view; }
    /// The chunk's channels as uploaded.
    const ChannelArrays& inputs() const { return m_in; }
    int npix() const { return m_npix; }
    uint32_t npieces() const { return m_npieces; }
    /// Per pixel: its piece count and first piece.
    const uint32_t* pix_pieces() const { return m_pix_pieces; }
    const uint32_t* pix_first() const { return m_pix_first; }

private:
    void upload(const DeepImage& src, int z, int zback, int64_t p0, uint64_t base);
    void input_layout(Layout& layout, const std::vector<Channel>& channels);
    void sort_records();
    void count_pieces();
    void list_parts();
    void piece_layout(Layout& layout);
    void part_layout(Layout& layout, uint64_t nparts);

    SweepContext& m_ctx;
    int m_npix = 0;
    uint32_t m_nsamp = 0, m_ng = 0, m_npieces = 0;
    ChunkView m_chunk;
    SweepView m_view;
    // Inputs, records and groups (SweepContext::input).
    uint32_t* m_off = nullptr;
    ChannelArrays m_in;
    uint32_t *m_pix_pieces = nullptr, *m_pix_first = nullptr;
    uint64_t *m_key_a = nullptr, *m_key = nullptr;
    uint32_t *m_second_a = nullptr, *m_second = nullptr, *m_val_a = nullptr, *m_val = nullptr;
    uint32_t *m_rseg = nullptr, *m_head = nullptr, *m_rgid = nullptr;
    int *m_delta = nullptr, *m_active = nullptr;
    uint32_t *m_point_front = nullptr, *m_points = nullptr, *m_rs = nullptr, *m_re = nullptr;
    uint32_t *m_gfirst = nullptr, *m_glast = nullptr, *m_gpoints = nullptr;
    uint32_t *m_gactive = nullptr, *m_gcount = nullptr, *m_gpiece = nullptr;
    uint64_t *m_vcount = nullptr, *m_voff = nullptr;
    uint32_t* m_last = nullptr;
    // Pieces (SweepContext::pieces).
    uint32_t *m_pgroup = nullptr, *m_pcount = nullptr, *m_pfirst = nullptr, *m_ppixel = nullptr;
    // Parts (SweepContext::parts).
    uint64_t *m_pkey_a = nullptr, *m_pkey = nullptr;
    uint32_t *m_pval_a = nullptr, *m_part_sample = nullptr;
};

} // namespace detail
} // namespace cuda
FPC_NAMESPACE_END
