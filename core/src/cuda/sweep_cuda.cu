// ChunkSweep (sweep_pvt.cuh): records, pieces and parts of a chunk, and the compaction and
// download the CUDA tidy and holdout share.
#include "cuda/device.h"
#include "cuda/sweep_pvt.cuh"

#include <fpc/error.h>

#include <cub/device/device_radix_sort.cuh>
#include <cub/device/device_scan.cuh>

#include <algorithm>
#include <string>

FPC_NAMESPACE_BEGIN
namespace cuda {
namespace detail {
namespace {

/// Samples one chunk may hold: its records (two per sample) are counted in 32 bits.
constexpr uint64_t kMaxChunkSamples = uint64_t(1) << 30;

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

__global__ void pieces_kernel(uint32_t ng, const uint32_t* rseg, GroupArrays g,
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
    // The front record's position is the sample's rank in sorted order.
    pkey[q] = (uint64_t(piece) << 32) | rs[j];
    pval[q] = j;
}

// ---- compaction ------------------------------------------------------------------------------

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

int bits_for(uint64_t n)
{
    int bits = 0;
    while (bits < 32 && (uint64_t(1) << bits) < n)
        ++bits;
    return bits;
}

} // namespace

SweepContext::SweepContext()
{
    if (usable_device_count() <= 0)
        throw Error(ErrorCode::NoDevice, "CUDA: no usable CUDA device (" + device_status() + ")");
    FPC_CUDA_CHECK(cudaStreamCreateWithFlags(&stream, cudaStreamNonBlocking));
}

SweepContext::~SweepContext()
{
    if (stream) {
        cudaStreamSynchronize(stream);
        cudaStreamDestroy(stream);
    }
}

SweepContext& thread_sweep_context()
{
    thread_local SweepContext context;
    return context;
}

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

size_t channel_table_bytes(size_t channels)
{
    // Four tables (groups, colours, ids, masks), each padded to 16 bytes.
    return (channels + 1) * (sizeof(GroupView) + 2 * sizeof(ColourView) + sizeof(IdView)) + 64;
}

namespace {

template <class T> char* upload_table(SweepContext& ctx, char* at, const std::vector<T>& table)
{
    if (!table.empty())
        FPC_CUDA_CHECK(cudaMemcpyAsync(at, table.data(), table.size() * sizeof(T),
                                       cudaMemcpyHostToDevice, ctx.stream));
    return at + (table.size() * sizeof(T) + 15) / 16 * 16;
}

} // namespace

ChannelTables upload_channel_tables(SweepContext& ctx, void* at,
                                    const ::fpc::detail::ChannelGroups& groups,
                                    const ChannelArrays& in, const ChannelArrays& out)
{
    std::vector<GroupView> group_views;
    std::vector<ColourView> colour_views, mask_views;
    std::vector<IdView> id_views;
    for (size_t g = 0; g < groups.alphas.size(); ++g) {
        const size_t a = size_t(groups.alphas[g]);
        group_views.push_back(
            {in.floats[a], out.floats[a], int(colour_views.size()), int(groups.colours[g].size())});
        for (int c : groups.colours[g])
            colour_views.push_back({in.floats[size_t(c)], out.floats[size_t(c)]});
    }
    for (int id : groups.ids)
        id_views.push_back({in.uints[size_t(id)], out.uints[size_t(id)]});
    for (int mask : groups.masks)
        mask_views.push_back({in.floats[size_t(mask)], out.floats[size_t(mask)]});
    char* next = static_cast<char*>(at);
    ChannelTables t;
    t.groups = reinterpret_cast<const GroupView*>(next);
    t.group_count = int(group_views.size());
    next = upload_table(ctx, next, group_views);
    t.colours = reinterpret_cast<const ColourView*>(next);
    next = upload_table(ctx, next, colour_views);
    t.ids = reinterpret_cast<const IdView*>(next);
    t.id_count = int(id_views.size());
    next = upload_table(ctx, next, id_views);
    t.masks = reinterpret_cast<const ColourView*>(next);
    t.mask_count = int(mask_views.size());
    upload_table(ctx, next, mask_views);
    // The vectors go out of scope: wait for their copies.
    FPC_CUDA_CHECK(cudaStreamSynchronize(ctx.stream));
    return t;
}

uint32_t compact_pieces(SweepContext& ctx, const std::vector<Channel>& channels, int npix,
                        uint32_t npieces, const uint32_t* ppixel, const uint32_t* keep,
                        uint32_t* kidx, uint32_t* pix_kept, ChannelArrays& arrays)
{
    cudaStream_t s = ctx.stream;
    ctx.cub([&](void* t, size_t& b) {
        return cub::DeviceScan::ExclusiveSum(t, b, keep, kidx, int64_t(npieces), s);
    });
    const uint32_t kept = ctx.read(kidx + npieces - 1) + ctx.read(keep + npieces - 1);
    FPC_CUDA_CHECK(cudaMemsetAsync(pix_kept, 0, size_t(npix) * sizeof(uint32_t), s));
    count_kept_kernel<<<blocks(npieces), 256, 0, s>>>(npieces, ppixel, keep, pix_kept);
    FPC_CUDA_CHECK_LAUNCH(count_kept_kernel);
    Layout sizing;
    channel_arrays(sizing, channels, kept);
    Layout carving(ctx.output.reserve(sizing.size(), s));
    const ChannelArrays compacted = channel_arrays(carving, channels, kept);
    for (size_t c = 0; c < channels.size(); ++c) {
        if (arrays.floats[c])
            compact_kernel<float><<<blocks(npieces), 256, 0, s>>>(
                npieces, keep, kidx, arrays.floats[c], compacted.floats[c]);
        else
            compact_kernel<uint32_t><<<blocks(npieces), 256, 0, s>>>(
                npieces, keep, kidx, arrays.uints[c], compacted.uints[c]);
        FPC_CUDA_CHECK_LAUNCH(compact_kernel);
    }
    arrays = compacted;
    return kept;
}

ChunkResult download_chunk(SweepContext& ctx, const std::vector<Channel>& channels, int npix,
                           const uint32_t* counts, const ChannelArrays& arrays, uint32_t kept)
{
    cudaStream_t s = ctx.stream;
    ChunkResult result;
    result.counts.resize(size_t(npix));
    result.floats.resize(channels.size());
    result.uints.resize(channels.size());
    FPC_CUDA_CHECK(cudaMemcpyAsync(result.counts.data(), counts, size_t(npix) * sizeof(uint32_t),
                                   cudaMemcpyDeviceToHost, s));
    for (size_t c = 0; c < channels.size() && kept > 0; ++c) {
        if (arrays.floats[c]) {
            result.floats[c].resize(kept);
            FPC_CUDA_CHECK(cudaMemcpyAsync(result.floats[c].data(), arrays.floats[c],
                                           size_t(kept) * sizeof(float), cudaMemcpyDeviceToHost,
                                           s));
        } else {
            result.uints[c].resize(kept);
            FPC_CUDA_CHECK(cudaMemcpyAsync(result.uints[c].data(), arrays.uints[c],
                                           size_t(kept) * sizeof(uint32_t), cudaMemcpyDeviceToHost,
                                           s));
        }
    }
    FPC_CUDA_CHECK(cudaStreamSynchronize(s));
    return result;
}

uint32_t ChunkSweep::run(const DeepImage& src, int z, int zback, int64_t p0, int64_t p1)
{
    m_npix = int(p1 - p0);
    const uint64_t base = m_npix > 0 ? src.offsets()[p0] : 0;
    const uint64_t nsamp = m_npix > 0 ? src.offsets()[p1] - base : 0;
    if (nsamp > kMaxChunkSamples)
        throw Error(ErrorCode::OutOfMemory, "CUDA: one row of the image holds " +
                                                std::to_string(nsamp) +
                                                " samples, more than one pass takes");
    m_nsamp = uint32_t(nsamp);
    m_npieces = 0;
    if (m_npix == 0)
        return 0;
    upload(src, z, zback, p0, base);
    if (m_nsamp == 0)
        return 0;
    sort_records();
    count_pieces();
    list_parts();
    return m_npieces;
}

void ChunkSweep::upload(const DeepImage& src, int z, int zback, int64_t p0, uint64_t base)
{
    const std::vector<Channel>& channels = src.channels();
    Layout sizing;
    input_layout(sizing, channels);
    Layout carving(m_ctx.input.reserve(sizing.size(), m_ctx.stream));
    input_layout(carving, channels);
    cudaStream_t s = m_ctx.stream;
    std::vector<uint32_t> off(size_t(m_npix) + 1);
    for (int p = 0; p <= m_npix; ++p)
        off[size_t(p)] = uint32_t(src.offsets()[p0 + p] - base);
    FPC_CUDA_CHECK(cudaMemcpyAsync(m_off, off.data(), off.size() * sizeof(uint32_t),
                                   cudaMemcpyHostToDevice, s));
    for (size_t c = 0; c < channels.size() && m_nsamp > 0; ++c) {
        if (m_in.floats[c])
            FPC_CUDA_CHECK(cudaMemcpyAsync(m_in.floats[c], src.floats(int(c)) + base,
                                           m_nsamp * sizeof(float), cudaMemcpyHostToDevice, s));
        else
            FPC_CUDA_CHECK(cudaMemcpyAsync(m_in.uints[c], src.uints(int(c)) + base,
                                           m_nsamp * sizeof(uint32_t), cudaMemcpyHostToDevice, s));
    }
    FPC_CUDA_CHECK(cudaMemsetAsync(m_pix_pieces, 0, size_t(m_npix) * sizeof(uint32_t), s));
    FPC_CUDA_CHECK(cudaMemsetAsync(m_pix_first, 0, size_t(m_npix) * sizeof(uint32_t), s));
    // The host vector goes out of scope: wait for the copy of it.
    FPC_CUDA_CHECK(cudaStreamSynchronize(s));
    m_chunk.npix = m_npix;
    m_chunk.nsamp = m_nsamp;
    m_chunk.off = m_off;
    m_chunk.z = z >= 0 ? m_in.floats[size_t(z)] : nullptr;
    m_chunk.zback = zback >= 0 ? m_in.floats[size_t(zback)] : nullptr;
}

/// Input channels, offsets, records and groups of the chunk: one routine sizes and carves.
void ChunkSweep::input_layout(Layout& l, const std::vector<Channel>& channels)
{
    const size_t ns = m_nsamp, nr = 2 * ns, np = size_t(m_npix);
    m_off = l.take<uint32_t>(np + 1);
    m_in = channel_arrays(l, channels, ns);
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
    m_gfirst = l.take<uint32_t>(nr);
    m_glast = l.take<uint32_t>(nr);
    m_gpoints = l.take<uint32_t>(nr);
    m_gactive = l.take<uint32_t>(nr);
    m_gcount = l.take<uint32_t>(nr);
    m_gpiece = l.take<uint32_t>(nr);
    m_vcount = l.take<uint64_t>(ns);
    m_voff = l.take<uint64_t>(ns);
    m_last = l.take<uint32_t>(2);
}

void ChunkSweep::sort_records()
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
        return cub::DeviceRadixSort::SortPairs(t, b, m_key, m_key_a, m_val, m_val_a, int64_t(nr), 0,
                                               end_bit, s);
    });
    std::swap(m_key, m_key_a);
    std::swap(m_val, m_val_a);
    post_sort_kernel<<<blocks(nr), 256, 0, s>>>(m_chunk, nr, m_key, m_val, m_rseg, m_head, m_delta,
                                                m_point_front, m_rs, m_re);
    FPC_CUDA_CHECK_LAUNCH(post_sort_kernel);
}

