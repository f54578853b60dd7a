// tidy(): per pixel, a sweep over the sorted boundaries (cpu/sample_sweep_pvt.h) gives the tidy
// pieces; each piece's values are merged from its parts per alpha group. Two passes over the
// pixels on oneTBB: count the output samples, then write them. Backend::Cuda runs
// cuda/tidy_cuda.cu instead.
#include "cpu/sample_sweep_pvt.h"
#include "tidy_layout_pvt.h"

#include <fpc/detail/sample_math.h>
#include <fpc/error.h>
#include <fpc/tidy.h>

#if FPC_HAVE_CUDA
#include "cuda/tidy_cuda.h"
#endif

#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <string>
#include <vector>

FPC_NAMESPACE_BEGIN

namespace detail {

TidyLayout make_tidy_layout(const DeepImage& src)
{
    return make_channel_groups(src.channels(), "tidy", "the deep image");
}

} // namespace detail

namespace {

using detail::TidyLayout;

/// One thread's memory, reused from pixel to pixel.
struct TidyScratch {
    cpu::PixelSweep sweep;
    std::vector<std::vector<double>> alpha; ///< per group, per sample of the pixel
    std::vector<double> coefficient;        ///< per part of the piece being merged
    std::vector<double> values;             ///< per piece, per channel (alpha and colour)
    std::vector<uint32_t> id_sample;        ///< per piece: the sample its ids come from
    std::vector<uint8_t> keep;              ///< per piece
};

class PixelTidier {
public:
    PixelTidier(const DeepImage& src, const TidyLayout& layout, const TidyOptions& options)
        : m_src(src), m_layout(layout), m_options(options)
    {
    }

    /// Computes pixel p's tidy pieces into s; returns how many are kept. Values are merged
    /// only when `values` is set or pruning needs them.
    uint32_t run(int64_t p, TidyScratch& s, bool values) const
    {
        load_depths(p, s);
        cpu::sweep_pixel(s.sweep);
        const size_t pieces = s.sweep.pieces.size();
        s.keep.assign(pieces, 1);
        if (!values && !m_options.prune_transparent && !m_options.prune_occluded)
            return uint32_t(pieces);
        merge_pieces(p, s);
        if (m_options.prune_transparent)
            prune_transparent(s);
        if (m_options.prune_occluded)
            prune_occluded(s);
        return uint32_t(std::count(s.keep.begin(), s.keep.end(), uint8_t(1)));
    }

    /// Writes the kept pieces of s (after run(p, s, true)) from output sample `out` on.
    void write(int64_t p, const TidyScratch& s, DeepImage& dst) const
    {
        const uint64_t first = m_src.offsets()[p];
        uint64_t out = dst.offsets()[p];
        const int channels = m_src.channel_count();
        for (size_t k = 0; k < s.sweep.pieces.size(); ++k) {
            if (!s.keep[k])
                continue;
            const cpu::SweepPiece& piece = s.sweep.pieces[k];
            if (m_layout.z >= 0)
                dst.floats(m_layout.z)[out] = float(piece.z);
            if (m_layout.zback >= 0)
                dst.floats(m_layout.zback)[out] = float(piece.zback);
            for (size_t g = 0; g < m_layout.alphas.size(); ++g) {
                const int a = m_layout.alphas[g];
                dst.floats(a)[out] = float(s.values[k * size_t(channels) + size_t(a)]);
                for (int c : m_layout.colours[g])
                    dst.floats(c)[out] = float(s.values[k * size_t(channels) + size_t(c)]);
            }
            for (int id : m_layout.ids)
                dst.uints(id)[out] = m_src.uints(id)[first + s.id_sample[k]];
            for (int mask : m_layout.masks)
                dst.floats(mask)[out] = m_src.floats(mask)[first + s.id_sample[k]];
            ++out;
        }
    }

private:
    void load_depths(int64_t p, TidyScratch& s) const
    {
        const uint64_t first = m_src.offsets()[p];
        const uint32_t n = m_src.samples_in_pixel(p);
        s.sweep.front.resize(n);
        s.sweep.back.resize(n);
        for (uint32_t k = 0; k < n; ++k) {
            const double z = m_layout.z >= 0 ? double(m_src.floats(m_layout.z)[first + k]) : 0.0;
            const double zb =
                m_layout.zback >= 0 ? double(m_src.floats(m_layout.zback)[first + k]) : z;
            s.sweep.front[k] = z;
            s.sweep.back[k] = std::max(z, zb);
        }
    }

