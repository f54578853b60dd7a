// The CUDA tidy (fpc/tidy.h): the pieces of the CPU sweep (cpu/sample_sweep_pvt.h), found
// fragment-parallel and merged piece-parallel. Per chunk of rows:
// 1. Records: a front record per sample at its Z and a back record at its back depth, sorted by
//    (pixel, depth, back depth of the sample) with two stable radix sorts, so that the front
//    records come in the CPU's sorted order (Z, ZBack, stored). Equal (pixel, depth) keys form
//    a group: one distinct depth. Segmented scans give each group its point samples and the
//    number of volumes active after it.
// 2. Count: a group makes a point piece when it holds points, and an interval piece when
//    volumes are active up to the pixel's next depth. An exclusive scan numbers the pieces in
//    pixel order, each pixel's in depth order: the output layout.
// 3. Parts: every volume adds itself to each interval it crosses (a scan of the counts, one
//    thread per part); a radix sort on (piece, sorted rank) lists each interval's active
//    volumes in the CPU's order. A point piece's parts are its group's point records.
// 4. Write: one thread per piece merges its parts per alpha group as merge_parts does (the same
//    sums in the same order, opaque exact, a lone whole sample bit for bit) and takes its ids
//    from its first visible part.
// 5. Pruning (optional): the write flags transparent pieces; the occluded cut is found per pixel
//    and alpha group by walking the pixel's pieces; a scan compacts the kept pieces.
#include "cuda/band_pvt.cuh"
#include "cuda/cuda_check_pvt.cuh"
#include "cuda/device.h"
#include "cuda/tidy_cuda.h"
#include "cuda/workspace_pvt.cuh"

#include <fpc/detail/sample_math.h>
#include <fpc/error.h>

#include <cub/device/device_radix_sort.cuh>
#include <cub/device/device_scan.cuh>

#include <algorithm>
#include <climits>
#include <cstring>
#include <string>
#include <vector>