/// Groups, pieces per group and pixel, and the piece numbering.
void ChunkSweep::count_pieces()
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
    const GroupArrays groups{m_gfirst, m_glast, m_gpoints, m_gactive, m_gcount};
    groups_kernel<<<blocks(nr), 256, 0, s>>>(nr, m_rseg, m_head, m_rgid, m_active, m_points, groups,
                                             m_pix_pieces);
    FPC_CUDA_CHECK_LAUNCH(groups_kernel);
    m_ng = m_ctx.read(m_rgid + nr - 1);
    m_ctx.cub([&](void* t, size_t& b) {
        return cub::DeviceScan::ExclusiveSum(t, b, m_gcount, m_gpiece, int64_t(m_ng), s);
    });
    m_ctx.cub([&](void* t, size_t& b) {
        return cub::DeviceScan::ExclusiveSum(t, b, m_pix_pieces, m_pix_first, int64_t(m_npix), s);
    });
    m_npieces = m_ctx.read(m_gpiece + m_ng - 1) + m_ctx.read(m_gcount + m_ng - 1);
    Layout sizing;
    piece_layout(sizing);
    Layout carving(m_ctx.pieces.reserve(sizing.size(), s));
    piece_layout(carving);
    pieces_kernel<<<blocks(m_ng), 256, 0, s>>>(m_ng, m_rseg, groups, m_gpiece, m_pgroup, m_pcount,
                                               m_ppixel);
    FPC_CUDA_CHECK_LAUNCH(pieces_kernel);
}