    void merge_pieces(int64_t p, TidyScratch& s) const
    {
        const uint64_t first = m_src.offsets()[p];
        const uint32_t n = m_src.samples_in_pixel(p);
        const size_t channels = size_t(m_src.channel_count());
        const std::vector<cpu::SweepPiece>& pieces = s.sweep.pieces;
        const std::vector<cpu::SweepPart>& parts = s.sweep.parts;
        s.values.assign(pieces.size() * channels, 0.0);
        s.alpha.resize(m_layout.alphas.size());
        for (size_t g = 0; g < m_layout.alphas.size(); ++g) {
            const float* alpha = m_src.floats(m_layout.alphas[g]) + first;
            s.alpha[g].assign(alpha, alpha + n);
            for (size_t k = 0; k < pieces.size(); ++k) {
                const cpu::SweepPart* begin = parts.data() + pieces[k].first_part;
                const cpu::SweepPart* end = parts.data() + pieces[k].last_part;
                s.coefficient.resize(size_t(end - begin));
                double* row = s.values.data() + k * channels;
                row[m_layout.alphas[g]] =
                    cpu::merge_parts(begin, end, s.alpha[g].data(), s.coefficient.data());
                for (int c : m_layout.colours[g]) {
                    const float* colour = m_src.floats(c) + first;
                    double sum = 0.0;
                    for (const cpu::SweepPart* part = begin; part != end; ++part)
                        if (s.coefficient[size_t(part - begin)] != 0.0)
                            sum += s.coefficient[size_t(part - begin)] * colour[part->sample];
                    row[c] = sum;
                }
            }
        }
        s.id_sample.resize(pieces.size());
        for (size_t k = 0; k < pieces.size(); ++k) {
            s.id_sample[k] = parts[pieces[k].first_part].sample;
            for (uint32_t j = pieces[k].first_part; j < pieces[k].last_part; ++j) {
                if (is_visible(s, parts[j].sample)) {
                    s.id_sample[k] = parts[j].sample;
                    break;
                }
            }
        }
    }

    bool is_visible(const TidyScratch& s, uint32_t sample) const
    {
        for (const std::vector<double>& alpha : s.alpha)
            if (alpha[sample] > 0.0)
                return true;
        return false;
    }

    void prune_transparent(TidyScratch& s) const
    {
        const size_t channels = size_t(m_src.channel_count());
        for (size_t k = 0; k < s.keep.size(); ++k) {
            const double* row = s.values.data() + k * channels;
            bool zero = true;
            for (size_t g = 0; g < m_layout.alphas.size() && zero; ++g) {
                zero = row[m_layout.alphas[g]] == 0.0;
                for (int c : m_layout.colours[g])
                    zero = zero && row[c] == 0.0;
            }
            if (zero)
                s.keep[k] = 0;
        }
    }

    void prune_occluded(TidyScratch& s) const
    {
        const size_t channels = size_t(m_src.channel_count());
        const size_t groups = m_layout.alphas.size();
        std::vector<double> accumulated(groups, 0.0);
        std::vector<uint8_t> done(groups, 0);
        size_t k = 0;
        for (; k < s.keep.size(); ++k) {
            if (!s.keep[k])
                continue;
            const double* row = s.values.data() + k * channels;
            bool all_done = true;
            for (size_t g = 0; g < groups; ++g) {
                const double a = row[m_layout.alphas[g]];
                double unused = 0.0;
                detail::over(accumulated[g], unused, a, a);
                if (detail::is_opaque(a) || (m_options.occluded_threshold < 1.0f &&
                                             accumulated[g] >= m_options.occluded_threshold))
                    done[g] = 1;
                all_done = all_done && done[g];
            }
            if (all_done)
                break;
        }
        for (++k; k < s.keep.size(); ++k)
            s.keep[k] = 0;
    }

    const DeepImage& m_src;
    const TidyLayout& m_layout;
    const TidyOptions& m_options;
};

} // namespace

DeepImage tidy(const DeepImage& src, const TidyOptions& options, const Exec& exec)
{
    if (!(options.occluded_threshold > 0.0f && options.occluded_threshold <= 1.0f))
        throw Error(ErrorCode::InvalidArgument, "tidy: occluded_threshold " +
                                                    std::to_string(options.occluded_threshold) +
                                                    " is outside (0, 1]");
    const TidyLayout layout = detail::make_tidy_layout(src);
    // Backend::Auto stays on the CPU: the GPU tidy has not been measured against it yet.
    if (exec.backend == Backend::Cuda) {
        resolve_backend(Backend::Cuda); // Error(NoDevice) without a usable device
#if FPC_HAVE_CUDA
        return cuda::tidy(src, layout, options);
#endif
    }
    const PixelTidier tidier(src, layout, options);
    DeepImage dst(src.data_window(), src.display_window(), src.channels());
    const int threads = exec.threads > 0 ? exec.threads : tbb::task_arena::automatic;
    tbb::task_arena arena(threads);
    arena.execute([&] {
        tbb::enumerable_thread_specific<TidyScratch> scratch;
        std::vector<uint32_t> counts(size_t(src.pixel_count()));
        tbb::parallel_for(int64_t(0), src.pixel_count(), [&](int64_t p) {
            counts[size_t(p)] = tidier.run(p, scratch.local(), false);
        });
        dst.set_sample_counts(counts.data());
        tbb::parallel_for(int64_t(0), src.pixel_count(), [&](int64_t p) {
            TidyScratch& s = scratch.local();
            tidier.run(p, s, true);
            tidier.write(p, s, dst);
        });
    });
    dst.set_state(DeepState::Tidy);
    return dst;
}

FPC_NAMESPACE_END
