// The CUDA holdout (fpc/holdout.h). The held-out pixels' main and holdout samples are gathered
// on the host into one image (main samples first, as the CPU sweeps them, with a flag channel
// and the depths in channels of their own), which goes through the sweep (sweep_pvt.cuh).
// Then, per piece, one thread merges all its parts per alpha group (merge_parts) and sums the
// main parts' shares of alpha and colour; per pixel and alpha group, one thread walks the pieces
// front to back for the transmittances T (everything in front) and P (held-out samples in
// front) and scales each kept piece by T / P; a scan compacts the pieces that hold main
// material (holdout.h).
#include "cuda/holdout_cuda.h"
#include "cuda/sweep_pvt.cuh"

#include <fpc/detail/sample_math.h>

#include <algorithm>
#include <climits>
#include <vector>

FPC_NAMESPACE_BEGIN
namespace cuda {
namespace detail {
namespace {

using ::fpc::detail::HoldoutLayout;
using ::fpc::detail::PixelRef;

/// What the merge pass reads and writes besides the sweep.
struct MergeView {
    ChannelTables t;
    const uint32_t* is_holdout = nullptr; ///< per sample of the gathered image
    float* z_out = nullptr;               ///< nullptr when the main image has no Z
    float* zback_out = nullptr;           ///< nullptr when it has no ZBack
};

/// Per piece: kept when it holds main material; per alpha group a, the merged alpha of all
/// parts and the main parts' share of it; per colour q, the main parts' colour sum.
__global__ void merge_kernel(ChunkView c, SweepView s, MergeView v, uint32_t npieces,
                             double* merged, double* share, double* sums, uint32_t* keep)
{
    const uint32_t k = thread_index();
    if (k >= npieces)
        return;
    const double here = piece_front(s, k), there = piece_back(s, k);
    uint32_t first_main = UINT_MAX, from = UINT_MAX;
    for_each_part(c, s, k, here, there, [&](uint32_t j, double) {
        if (v.is_holdout[j])
            return;
        if (first_main == UINT_MAX)
            first_main = j;
        for (int a = 0; a < v.t.group_count && from == UINT_MAX; ++a)
            if (v.t.groups[a].alpha_in[j] > 0.0f)
                from = j;
    });
    keep[k] = first_main != UINT_MAX ? 1u : 0u;
    if (v.z_out)
        v.z_out[k] = float(here);
    if (v.zback_out)
        v.zback_out[k] = float(there);
    for (int a = 0; a < v.t.group_count; ++a) {
        const GroupView& gv = v.t.groups[a];
        const GroupMerge m = merge_group(c, s, k, here, there, gv.alpha_in);
        merged[size_t(a) * npieces + k] = m.alpha; // the walk needs every piece's
        if (!keep[k])
            continue;
        double main_share = 0.0;
        for_each_part(c, s, k, here, there, [&](uint32_t j, double fraction) {
            if (!v.is_holdout[j])
                main_share += m.coefficient(gv.alpha_in[j], fraction) * double(gv.alpha_in[j]);
        });
        share[size_t(a) * npieces + k] = main_share;
        for (int q = gv.first_colour; q < gv.first_colour + gv.colour_count; ++q) {
            const float* colour = v.t.colours[q].in;
            double sum = 0.0;
            for_each_part(c, s, k, here, there, [&](uint32_t j, double fraction) {
                if (!v.is_holdout[j])
                    sum += m.coefficient(gv.alpha_in[j], fraction) * double(colour[j]);
            });
            sums[size_t(q) * npieces + k] = sum;
        }
    }
    if (!keep[k])
        return;
    if (from == UINT_MAX)
        from = first_main;
    copy_unblended(v.t, from, k);
}

/// Per (pixel, alpha group), front to back over every piece (holdout-only ones included): the
/// kept pieces' alpha T m / P and their colour scale T / P.
__global__ void walk_kernel(int npix, ChannelTables t, uint32_t npieces, const uint32_t* pix_first,
                            const uint32_t* pix_pieces, const double* merged, const double* share,
                            const uint32_t* keep, double* scale)
{
    const uint32_t i = thread_index();
    const uint32_t groups = uint32_t(t.group_count);
    if (i >= uint32_t(npix) * groups)
        return;
    const uint32_t p = i / groups, a = i % groups;
    const size_t row = size_t(a) * npieces;
    double transmittance = 1.0; // every piece in front, holdout included
    double held = 1.0;          // the held-out pieces in front
    for (uint32_t n = 0; n < pix_pieces[p]; ++n) {
        const uint32_t k = pix_first[p] + n;
        if (keep[k]) {
            const double f = held > 0.0 ? transmittance / held : 0.0;
            t.groups[a].alpha_out[k] = float(fmin(1.0, f * share[row + k]));
            scale[row + k] = f;
            held = fmax(0.0, held - transmittance * share[row + k]);
        }
        const double m = merged[row + k];
        transmittance = ::fpc::detail::is_opaque(m) ? 0.0 : transmittance * (1.0 - m);
    }
}

__global__ void colours_kernel(ChannelTables t, uint32_t npieces, const double* scale,
                               const double* sums, const uint32_t* keep)
{
    const uint32_t k = thread_index();
    if (k >= npieces || !keep[k])
        return;
    for (int a = 0; a < t.group_count; ++a) {
        const GroupView& gv = t.groups[a];
        for (int q = gv.first_colour; q < gv.first_colour + gv.colour_count; ++q)
            t.colours[q].out[k] =
                float(scale[size_t(a) * npieces + k] * sums[size_t(q) * npieces + k]);
    }
}

/// The held-out pixels' samples, gathered: the main image's channels, then the sweep's depths
/// and the holdout flag. Other pixels have no samples.
struct Gathered {
    DeepImage image;
    int z = -1, zback = -1, flag = -1;
};

Gathered gather(const DeepImage& image, const DeepImage& holdout, const HoldoutLayout& layout,
                const std::vector<uint8_t>& held)
{
    std::vector<Channel> channels = image.channels();
    Gathered g;
    g.z = int(channels.size());
    channels.push_back({"fpc.sweep.z", PixelType::Float, ChannelRole::Color, -1});
    g.zback = int(channels.size());
    channels.push_back({"fpc.sweep.zback", PixelType::Float, ChannelRole::Color, -1});
    g.flag = int(channels.size());
    channels.push_back({"fpc.sweep.holdout", PixelType::Uint, ChannelRole::Id, -1});
    const Box2i& w = image.data_window();
    const auto at = [&](int64_t p) {
        return ::fpc::detail::pixel_at(holdout, w.xmin + int(p % w.width()),
                                       w.ymin + int(p / w.width()));
    };
    std::vector<uint32_t> counts(size_t(image.pixel_count()));
    for (int64_t p = 0; p < image.pixel_count(); ++p)
        counts[size_t(p)] = held[size_t(p)] ? image.samples_in_pixel(p) + at(p).count : 0u;
    g.image = DeepImage(w, image.display_window(), channels);
    g.image.set_sample_counts(counts.data());
    for (int64_t p = 0; p < image.pixel_count(); ++p) {
        if (!held[size_t(p)])
            continue;
        const uint64_t from = image.offsets()[p];
        const uint32_t n = image.samples_in_pixel(p);
        const PixelRef h = at(p);
        uint64_t to = g.image.offsets()[p];
        for (size_t c = 0; c < image.channels().size(); ++c) {
            if (image.channels()[c].type == PixelType::Uint)
                std::copy_n(image.uints(int(c)) + from, n, g.image.uints(int(c)) + to);
            else
                std::copy_n(image.floats(int(c)) + from, n, g.image.floats(int(c)) + to);
        }
        for (uint32_t k = 0; k < n; ++k) {
            const float z = layout.z >= 0 ? image.floats(layout.z)[from + k] : 0.0f;
            g.image.floats(g.z)[to + k] = z;
            g.image.floats(g.zback)[to + k] =
                layout.zback >= 0 ? image.floats(layout.zback)[from + k] : z;
        }
        to += n;
        for (uint32_t k = 0; k < h.count; ++k) {
            for (size_t a = 0; a < layout.alphas.size(); ++a)
                g.image.floats(layout.alphas[a])[to + k] =
                    holdout.floats(layout.holdout_alphas[a])[h.first + k];
            const float z =
                layout.holdout_z >= 0 ? holdout.floats(layout.holdout_z)[h.first + k] : 0.0f;
            g.image.floats(g.z)[to + k] = z;
            g.image.floats(g.zback)[to + k] =
                layout.holdout_zback >= 0 ? holdout.floats(layout.holdout_zback)[h.first + k] : z;
            g.image.uints(g.flag)[to + k] = 1u;
        }
    }
    return g;
}

/// One chunk of the gathered image after its sweep.
class ChunkHoldout {
public:
    ChunkHoldout(SweepContext& ctx, const Gathered& gathered, const DeepImage& image,
                 const HoldoutLayout& layout)
        : m_ctx(ctx), m_sweep(ctx), m_gathered(gathered), m_image(image), m_layout(layout)
    {
    }