FPC_NAMESPACE_BEGIN
namespace cuda {
namespace detail {
namespace {

using ::fpc::detail::alpha_of_depth;
using ::fpc::detail::emission_weight;
using ::fpc::detail::is_opaque;
using ::fpc::detail::merge_weight;
using ::fpc::detail::optical_depth;

/// Samples one chunk may hold: its records (two per sample) are counted in 32 bits.
constexpr uint64_t kMaxChunkSamples = uint64_t(1) << 30;

// ---- device views ----------------------------------------------------------------------------

/// The uploaded chunk: offsets rebased to it, depths (nullptr: Z = 0, ZBack = Z).
struct ChunkView {
    int npix = 0;
    uint32_t nsamp = 0;
    const uint32_t* off = nullptr;
    const float* z = nullptr;
    const float* zback = nullptr;
};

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

/// One alpha group: its alpha and its colours [first_colour, first_colour + colour_count).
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

/// What the write pass reads and writes besides the records.
struct WriteView {
    const GroupView* groups = nullptr;
    int group_count = 0;
    const ColourView* colours = nullptr;
    const IdView* ids = nullptr;
    int id_count = 0;
    float* z_out = nullptr;     ///< nullptr when the image has no Z
    float* zback_out = nullptr; ///< nullptr when the image has no ZBack
    bool prune_transparent = false;
};

/// Records, groups and pieces of a chunk (step 1 to 3).
struct SweepView {
    const uint32_t* val = nullptr;    ///< record r: (sample << 1) | is_back
    const uint64_t* key = nullptr;    ///< record r: (pixel << 32) | depth key
    const uint32_t* gfirst = nullptr; ///< group g: its first and last record
    const uint32_t* glast = nullptr;
    const uint32_t* pgroup = nullptr; ///< piece k: its group
    const uint32_t* pfirst = nullptr; ///< piece k: first part (intervals)
    const uint32_t* pcount = nullptr; ///< piece k: part count (0: a point piece)
    const uint32_t* part_sample = nullptr;
};

__device__ __forceinline__ uint32_t thread_index()
{
    return blockIdx.x * blockDim.x + threadIdx.x;
}

__device__ __forceinline__ double depth_of_record(const uint64_t* key, uint32_t r)
{
    return double(key_float(uint32_t(key[r])));
}

// ---- step 1: records -------------------------------------------------------------------------

__global__ void records_kernel(ChunkView c, uint64_t* key, uint32_t* second, uint32_t* val)
{
    const uint32_t j = thread_index();
    if (j >= c.nsamp)
        return;
    const uint64_t pixel = uint64_t(find_pixel(c.off, 0, c.npix - 1, j)) << 32;
    const uint32_t back = order_key(back_of(c, j));
    key[2 * j] = pixel | order_key(front_of(c, j));
    key[2 * j + 1] = pixel | back;
    // Within one depth: back records first, then the front records by back depth (points,
    // whose back depth is their depth, before volumes), ties in stored order.
    second[2 * j] = back;
    second[2 * j + 1] = 0u;
    val[2 * j] = 2 * j;
    val[2 * j + 1] = 2 * j + 1;
}

__global__ void gather_keys_kernel(uint32_t nr, const uint64_t* key, const uint32_t* val,
                                   uint64_t* out)
{
    const uint32_t r = thread_index();
    if (r < nr)
        out[r] = key[val[r]];
}

__global__ void post_sort_kernel(ChunkView c, uint32_t nr, const uint64_t* key, const uint32_t* val,
                                 uint32_t* rseg, uint32_t* head, int* delta, uint32_t* point_front,
                                 uint32_t* rs, uint32_t* re)
{
    const uint32_t r = thread_index();
    if (r >= nr)
        return;
    rseg[r] = uint32_t(key[r] >> 32);
    head[r] = (r == 0 || key[r] != key[r - 1]) ? 1u : 0u;
    const uint32_t j = val[r] >> 1;
    const bool back = (val[r] & 1u) != 0;
    const bool volume = is_volume(c, j);
    delta[r] = volume ? (back ? -1 : 1) : 0;
    point_front[r] = (!volume && !back) ? 1u : 0u;
    if (back)
        re[j] = r;
    else
        rs[j] = r;
}

// ---- step 2: groups and pieces ---------------------------------------------------------------

struct GroupArrays {
    uint32_t* gfirst;
    uint32_t* glast;
    uint32_t* gpoints; ///< point samples at the group's depth
    uint32_t* gactive; ///< volumes active over the interval after it (0: no interval piece)
    uint32_t* gcount;  ///< pieces of the group (0, 1 or 2)
};

__device__ __forceinline__ bool group_last(uint32_t r, uint32_t nr, const uint32_t* head)
{
    return r + 1 == nr || head[r + 1] != 0u;
}

__global__ void groups_kernel(uint32_t nr, const uint32_t* rseg, const uint32_t* head,
                              const uint32_t* rgid, const int* active, const uint32_t* points,
                              GroupArrays g, uint32_t* pix_pieces)
{
    const uint32_t r = thread_index();
    if (r >= nr)
        return;
    const uint32_t k = rgid[r] - 1;
    if (head[r])
        g.gfirst[k] = r;
    if (!group_last(r, nr, head))
        return;
    const bool interval = r + 1 < nr && rseg[r + 1] == rseg[r] && active[r] > 0;
    g.glast[k] = r;
    g.gpoints[k] = points[r];
    g.gactive[k] = interval ? uint32_t(active[r]) : 0u;
    g.gcount[k] = (points[r] > 0 ? 1u : 0u) + (interval ? 1u : 0u);
    if (g.gcount[k] > 0)
        atomicAdd(&pix_pieces[rseg[r]], g.gcount[k]);
}

__global__ void pieces_kernel(uint32_t ng, const uint64_t* key, const uint32_t* rseg, GroupArrays g,
                              const uint32_t* gpiece, uint32_t* pgroup, uint32_t* pcount,
                              uint32_t* ppixel)
{
    const uint32_t k = thread_index();
    if (k >= ng)
        return;
    uint32_t piece = gpiece[k];
    const uint32_t pixel = rseg[g.glast[k]];
    if (g.gpoints[k] > 0) {
        pgroup[piece] = k;
        pcount[piece] = 0;
        ppixel[piece++] = pixel;
    }
    if (g.gactive[k] > 0) {
        pgroup[piece] = k;
        pcount[piece] = g.gactive[k];
        ppixel[piece] = pixel;
    }
}

// ---- step 3: parts of the intervals ----------------------------------------------------------

__global__ void volume_parts_kernel(ChunkView c, const uint32_t* rgid, const uint32_t* rs,
                                    const uint32_t* re, uint64_t* vcount)
{
    const uint32_t j = thread_index();
    if (j < c.nsamp)
        vcount[j] = is_volume(c, j) ? uint64_t(rgid[re[j]] - rgid[rs[j]]) : 0u;
}

/// The largest j in [0, n) with off[j] <= q (off non-decreasing, off[0] = 0).
__device__ __forceinline__ uint32_t find_owner(const uint64_t* off, uint32_t n, uint64_t q)
{
    uint32_t lo = 0, hi = n - 1;
    while (lo < hi) {
        const uint32_t mid = lo + (hi - lo + 1) / 2;
        if (off[mid] <= q)
            lo = mid;
        else
            hi = mid - 1;
    }
    return lo;
}

__global__ void expand_parts_kernel(uint32_t nsamp, uint64_t nparts, const uint64_t* voff,
                                    const uint32_t* rgid, const uint32_t* rs,
                                    const uint32_t* gpoints, const uint32_t* gpiece, uint64_t* pkey,
                                    uint32_t* pval)
{
    const uint64_t q = uint64_t(blockIdx.x) * blockDim.x + threadIdx.x;
    if (q >= nparts)
        return;
    const uint32_t j = find_owner(voff, nsamp, q);
    const uint32_t g = rgid[rs[j]] - 1 + uint32_t(q - voff[j]);
    const uint32_t piece = gpiece[g] + (gpoints[g] > 0 ? 1u : 0u);
    // Front record position: the sample's rank in sorted order.
    pkey[q] = (uint64_t(piece) << 32) | rs[j];
    pval[q] = j;
}

// ---- step 4: write ---------------------------------------------------------------------------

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
/// `coefficient(sample, fraction)` the weight of each part's colour.
struct GroupMerge {
    double alpha = 0.0;
    int opaque = 0;
    bool single = false; ///< a lone whole sample: coefficient 1
    double w = 1.0;

