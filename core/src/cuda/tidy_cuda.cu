// The CUDA tidy (fpc/tidy.h): the sweep's pieces (sweep_pvt.cuh), then
// 4. Write: one thread per piece merges its parts per alpha group as merge_parts does (the same
//    sums in the same order, opaque exact, a lone whole sample bit for bit) and takes its ids
//    and OpenDCX mask and flag bits from its first visible part.
// 5. Pruning (optional): the write flags transparent pieces; the occluded cut is found per pixel
//    and alpha group by walking the pixel's pieces; a scan compacts the kept pieces.
#include "cuda/sweep_pvt.cuh"
#include "cuda/tidy_cuda.h"

#include <fpc/detail/sample_math.h>

#include <algorithm>
#include <climits>
#include <vector>

FPC_NAMESPACE_BEGIN
namespace cuda {
namespace detail {
namespace {

/// What the write pass reads and writes besides the sweep.
struct WriteView {
    ChannelTables t;
    float* z_out = nullptr;     ///< nullptr when the image has no Z
    float* zback_out = nullptr; ///< nullptr when the image has no ZBack
    bool prune_transparent = false;
};

__global__ void write_kernel(ChunkView c, SweepView s, WriteView w, uint32_t npieces,
                             double* piece_alpha, uint32_t* keep)
{
    const uint32_t k = thread_index();
    if (k >= npieces)
        return;
    const double here = piece_front(s, k), there = piece_back(s, k);
    if (w.z_out)
        w.z_out[k] = float(here);
    if (w.zback_out)
        w.zback_out[k] = float(there);
    bool zero = true;
    for (int a = 0; a < w.t.group_count; ++a) {
        const GroupView& gv = w.t.groups[a];
        const GroupMerge m = merge_group(c, s, k, here, there, gv.alpha_in);
        gv.alpha_out[k] = float(m.alpha);
        piece_alpha[size_t(a) * npieces + k] = m.alpha;
        zero = zero && m.alpha == 0.0;
        for (int q = gv.first_colour; q < gv.first_colour + gv.colour_count; ++q) {
            const float* colour = w.t.colours[q].in;
            double sum = 0.0;
            for_each_part(c, s, k, here, there, [&](uint32_t j, double fraction) {
                const double coefficient = m.coefficient(gv.alpha_in[j], fraction);
                if (coefficient != 0.0)
                    sum += coefficient * colour[j];
            });
            w.t.colours[q].out[k] = float(sum);
            zero = zero && sum == 0.0;
        }
    }
    if (w.t.id_count > 0 || w.t.mask_count > 0) {
        // Ids and masks are never blended: those of the first part visible in any group, else
        // of the first.
        uint32_t from = UINT_MAX, first = UINT_MAX;
        for_each_part(c, s, k, here, there, [&](uint32_t j, double) {
            if (first == UINT_MAX)
                first = j;
            for (int a = 0; a < w.t.group_count && from == UINT_MAX; ++a)
                if (w.t.groups[a].alpha_in[j] > 0.0f)
                    from = j;
        });
        if (from == UINT_MAX)
            from = first;
        copy_unblended(w.t, from, k);
    }
    keep[k] = (w.prune_transparent && zero) ? 0u : 1u;
}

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
        if (::fpc::detail::is_opaque(alpha[k]) || (threshold < 1.0f && accumulated >= threshold)) {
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

/// Steps 4 and 5 of one chunk, after its sweep.
class ChunkTidier {
public:
    ChunkTidier(SweepContext& ctx, const DeepImage& src, const ::fpc::detail::TidyLayout& layout,
                const TidyOptions& options)
        : m_ctx(ctx), m_sweep(ctx), m_src(src), m_layout(layout), m_options(options)
    {
    }

    ChunkResult run(int64_t p0, int64_t p1)
    {
        const uint32_t npieces = m_sweep.run(m_src, m_layout.z, m_layout.zback, p0, p1);
        const int npix = m_sweep.npix();
        if (npieces == 0) {
            ChunkResult empty;
            empty.counts.assign(size_t(npix), 0u);
            empty.floats.resize(m_src.channels().size());
            empty.uints.resize(m_src.channels().size());
            return empty;
        }
        Layout sizing;
        finish_layout(sizing, npieces, npix);
        Layout carving(m_ctx.finish.reserve(sizing.size(), m_ctx.stream));
        finish_layout(carving, npieces, npix);
        write(npieces);
        const uint32_t* counts = m_sweep.pix_pieces();
        uint32_t kept = npieces;
        if (m_options.prune_occluded)
            cut_occluded(npieces, npix);
        if (m_options.prune_transparent || m_options.prune_occluded) {
            kept = compact_pieces(m_ctx, m_src.channels(), npix, npieces, m_sweep.view().ppixel,
                                  m_keep, m_kidx, m_pix_kept, m_out);
            counts = m_pix_kept;
        }
        return download_chunk(m_ctx, m_src.channels(), npix, counts, m_out, kept);
    }

private:
    void finish_layout(Layout& l, uint32_t npieces, int npix)
    {
        m_keep = l.take<uint32_t>(npieces);
        m_kidx = l.take<uint32_t>(npieces);
        m_piece_alpha = l.take<double>(size_t(npieces) * m_layout.alphas.size());
        m_pix_cut = l.take<uint32_t>(size_t(npix));
        m_pix_kept = l.take<uint32_t>(size_t(npix));
        m_tables = l.take_bytes(channel_table_bytes(m_src.channels().size()));
        m_out = channel_arrays(l, m_src.channels(), npieces);
    }

    WriteView write_view()
    {
        WriteView w;
        w.t = upload_channel_tables(m_ctx, m_tables, m_layout, m_sweep.inputs(), m_out);
        w.z_out = m_layout.z >= 0 ? m_out.floats[size_t(m_layout.z)] : nullptr;
        w.zback_out = m_layout.zback >= 0 ? m_out.floats[size_t(m_layout.zback)] : nullptr;
        w.prune_transparent = m_options.prune_transparent;
        return w;
    }

    void write(uint32_t npieces)
    {
        const WriteView w = write_view();
        write_kernel<<<blocks(npieces, 128), 128, 0, m_ctx.stream>>>(
            m_sweep.chunk(), m_sweep.view(), w, npieces, m_piece_alpha, m_keep);
        FPC_CUDA_CHECK_LAUNCH(write_kernel);
    }

    void cut_occluded(uint32_t npieces, int npix)
    {
        cudaStream_t s = m_ctx.stream;
        const int groups = int(m_layout.alphas.size());
        FPC_CUDA_CHECK(cudaMemsetAsync(m_pix_cut, 0, size_t(npix) * sizeof(uint32_t), s));
        occluded_kernel<<<blocks(uint64_t(npix) * uint64_t(groups)), 256, 0, s>>>(
            npix, groups, npieces, m_sweep.pix_first(), m_sweep.pix_pieces(), m_piece_alpha, m_keep,
            m_options.occluded_threshold, m_pix_cut);
        FPC_CUDA_CHECK_LAUNCH(occluded_kernel);
        cut_kernel<<<blocks(npieces), 256, 0, s>>>(npieces, m_sweep.view().ppixel,
                                                   m_sweep.pix_first(), m_pix_cut, m_keep);
        FPC_CUDA_CHECK_LAUNCH(cut_kernel);
    }

    SweepContext& m_ctx;
    ChunkSweep m_sweep;
    const DeepImage& m_src;
    const ::fpc::detail::TidyLayout& m_layout;
    const TidyOptions& m_options;
    // SweepContext::finish.
    uint32_t *m_keep = nullptr, *m_kidx = nullptr, *m_pix_cut = nullptr, *m_pix_kept = nullptr;
    double* m_piece_alpha = nullptr;
    void* m_tables = nullptr;
    ChannelArrays m_out;
};

} // namespace
} // namespace detail

DeepImage tidy(const DeepImage& src, const ::fpc::detail::TidyLayout& layout,
               const TidyOptions& options, uint64_t chunk_samples)
{
    using namespace detail;
    detail::ChunkTidier tidier(thread_sweep_context(), src, layout, options);
    const Box2i& dw = src.data_window();
    const int width = dw.width();
    const uint64_t* off = src.offsets();
    std::vector<uint32_t> counts(size_t(src.pixel_count()));
    std::vector<ChunkResult> chunks;
    std::vector<int64_t> chunk_first;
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
        const ChunkResult& r = chunks[k];
        for (int c = 0; c < src.channel_count(); ++c) {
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