    ChunkResult run(int64_t p0, int64_t p1)
    {
        const std::vector<Channel>& channels = m_image.channels();
        const uint32_t npieces =
            m_sweep.run(m_gathered.image, m_gathered.z, m_gathered.zback, p0, p1);
        const int npix = m_sweep.npix();
        if (npieces == 0) {
            ChunkResult empty;
            empty.counts.assign(size_t(npix), 0u);
            empty.floats.resize(channels.size());
            empty.uints.resize(channels.size());
            return empty;
        }
        cudaStream_t s = m_ctx.stream;
        Layout sizing;
        finish_layout(sizing, npieces, npix);
        Layout carving(m_ctx.finish.reserve(sizing.size(), s));
        finish_layout(carving, npieces, npix);
        const ChannelArrays& in = m_sweep.inputs();
        MergeView v;
        v.t = upload_channel_tables(m_ctx, m_tables, m_layout, in, m_out);
        v.is_holdout = in.uints[size_t(m_gathered.flag)];
        v.z_out = m_layout.z >= 0 ? m_out.floats[size_t(m_layout.z)] : nullptr;
        v.zback_out = m_layout.zback >= 0 ? m_out.floats[size_t(m_layout.zback)] : nullptr;
        merge_kernel<<<blocks(npieces, 128), 128, 0, s>>>(
            m_sweep.chunk(), m_sweep.view(), v, npieces, m_merged, m_share, m_sums, m_keep);
        FPC_CUDA_CHECK_LAUNCH(merge_kernel);
        const uint64_t walkers = uint64_t(npix) * uint64_t(m_layout.alphas.size());
        walk_kernel<<<blocks(walkers), 256, 0, s>>>(npix, v.t, npieces, m_sweep.pix_first(),
                                                    m_sweep.pix_pieces(), m_merged, m_share, m_keep,
                                                    m_scale);
        FPC_CUDA_CHECK_LAUNCH(walk_kernel);
        colours_kernel<<<blocks(npieces), 256, 0, s>>>(v.t, npieces, m_scale, m_sums, m_keep);
        FPC_CUDA_CHECK_LAUNCH(colours_kernel);
        const uint32_t kept = compact_pieces(m_ctx, channels, npix, npieces, m_sweep.view().ppixel,
                                             m_keep, m_kidx, m_pix_kept, m_out);
        return download_chunk(m_ctx, channels, npix, m_pix_kept, m_out, kept);
    }

private:
    void finish_layout(Layout& l, uint32_t npieces, int npix)
    {
        const size_t groups = m_layout.alphas.size();
        const size_t channels = m_image.channels().size();
        m_keep = l.take<uint32_t>(npieces);
        m_kidx = l.take<uint32_t>(npieces);
        m_pix_kept = l.take<uint32_t>(size_t(npix));
        m_merged = l.take<double>(groups * npieces);
        m_share = l.take<double>(groups * npieces);
        m_scale = l.take<double>(groups * npieces);
        m_sums = l.take<double>(channels * npieces);
        m_tables = l.take_bytes(channel_table_bytes(channels));
        m_out = channel_arrays(l, m_image.channels(), npieces);
    }