    __device__ double coefficient(float a, double fraction) const
    {
        if (opaque > 0)
            return is_opaque(a) ? 1.0 / double(opaque) : 0.0;
        if (single)
            return 1.0;
        return w * fraction * emission_weight(double(a));
    }
};

__device__ GroupMerge merge_group(const ChunkView& c, const SweepView& s, uint32_t k, double here,
                                  double there, const float* alpha)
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
        m.opaque += is_opaque(alpha[j]) ? 1 : 0;
        depth += fraction * optical_depth(double(alpha[j]));
    });
    if (m.opaque > 0) {
        m.alpha = 1.0;
    } else if (parts == 1 && first_fraction == 1.0) {
        m.single = true;
        m.alpha = alpha[first_sample];
    } else {
        m.alpha = alpha_of_depth(depth);
        m.w = merge_weight(m.alpha, depth);
    }
    return m;
}

__global__ void write_kernel(ChunkView c, SweepView s, WriteView w, uint32_t npieces,
                             const uint64_t* key, double* piece_alpha, uint32_t* keep)
{
    const uint32_t k = thread_index();
    if (k >= npieces)
        return;
    const uint32_t g = s.pgroup[k];
    const double here = depth_of_record(key, s.glast[g]);
    const double there = s.pcount[k] == 0 ? here : depth_of_record(key, s.glast[g] + 1);
    if (w.z_out)
        w.z_out[k] = float(here);
    if (w.zback_out)
        w.zback_out[k] = float(there);
    bool zero = true;
    for (int a = 0; a < w.group_count; ++a) {
        const GroupView& gv = w.groups[a];
        const GroupMerge m = merge_group(c, s, k, here, there, gv.alpha_in);
        gv.alpha_out[k] = float(m.alpha);
        piece_alpha[size_t(a) * npieces + k] = m.alpha;
        zero = zero && m.alpha == 0.0;
        for (int q = gv.first_colour; q < gv.first_colour + gv.colour_count; ++q) {
            const float* colour = w.colours[q].in;
            double sum = 0.0;
            for_each_part(c, s, k, here, there, [&](uint32_t j, double fraction) {
                const double coefficient = m.coefficient(gv.alpha_in[j], fraction);
                if (coefficient != 0.0)
                    sum += coefficient * colour[j];
            });
            w.colours[q].out[k] = float(sum);
            zero = zero && sum == 0.0;
        }
    }
    if (w.id_count > 0) {
        // Ids are never blended: those of the first part visible in any group, else the first.
        uint32_t from = UINT_MAX, first = UINT_MAX;
        for_each_part(c, s, k, here, there, [&](uint32_t j, double) {
            if (first == UINT_MAX)
                first = j;
            for (int a = 0; a < w.group_count && from == UINT_MAX; ++a)
                if (w.groups[a].alpha_in[j] > 0.0f)
                    from = j;
        });
        if (from == UINT_MAX)
            from = first;
        for (int q = 0; q < w.id_count; ++q)
            w.ids[q].out[k] = w.ids[q].in[from];
    }
    keep[k] = (w.prune_transparent && zero) ? 0u : 1u;
}

// ---- step 5: pruning and compaction ----------------------------------------------------------

/// Per (pixel, alpha group): the index, within the pixel, of the first kept piece at which the
/// group is done (opaque, or accumulated alpha at the threshold); the pixel's cut is the
/// greatest over its groups (UINT_MAX: some group is never done).
__global__ void occluded_kernel(int npix, int groups, uint32_t npieces, const uint32_t* pix_first,
                                const uint32_t* pix_pieces, const double* piece_alpha,
                                const uint32_t* keep, float threshold, uint32_t* pix_cut)
{
    const uint32_t t = thread_index();
    if (t >= uint32_t(npix) * uint32_t(groups))
        return;
    const uint32_t p = t / uint32_t(groups), a = t % uint32_t(groups);
    const double* alpha = piece_alpha + size_t(a) * npieces;
    double accumulated = 0.0, unused = 0.0;
    uint32_t done = UINT_MAX;
    for (uint32_t i = 0; i < pix_pieces[p]; ++i) {
        const uint32_t k = pix_first[p] + i;
        if (!keep[k])
            continue;
        ::fpc::detail::over(accumulated, unused, alpha[k], alpha[k]);
        if (is_opaque(alpha[k]) || (threshold < 1.0f && accumulated >= threshold)) {
            done = i;
            break;
        }
    }
    atomicMax(&pix_cut[p], done);
}

__global__ void cut_kernel(uint32_t npieces, const uint32_t* ppixel, const uint32_t* pix_first,
                           const uint32_t* pix_cut, uint32_t* keep)
{
    const uint32_t k = thread_index();
    if (k >= npieces)
        return;
    const uint32_t p = ppixel[k];
    if (pix_cut[p] != UINT_MAX && k - pix_first[p] > pix_cut[p])
        keep[k] = 0u;
}

__global__ void count_kept_kernel(uint32_t npieces, const uint32_t* ppixel, const uint32_t* keep,
                                  uint32_t* pix_kept)
{
    const uint32_t k = thread_index();
    if (k < npieces && keep[k])
        atomicAdd(&pix_kept[ppixel[k]], 1u);
}

template <class T>
__global__ void compact_kernel(uint32_t npieces, const uint32_t* keep, const uint32_t* kidx,
                               const T* in, T* out)
{
    const uint32_t k = thread_index();
    if (k < npieces && keep[k])
        out[kidx[k]] = in[k];
}