/// The sorted parts of the interval pieces.
void ChunkSweep::list_parts()
{
    cudaStream_t s = m_ctx.stream;
    m_ctx.cub([&](void* t, size_t& b) {
        return cub::DeviceScan::ExclusiveSum(t, b, m_pcount, m_pfirst, int64_t(m_npieces), s);
    });
    volume_parts_kernel<<<blocks(m_nsamp), 256, 0, s>>>(m_chunk, m_rgid, m_rs, m_re, m_vcount);
    FPC_CUDA_CHECK_LAUNCH(volume_parts_kernel);
    m_ctx.cub([&](void* t, size_t& b) {
        return cub::DeviceScan::ExclusiveSum(t, b, m_vcount, m_voff, int64_t(m_nsamp), s);
    });
    const uint64_t nparts = m_ctx.read(m_voff + m_nsamp - 1) + m_ctx.read(m_vcount + m_nsamp - 1);
    if (nparts > uint64_t(UINT32_MAX))
        throw Error(ErrorCode::OutOfMemory, "CUDA: the volumes of rows of the image split into " +
                                                std::to_string(nparts) +
                                                " parts, more than one pass takes");
    Layout sizing;
    part_layout(sizing, nparts);
    Layout carving(m_ctx.parts.reserve(sizing.size(), s));
    part_layout(carving, nparts);
    m_view.key = m_key;
    m_view.val = m_val;
    m_view.gfirst = m_gfirst;
    m_view.glast = m_glast;
    m_view.pgroup = m_pgroup;
    m_view.pfirst = m_pfirst;
    m_view.pcount = m_pcount;
    m_view.ppixel = m_ppixel;
    m_view.part_sample = m_part_sample;
    if (nparts == 0)
        return;
    expand_parts_kernel<<<blocks(nparts), 256, 0, s>>>(m_nsamp, nparts, m_voff, m_rgid, m_rs,
                                                       m_gpoints, m_gpiece, m_pkey_a, m_pval_a);
    FPC_CUDA_CHECK_LAUNCH(expand_parts_kernel);
    const int end_bit = 32 + bits_for(uint64_t(m_npieces));
    m_ctx.cub([&](void* t, size_t& b) {
        return cub::DeviceRadixSort::SortPairs(t, b, m_pkey_a, m_pkey, m_pval_a, m_part_sample,
                                               int64_t(nparts), 0, end_bit, s);
    });
}

void ChunkSweep::piece_layout(Layout& l)
{
    m_pgroup = l.take<uint32_t>(m_npieces);
    m_pcount = l.take<uint32_t>(m_npieces);
    m_pfirst = l.take<uint32_t>(m_npieces);
    m_ppixel = l.take<uint32_t>(m_npieces);
}

void ChunkSweep::part_layout(Layout& l, uint64_t nparts)
{
    m_pkey_a = l.take<uint64_t>(nparts);
    m_pkey = l.take<uint64_t>(nparts);
    m_pval_a = l.take<uint32_t>(nparts);
    m_part_sample = l.take<uint32_t>(nparts);
}

} // namespace detail
} // namespace cuda
FPC_NAMESPACE_END