    SweepContext& m_ctx;
    ChunkSweep m_sweep;
    const Gathered& m_gathered;
    const DeepImage& m_image;
    const HoldoutLayout& m_layout;
    // SweepContext::finish.
    uint32_t *m_keep = nullptr, *m_kidx = nullptr, *m_pix_kept = nullptr;
    double *m_merged = nullptr, *m_share = nullptr, *m_scale = nullptr, *m_sums = nullptr;
    void* m_tables = nullptr;
    ChannelArrays m_out;
};

} // namespace
} // namespace detail

DeepImage deep_holdout(const DeepImage& image, const DeepImage& holdout,
                       const ::fpc::detail::HoldoutLayout& layout, uint64_t chunk_samples)
{
    using namespace detail;
    SweepContext& ctx = thread_sweep_context();
    const Box2i& w = image.data_window();
    std::vector<uint8_t> held(size_t(image.pixel_count()));
    bool untidy_copy = false;
    for (int64_t p = 0; p < image.pixel_count(); ++p) {
        held[size_t(p)] = ::fpc::detail::holds_out(holdout, layout, w.xmin + int(p % w.width()),
                                                   w.ymin + int(p / w.width()))
                              ? 1
                              : 0;
        untidy_copy = untidy_copy || (!held[size_t(p)] && image.samples_in_pixel(p) > 1);
    }
    const Gathered gathered = gather(image, holdout, layout, held);
    ChunkHoldout chunk_holdout(ctx, gathered, image, layout);
    const uint64_t* off = gathered.image.offsets();
    const int width = w.width();
    std::vector<uint32_t> counts(size_t(image.pixel_count()));
    std::vector<ChunkResult> chunks;
    std::vector<int64_t> chunk_first;
    for (int y = w.ymin; !w.empty() && y <= w.ymax;) {
        // Whole rows, at least one, of at most chunk_samples gathered samples.
        int y1 = y;
        const int64_t p0 = int64_t(y - w.ymin) * width;
        while (y1 < w.ymax && off[int64_t(y1 + 2 - w.ymin) * width] - off[p0] <= chunk_samples)
            ++y1;
        const int64_t p1 = int64_t(y1 + 1 - w.ymin) * width;
        chunks.push_back(chunk_holdout.run(p0, p1));
        for (int64_t p = p0; p < p1; ++p)
            counts[size_t(p)] =
                held[size_t(p)] ? chunks.back().counts[size_t(p - p0)] : image.samples_in_pixel(p);
        chunk_first.push_back(p0);
        y = y1 + 1;
    }
    DeepImage dst(w, image.display_window(), image.channels());
    dst.set_sample_counts(counts.data());
    for (size_t k = 0; k < chunks.size(); ++k) {
        const ChunkResult& r = chunks[k];
        const int64_t p0 = chunk_first[k];
        uint64_t from = 0; // next sample of the chunk's result
        for (int64_t p = p0; p < p0 + int64_t(r.counts.size()); ++p) {
            if (!held[size_t(p)]) {
                ::fpc::detail::copy_pixel(image, p, dst);
                continue;
            }
            const uint64_t to = dst.offsets()[p];
            const uint32_t n = r.counts[size_t(p - p0)];
            for (int c = 0; c < image.channel_count(); ++c) {
                if (image.channels()[size_t(c)].type == PixelType::Uint)
                    std::copy_n(r.uints[size_t(c)].begin() + int64_t(from), n, dst.uints(c) + to);
                else
                    std::copy_n(r.floats[size_t(c)].begin() + int64_t(from), n, dst.floats(c) + to);
            }
            from += n;
        }
    }
    dst.set_state(untidy_copy && image.state() != DeepState::Tidy ? image.state()
                                                                  : DeepState::Tidy);
    return dst;
}

} // namespace cuda
FPC_NAMESPACE_END