unsigned blocks(uint64_t n, unsigned threads = 256)
{
    return unsigned((n + threads - 1) / threads);
}

// ---- host side -------------------------------------------------------------------------------

/// Device buffers and a stream, kept per thread across calls.
struct TidyContext {
    cudaStream_t stream = nullptr;
    DeviceBuffer input, records, pieces, parts, output, temp;

    TidyContext()
    {
        if (usable_device_count() <= 0)
            throw Error(ErrorCode::NoDevice,
                        "CUDA tidy: no usable CUDA device (" + device_status() + ")");
        FPC_CUDA_CHECK(cudaStreamCreateWithFlags(&stream, cudaStreamNonBlocking));
    }
    ~TidyContext()
    {
        if (stream) {
            cudaStreamSynchronize(stream);
            cudaStreamDestroy(stream);
        }
    }
    TidyContext(const TidyContext&) = delete;
    TidyContext& operator=(const TidyContext&) = delete;

    /// Runs a CUB call twice: once for its temporary size, once with the storage.
    template <class Call> void cub(Call call)
    {
        size_t bytes = 0;
        FPC_CUDA_CHECK(call(nullptr, bytes));
        void* storage = temp.reserve(bytes, stream);
        FPC_CUDA_CHECK(call(storage, bytes));
    }

    template <class T> T read(const T* device_value)
    {
        T value;
        FPC_CUDA_CHECK(
            cudaMemcpyAsync(&value, device_value, sizeof(T), cudaMemcpyDeviceToHost, stream));
        FPC_CUDA_CHECK(cudaStreamSynchronize(stream));
        return value;
    }
};

TidyContext& thread_context()
{
    thread_local TidyContext context;
    return context;
}

/// The tidy of one chunk, on the host: sample counts per pixel and the channels' values.
struct ChunkResult {
    std::vector<uint32_t> counts;
    std::vector<std::vector<float>> floats;   ///< per channel (empty for UINT)
    std::vector<std::vector<uint32_t>> uints; ///< per channel (empty for float)
};

int bits_for(uint64_t n)
{
    int bits = 0;
    while (bits < 32 && (uint64_t(1) << bits) < n)
        ++bits;
    return bits;
}

/// Per-channel device arrays of one step, npieces long (float or UINT by channel type).
struct ChannelArrays {
    std::vector<float*> floats;
    std::vector<uint32_t*> uints;
};

ChannelArrays channel_arrays(Layout& layout, const std::vector<Channel>& channels, size_t count)
{
    ChannelArrays a;
    for (const Channel& ch : channels) {
        const bool uint = ch.type == PixelType::Uint;
        a.uints.push_back(uint ? layout.take<uint32_t>(count) : nullptr);
        a.floats.push_back(uint ? nullptr : layout.take<float>(count));
    }
    return a;
}

class ChunkTidier {
public:
    ChunkTidier(TidyContext& ctx, const DeepImage& src, const ::fpc::detail::TidyLayout& layout,
                const TidyOptions& options)
        : m_ctx(ctx), m_src(src), m_layout(layout), m_options(options)
    {
    }

    ChunkResult run(int64_t p0, int64_t p1)
    {
        m_npix = int(p1 - p0);
        const uint64_t base = m_src.offsets()[p0];
        const uint64_t nsamp = m_src.offsets()[p1] - base;
        if (nsamp > kMaxChunkSamples)
            throw Error(ErrorCode::OutOfMemory, "CUDA tidy: one row of the image holds " +
                                                    std::to_string(nsamp) +
                                                    " samples, more than one pass takes");
        m_nsamp = uint32_t(nsamp);
        ChunkResult result;
        result.counts.assign(size_t(m_npix), 0u);
        result.floats.resize(m_src.channels().size());
        result.uints.resize(m_src.channels().size());
        if (m_npix == 0)
            return result;
        upload(p0, base);
        if (m_nsamp == 0)
            return result;
        sort_records();
        const uint32_t npieces = count_pieces();
        list_parts(npieces);
        ChannelArrays out = write_pieces(npieces);
        const uint32_t* counts = m_pix_pieces;
        uint32_t kept = npieces;
        if (m_options.prune_transparent || m_options.prune_occluded)
            kept = prune(npieces, out, counts);
        download(result, out, counts, kept);
        return result;
    }

private:
    void upload(int64_t p0, uint64_t base)
    {
        const std::vector<Channel>& channels = m_src.channels();
        Layout sizing;
        input_layout(sizing);
        Layout carving(m_ctx.input.reserve(sizing.size(), m_ctx.stream));
        input_layout(carving);
        cudaStream_t s = m_ctx.stream;
        std::vector<uint32_t> off(size_t(m_npix) + 1);
        for (int p = 0; p <= m_npix; ++p)
            off[size_t(p)] = uint32_t(m_src.offsets()[p0 + p] - base);
        FPC_CUDA_CHECK(cudaMemcpyAsync(m_off, off.data(), off.size() * sizeof(uint32_t),
                                       cudaMemcpyHostToDevice, s));
        for (size_t c = 0; c < channels.size() && m_nsamp > 0; ++c) {
            if (m_in.floats[c])
                FPC_CUDA_CHECK(cudaMemcpyAsync(m_in.floats[c], m_src.floats(int(c)) + base,
                                               m_nsamp * sizeof(float), cudaMemcpyHostToDevice, s));
            else
                FPC_CUDA_CHECK(cudaMemcpyAsync(m_in.uints[c], m_src.uints(int(c)) + base,
                                               m_nsamp * sizeof(uint32_t), cudaMemcpyHostToDevice,
                                               s));
        }
        FPC_CUDA_CHECK(cudaMemsetAsync(m_pix_pieces, 0, size_t(m_npix) * sizeof(uint32_t), s));
        // The host vector goes out of scope: wait for the copy of it.
        FPC_CUDA_CHECK(cudaStreamSynchronize(s));
        m_chunk.npix = m_npix;
        m_chunk.nsamp = m_nsamp;
        m_chunk.off = m_off;
        m_chunk.z = m_layout.z >= 0 ? m_in.floats[size_t(m_layout.z)] : nullptr;
        m_chunk.zback = m_layout.zback >= 0 ? m_in.floats[size_t(m_layout.zback)] : nullptr;
    }

    /// Input channels, offsets, records and groups of the chunk: one routine sizes and carves.
    void input_layout(Layout& l)
    {
        const size_t ns = m_nsamp, nr = 2 * ns, np = size_t(m_npix);
        m_off = l.take<uint32_t>(np + 1);
        m_in = channel_arrays(l, m_src.channels(), ns);
        m_pix_pieces = l.take<uint32_t>(np);
        m_pix_first = l.take<uint32_t>(np);
        m_key_a = l.take<uint64_t>(nr);
        m_key = l.take<uint64_t>(nr);
        m_second_a = l.take<uint32_t>(nr);
        m_second = l.take<uint32_t>(nr);
        m_val_a = l.take<uint32_t>(nr);
        m_val = l.take<uint32_t>(nr);
        m_rseg = l.take<uint32_t>(nr);
        m_head = l.take<uint32_t>(nr);
        m_rgid = l.take<uint32_t>(nr);
        m_delta = l.take<int>(nr);
        m_active = l.take<int>(nr);
        m_point_front = l.take<uint32_t>(nr);
        m_points = l.take<uint32_t>(nr);
        m_rs = l.take<uint32_t>(ns);
        m_re = l.take<uint32_t>(ns);
        m_groups.gfirst = l.take<uint32_t>(nr);
        m_groups.glast = l.take<uint32_t>(nr);
        m_groups.gpoints = l.take<uint32_t>(nr);
        m_groups.gactive = l.take<uint32_t>(nr);
        m_groups.gcount = l.take<uint32_t>(nr);
        m_gpiece = l.take<uint32_t>(nr);
        m_vcount = l.take<uint64_t>(ns);
        m_voff = l.take<uint64_t>(ns);
        m_last = l.take<uint32_t>(2);
    }

    void sort_records()
    {
        cudaStream_t s = m_ctx.stream;
        const uint32_t nr = 2 * m_nsamp;
        records_kernel<<<blocks(m_nsamp), 256, 0, s>>>(m_chunk, m_key_a, m_second_a, m_val_a);
        FPC_CUDA_CHECK_LAUNCH(records_kernel);
        // Stable: by the secondary key, then by (pixel, depth).
        m_ctx.cub([&](void* t, size_t& b) {
            return cub::DeviceRadixSort::SortPairs(t, b, m_second_a, m_second, m_val_a, m_val,
                                                   int64_t(nr), 0, 32, s);
        });
        gather_keys_kernel<<<blocks(nr), 256, 0, s>>>(nr, m_key_a, m_val, m_key);
        FPC_CUDA_CHECK_LAUNCH(gather_keys_kernel);
        const int end_bit = 32 + bits_for(uint64_t(m_npix));
        m_ctx.cub([&](void* t, size_t& b) {
            return cub::DeviceRadixSort::SortPairs(t, b, m_key, m_key_a, m_val, m_val_a,
                                                   int64_t(nr), 0, end_bit, s);
        });
        std::swap(m_key, m_key_a);
        std::swap(m_val, m_val_a);
        post_sort_kernel<<<blocks(nr), 256, 0, s>>>(m_chunk, nr, m_key, m_val, m_rseg, m_head,
                                                    m_delta, m_point_front, m_rs, m_re);
        FPC_CUDA_CHECK_LAUNCH(post_sort_kernel);
    }

    /// Groups, pieces per group and pixel, and the piece numbering; returns the piece count.
    uint32_t count_pieces()
    {
        cudaStream_t s = m_ctx.stream;
        const uint32_t nr = 2 * m_nsamp;
        m_ctx.cub([&](void* t, size_t& b) {
            return cub::DeviceScan::InclusiveSum(t, b, m_head, m_rgid, int64_t(nr), s);
        });
        m_ctx.cub([&](void* t, size_t& b) {
            return cub::DeviceScan::InclusiveSumByKey(t, b, m_rseg, m_delta, m_active, int64_t(nr),
                                                      ::cuda::std::equal_to<>(), s);
        });
        m_ctx.cub([&](void* t, size_t& b) {
            return cub::DeviceScan::InclusiveSumByKey(t, b, m_rgid, m_point_front, m_points,
                                                      int64_t(nr), ::cuda::std::equal_to<>(), s);
        });
        groups_kernel<<<blocks(nr), 256, 0, s>>>(nr, m_rseg, m_head, m_rgid, m_active, m_points,
                                                 m_groups, m_pix_pieces);
        FPC_CUDA_CHECK_LAUNCH(groups_kernel);
        m_ng = m_ctx.read(m_rgid + nr - 1);
        m_ctx.cub([&](void* t, size_t& b) {
            return cub::DeviceScan::ExclusiveSum(t, b, m_groups.gcount, m_gpiece, int64_t(m_ng), s);
        });
        m_ctx.cub([&](void* t, size_t& b) {
            return cub::DeviceScan::ExclusiveSum(t, b, m_pix_pieces, m_pix_first, int64_t(m_npix),
                                                 s);
        });
        FPC_CUDA_CHECK(cudaMemcpyAsync(m_last, m_gpiece + m_ng - 1, sizeof(uint32_t),
                                       cudaMemcpyDeviceToDevice, s));
        FPC_CUDA_CHECK(cudaMemcpyAsync(m_last + 1, m_groups.gcount + m_ng - 1, sizeof(uint32_t),
                                       cudaMemcpyDeviceToDevice, s));
        uint32_t last[2];
        FPC_CUDA_CHECK(cudaMemcpyAsync(last, m_last, sizeof(last), cudaMemcpyDeviceToHost, s));
        FPC_CUDA_CHECK(cudaStreamSynchronize(s));
        return last[0] + last[1];
    }

    /// Pieces' tables and the sorted parts of the interval pieces.
    void list_parts(uint32_t npieces)
    {
        cudaStream_t s = m_ctx.stream;
        Layout sizing;
        piece_layout(sizing, npieces);
        Layout carving(m_ctx.pieces.reserve(sizing.size(), s));
        piece_layout(carving, npieces);
        pieces_kernel<<<blocks(m_ng), 256, 0, s>>>(m_ng, m_key, m_rseg, m_groups, m_gpiece,
                                                   m_pgroup, m_pcount, m_ppixel);
        FPC_CUDA_CHECK_LAUNCH(pieces_kernel);
        m_ctx.cub([&](void* t, size_t& b) {
            return cub::DeviceScan::ExclusiveSum(t, b, m_pcount, m_pfirst, int64_t(npieces), s);
        });
        volume_parts_kernel<<<blocks(m_nsamp), 256, 0, s>>>(m_chunk, m_rgid, m_rs, m_re, m_vcount);
        FPC_CUDA_CHECK_LAUNCH(volume_parts_kernel);
        m_ctx.cub([&](void* t, size_t& b) {
            return cub::DeviceScan::ExclusiveSum(t, b, m_vcount, m_voff, int64_t(m_nsamp), s);
        });
        const uint64_t nparts =
            m_ctx.read(m_voff + m_nsamp - 1) + m_ctx.read(m_vcount + m_nsamp - 1);
        if (nparts > uint64_t(UINT32_MAX))
            throw Error(ErrorCode::OutOfMemory,
                        "CUDA tidy: the volumes of rows of the image split into " +
                            std::to_string(nparts) + " parts, more than one pass takes");
        Layout part_sizing;
        part_layout(part_sizing, nparts);
        Layout part_carving(m_ctx.parts.reserve(part_sizing.size(), s));
        part_layout(part_carving, nparts);
        if (nparts == 0)
            return;
        expand_parts_kernel<<<blocks(nparts), 256, 0, s>>>(
            m_nsamp, nparts, m_voff, m_rgid, m_rs, m_groups.gpoints, m_gpiece, m_pkey_a, m_pval_a);
        FPC_CUDA_CHECK_LAUNCH(expand_parts_kernel);
        const int end_bit = 32 + bits_for(uint64_t(npieces));
        m_ctx.cub([&](void* t, size_t& b) {
            return cub::DeviceRadixSort::SortPairs(t, b, m_pkey_a, m_pkey, m_pval_a, m_part_sample,
                                                   int64_t(nparts), 0, end_bit, s);
        });
    }

    void piece_layout(Layout& l, uint32_t npieces)
    {
        m_pgroup = l.take<uint32_t>(npieces);
        m_pcount = l.take<uint32_t>(npieces);
        m_pfirst = l.take<uint32_t>(npieces);
        m_ppixel = l.take<uint32_t>(npieces);
        m_keep = l.take<uint32_t>(npieces);
        m_kidx = l.take<uint32_t>(npieces);
        m_piece_alpha = l.take<double>(size_t(npieces) * m_layout.alphas.size());
        m_pix_cut = l.take<uint32_t>(size_t(m_npix));
        m_pix_kept = l.take<uint32_t>(size_t(m_npix));
        m_tables = l.take_bytes(table_bytes());
        m_piece_out = channel_arrays(l, m_src.channels(), npieces);
    }

    void part_layout(Layout& l, uint64_t nparts)
    {
        m_pkey_a = l.take<uint64_t>(nparts);
        m_pkey = l.take<uint64_t>(nparts);
        m_pval_a = l.take<uint32_t>(nparts);
        m_part_sample = l.take<uint32_t>(nparts);
    }

    size_t table_bytes() const
    {
        return (m_layout.alphas.size() + 1) * sizeof(GroupView) +
               (m_src.channels().size() + 1) * (sizeof(ColourView) + sizeof(IdView)) + 64;
    }

    /// The channel tables of the write pass, uploaded into m_tables.
    WriteView write_view(const ChannelArrays& out)
    {
        std::vector<GroupView> groups;
        std::vector<ColourView> colours;
        std::vector<IdView> ids;
        for (size_t g = 0; g < m_layout.alphas.size(); ++g) {
            const int a = m_layout.alphas[g];
            groups.push_back({m_in.floats[size_t(a)], out.floats[size_t(a)], int(colours.size()),
                              int(m_layout.colours[g].size())});
            for (int c : m_layout.colours[g])
                colours.push_back({m_in.floats[size_t(c)], out.floats[size_t(c)]});
        }
        for (int id : m_layout.ids)
            ids.push_back({m_in.uints[size_t(id)], out.uints[size_t(id)]});
        char* at = static_cast<char*>(m_tables);
        WriteView w;
        w.groups = reinterpret_cast<const GroupView*>(at);
        w.group_count = int(groups.size());
        at = upload_table(at, groups);
        w.colours = reinterpret_cast<const ColourView*>(at);
        at = upload_table(at, colours);
        w.ids = reinterpret_cast<const IdView*>(at);
        w.id_count = int(ids.size());
        upload_table(at, ids);
        // The vectors go out of scope: wait for their copies.
        FPC_CUDA_CHECK(cudaStreamSynchronize(m_ctx.stream));
        w.z_out = m_layout.z >= 0 ? out.floats[size_t(m_layout.z)] : nullptr;
        w.zback_out = m_layout.zback >= 0 ? out.floats[size_t(m_layout.zback)] : nullptr;
        w.prune_transparent = m_options.prune_transparent;
        return w;
    }

    template <class T> char* upload_table(char* at, const std::vector<T>& table)
    {
        if (!table.empty())
            FPC_CUDA_CHECK(cudaMemcpyAsync(at, table.data(), table.size() * sizeof(T),
                                           cudaMemcpyHostToDevice, m_ctx.stream));
        const size_t bytes = (table.size() * sizeof(T) + 15) / 16 * 16;
        return at + bytes;
    }

    ChannelArrays write_pieces(uint32_t npieces)
    {
        cudaStream_t s = m_ctx.stream;
        const WriteView w = write_view(m_piece_out);
        SweepView sv;
        sv.val = m_val;
        sv.key = m_key;
        sv.gfirst = m_groups.gfirst;
        sv.glast = m_groups.glast;
        sv.pgroup = m_pgroup;
        sv.pfirst = m_pfirst;
        sv.pcount = m_pcount;
        sv.part_sample = m_part_sample;
        write_kernel<<<blocks(npieces), 128, 0, s>>>(m_chunk, sv, w, npieces, m_key, m_piece_alpha,
                                                     m_keep);
        FPC_CUDA_CHECK_LAUNCH(write_kernel);
        return m_piece_out;
    }

    /// Drops the pruned pieces; returns the kept count, with `out` and `counts` now the
    /// compacted arrays and the kept pieces per pixel.
    uint32_t prune(uint32_t npieces, ChannelArrays& out, const uint32_t*& counts)
    {
        cudaStream_t s = m_ctx.stream;
        const int groups = int(m_layout.alphas.size());
        if (m_options.prune_occluded) {
            FPC_CUDA_CHECK(cudaMemsetAsync(m_pix_cut, 0, size_t(m_npix) * sizeof(uint32_t), s));
            occluded_kernel<<<blocks(uint64_t(m_npix) * uint64_t(groups)), 256, 0, s>>>(
                m_npix, groups, npieces, m_pix_first, m_pix_pieces, m_piece_alpha, m_keep,
                m_options.occluded_threshold, m_pix_cut);
            FPC_CUDA_CHECK_LAUNCH(occluded_kernel);
            cut_kernel<<<blocks(npieces), 256, 0, s>>>(npieces, m_ppixel, m_pix_first, m_pix_cut,
                                                       m_keep);
            FPC_CUDA_CHECK_LAUNCH(cut_kernel);
        }
        m_ctx.cub([&](void* t, size_t& b) {
            return cub::DeviceScan::ExclusiveSum(t, b, m_keep, m_kidx, int64_t(npieces), s);
        });
        const uint32_t kept = m_ctx.read(m_kidx + npieces - 1) + m_ctx.read(m_keep + npieces - 1);
        FPC_CUDA_CHECK(cudaMemsetAsync(m_pix_kept, 0, size_t(m_npix) * sizeof(uint32_t), s));
        count_kept_kernel<<<blocks(npieces), 256, 0, s>>>(npieces, m_ppixel, m_keep, m_pix_kept);
        FPC_CUDA_CHECK_LAUNCH(count_kept_kernel);
        Layout sizing;
        channel_arrays(sizing, m_src.channels(), kept);
        Layout carving(m_ctx.output.reserve(sizing.size(), s));
        ChannelArrays compacted = channel_arrays(carving, m_src.channels(), kept);
        for (size_t c = 0; c < m_src.channels().size(); ++c) {
            if (out.floats[c])
                compact_kernel<float><<<blocks(npieces), 256, 0, s>>>(
                    npieces, m_keep, m_kidx, out.floats[c], compacted.floats[c]);
            else
                compact_kernel<uint32_t><<<blocks(npieces), 256, 0, s>>>(
                    npieces, m_keep, m_kidx, out.uints[c], compacted.uints[c]);
            FPC_CUDA_CHECK_LAUNCH(compact_kernel);
        }
        out = compacted;
        counts = m_pix_kept;
        return kept;
    }

    void download(ChunkResult& result, const ChannelArrays& out, const uint32_t* counts,
                  uint32_t kept)
    {
        cudaStream_t s = m_ctx.stream;
        FPC_CUDA_CHECK(cudaMemcpyAsync(result.counts.data(), counts,
                                       size_t(m_npix) * sizeof(uint32_t), cudaMemcpyDeviceToHost,
                                       s));
        for (size_t c = 0; c < m_src.channels().size(); ++c) {
            if (out.floats[c]) {
                result.floats[c].resize(kept);
                FPC_CUDA_CHECK(cudaMemcpyAsync(result.floats[c].data(), out.floats[c],
                                               size_t(kept) * sizeof(float), cudaMemcpyDeviceToHost,
                                               s));
            } else {
                result.uints[c].resize(kept);
                FPC_CUDA_CHECK(cudaMemcpyAsync(result.uints[c].data(), out.uints[c],
                                               size_t(kept) * sizeof(uint32_t),
                                               cudaMemcpyDeviceToHost, s));
            }
        }
        FPC_CUDA_CHECK(cudaStreamSynchronize(s));
    }

    TidyContext& m_ctx;
    const DeepImage& m_src;
    const ::fpc::detail::TidyLayout& m_layout;
    const TidyOptions& m_options;

    int m_npix = 0;
    uint32_t m_nsamp = 0;
    uint32_t m_ng = 0;
    ChunkView m_chunk;
    // Inputs, records and groups (TidyContext::input).
    uint32_t* m_off = nullptr;
    ChannelArrays m_in;
    uint32_t *m_pix_pieces = nullptr, *m_pix_first = nullptr;
    uint64_t *m_key_a = nullptr, *m_key = nullptr;
    uint32_t *m_second_a = nullptr, *m_second = nullptr, *m_val_a = nullptr, *m_val = nullptr;
    uint32_t *m_rseg = nullptr, *m_head = nullptr, *m_rgid = nullptr;
    int *m_delta = nullptr, *m_active = nullptr;
    uint32_t *m_point_front = nullptr, *m_points = nullptr, *m_rs = nullptr, *m_re = nullptr;
    GroupArrays m_groups{};
    uint32_t* m_gpiece = nullptr;
    uint64_t *m_vcount = nullptr, *m_voff = nullptr;
    uint32_t* m_last = nullptr;
    // Pieces (TidyContext::pieces).
    uint32_t *m_pgroup = nullptr, *m_pcount = nullptr, *m_pfirst = nullptr, *m_ppixel = nullptr;
    uint32_t *m_keep = nullptr, *m_kidx = nullptr, *m_pix_cut = nullptr, *m_pix_kept = nullptr;
    double* m_piece_alpha = nullptr;
    void* m_tables = nullptr;
    ChannelArrays m_piece_out;
    // Parts (TidyContext::parts).
    uint64_t *m_pkey_a = nullptr, *m_pkey = nullptr;
    uint32_t *m_pval_a = nullptr, *m_part_sample = nullptr;
};

} // namespace
} // namespace detail

DeepImage tidy(const DeepImage& src, const ::fpc::detail::TidyLayout& layout,
               const TidyOptions& options, uint64_t chunk_samples)
{
    using namespace detail;
    TidyContext& ctx = thread_context();
    const Box2i& dw = src.data_window();
    const int width = dw.width();
    std::vector<uint32_t> counts(size_t(src.pixel_count()));
    std::vector<ChunkResult> chunks;
    std::vector<int64_t> chunk_first;
    const uint64_t* off = src.offsets();
    ChunkTidier tidier(ctx, src, layout, options);
    for (int y = dw.ymin; !dw.empty() && y <= dw.ymax;) {
        // Whole rows, at least one, of at most chunk_samples samples.
        int y1 = y;
        const int64_t p0 = int64_t(y - dw.ymin) * width;
        while (y1 < dw.ymax && off[int64_t(y1 + 2 - dw.ymin) * width] - off[p0] <= chunk_samples)
            ++y1;
        const int64_t p1 = int64_t(y1 + 1 - dw.ymin) * width;
        chunks.push_back(tidier.run(p0, p1));
        std::copy(chunks.back().counts.begin(), chunks.back().counts.end(), counts.begin() + p0);
        chunk_first.push_back(p0);
        y = y1 + 1;
    }
    DeepImage dst(src.data_window(), src.display_window(), src.channels());
    dst.set_sample_counts(counts.data());
    for (size_t k = 0; k < chunks.size(); ++k) {
        const uint64_t at = dst.offsets()[chunk_first[k]];
        for (int c = 0; c < src.channel_count(); ++c) {
            const ChunkResult& r = chunks[k];
            if (src.channels()[size_t(c)].type == PixelType::Uint)
                std::copy(r.uints[size_t(c)].begin(), r.uints[size_t(c)].end(), dst.uints(c) + at);
            else
                std::copy(r.floats[size_t(c)].begin(), r.floats[size_t(c)].end(),
                          dst.floats(c) + at);
        }
    }
    dst.set_state(DeepState::Tidy);
    return dst;
}

} // namespace cuda
FPC_NAMESPACE_END
