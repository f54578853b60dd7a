// deep_holdout(): per pixel, the main and holdout samples go through one sweep
// (cpu/sample_sweep_pvt.h); each piece's merge gives the main image's share of alpha and
// colour, which the front-to-back pass turns into held-out samples (holdout.h). Two passes over
// the pixels on oneTBB: count, then write. Backend::Cuda runs cuda/holdout_cuda.cu instead.
#include "cpu/sample_sweep_pvt.h"
#include "holdout_layout_pvt.h"

#include <fpc/detail/sample_math.h>
#include <fpc/error.h>
#include <fpc/holdout.h>

#if FPC_HAVE_CUDA
#include "cuda/holdout_cuda.h"
#endif

#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <atomic>
#include <string>
#include <vector>

FPC_NAMESPACE_BEGIN

namespace detail {

PixelRef pixel_at(const DeepImage& image, int x, int y)
{
    if (!image.data_window().contains(x, y))
        return {};
    const int64_t p = image.pixel_index(x, y);
    return {image.offsets()[p], image.samples_in_pixel(p)};
}

HoldoutLayout make_holdout_layout(const DeepImage& image, const DeepImage& holdout)
{
    if (!std::any_of(holdout.channels().begin(), holdout.channels().end(),
                     [](const Channel& c) { return c.role == ChannelRole::Alpha; }))
        throw Error(ErrorCode::MissingChannel,
                    "deep_holdout: the holdout image has no alpha channel");
    HoldoutLayout layout;
    static_cast<ChannelGroups&>(layout) =
        make_channel_groups(image.channels(), "deep_holdout", "the main image");
    for (int alpha : layout.alphas) {
        const std::string& name = image.channels()[size_t(alpha)].name;
        const int stand_in = find_alpha_stand_in(holdout.channels(), name);
        if (stand_in < 0)
            throw Error(ErrorCode::MissingChannel,
                        "deep_holdout: the holdout image has no alpha for \"" + name + "\"");
        layout.holdout_alphas.push_back(stand_in);
    }
    layout.holdout_z = holdout.find_channel("Z");
    layout.holdout_zback = holdout.find_channel("ZBack");
    if (layout.holdout_z >= 0 &&
        holdout.channels()[size_t(layout.holdout_z)].role != ChannelRole::Z)
        layout.holdout_z = -1;
    if (layout.holdout_zback >= 0 &&
        holdout.channels()[size_t(layout.holdout_zback)].role != ChannelRole::ZBack)
        layout.holdout_zback = -1;
    return layout;
}

bool holds_out(const DeepImage& holdout, const HoldoutLayout& layout, int x, int y)
{
    const PixelRef h = pixel_at(holdout, x, y);
    for (int a : layout.holdout_alphas)
        for (uint32_t k = 0; k < h.count; ++k)
            if (holdout.floats(a)[h.first + k] > 0.0f)
                return true;
    return false;
}

void copy_pixel(const DeepImage& src, int64_t p, DeepImage& dst)
{
    const uint64_t from = src.offsets()[p];
    const uint64_t to = dst.offsets()[p];
    const uint32_t n = src.samples_in_pixel(p);
    for (int c = 0; c < src.channel_count(); ++c) {
        if (src.channels()[size_t(c)].type == PixelType::Uint)
            std::copy_n(src.uints(c) + from, n, dst.uints(c) + to);
        else
            std::copy_n(src.floats(c) + from, n, dst.floats(c) + to);
    }
}

} // namespace detail

namespace {

using detail::HoldoutLayout;
using detail::pixel_at;
using detail::PixelRef;

struct HoldoutScratch {
    cpu::PixelSweep sweep;
    std::vector<double> alpha;       ///< one group's alpha of every sample (main, then holdout)
    std::vector<double> coefficient; ///< per part
    std::vector<uint32_t> kept;      ///< pieces holding main material
    std::vector<double> values;      ///< per kept piece, per channel
};

class PixelHoldout {
public:
    PixelHoldout(const DeepImage& image, const DeepImage& holdout, const HoldoutLayout& layout)
        : m_image(image), m_holdout(holdout), m_layout(layout)
    {
    }

    /// Sweeps the pixel; returns the number of output samples (pieces with main material).
    uint32_t sweep(int x, int y, HoldoutScratch& s) const
    {
        const PixelRef m = pixel_at(m_image, x, y);
        const PixelRef h = pixel_at(m_holdout, x, y);
        s.sweep.front.resize(m.count + h.count);
        s.sweep.back.resize(m.count + h.count);
        load(m_image, m_layout.z, m_layout.zback, m, s, 0);
        load(m_holdout, m_layout.holdout_z, m_layout.holdout_zback, h, s, m.count);
        cpu::sweep_pixel(s.sweep);
        s.kept.clear();
        for (uint32_t j = 0; j < s.sweep.pieces.size(); ++j)
            for (uint32_t q = s.sweep.pieces[j].first_part; q < s.sweep.pieces[j].last_part; ++q)
                if (s.sweep.parts[q].sample < m.count) {
                    s.kept.push_back(j);
                    break;
                }
        return uint32_t(s.kept.size());
    }

    /// After sweep(x, y, s): writes the held-out samples from dst's offset of the pixel on.
    void write(int x, int y, HoldoutScratch& s, DeepImage& dst) const
    {
        const PixelRef m = pixel_at(m_image, x, y);
        const PixelRef h = pixel_at(m_holdout, x, y);
        const size_t channels = size_t(m_image.channel_count());
        s.values.assign(s.kept.size() * channels, 0.0);
        for (size_t g = 0; g < m_layout.alphas.size(); ++g)
            hold_out_group(g, m, h, s);
        uint64_t out = dst.offsets()[dst.pixel_index(x, y)];
        for (size_t k = 0; k < s.kept.size(); ++k, ++out) {
            const cpu::SweepPiece& piece = s.sweep.pieces[s.kept[k]];
            if (m_layout.z >= 0)
                dst.floats(m_layout.z)[out] = float(piece.z);
            if (m_layout.zback >= 0)
                dst.floats(m_layout.zback)[out] = float(piece.zback);
            for (size_t g = 0; g < m_layout.alphas.size(); ++g) {
                const int a = m_layout.alphas[g];
                dst.floats(a)[out] = float(s.values[k * channels + size_t(a)]);
                for (int c : m_layout.colours[g])
                    dst.floats(c)[out] = float(s.values[k * channels + size_t(c)]);
            }
            const uint64_t id_sample = m.first + id_part(piece, m, s);
            for (int id : m_layout.ids)
                dst.uints(id)[out] = m_image.uints(id)[id_sample];
            for (int mask : m_layout.masks)
                dst.floats(mask)[out] = m_image.floats(mask)[id_sample];
        }
    }

private:
    static void load(const DeepImage& image, int z, int zback, PixelRef px, HoldoutScratch& s,
                     uint32_t offset)
    {
        for (uint32_t k = 0; k < px.count; ++k) {
            const double front = z >= 0 ? double(image.floats(z)[px.first + k]) : 0.0;
            const double back = zback >= 0 ? double(image.floats(zback)[px.first + k]) : front;
            s.sweep.front[offset + k] = front;
            s.sweep.back[offset + k] = std::max(front, back);
        }
    }

    /// One alpha group, front to back over every piece (holdout-only pieces included).
    void hold_out_group(size_t g, PixelRef m, PixelRef h, HoldoutScratch& s) const
    {
        const size_t channels = size_t(m_image.channel_count());
        const float* main_alpha = m_image.floats(m_layout.alphas[g]) + m.first;
        const float* holdout_alpha = m_holdout.floats(m_layout.holdout_alphas[g]) + h.first;
        s.alpha.resize(m.count + h.count);
        for (uint32_t k = 0; k < m.count; ++k)
            s.alpha[k] = main_alpha[k];
        for (uint32_t k = 0; k < h.count; ++k)
            s.alpha[m.count + k] = holdout_alpha[k];
        double t = 1.0; // transmittance of every piece in front, holdout included
        double p = 1.0; // transmittance of the held-out pieces in front
        size_t k = 0;   // index among kept pieces
        for (uint32_t j = 0; j < s.sweep.pieces.size(); ++j) {
            const cpu::SweepPiece& piece = s.sweep.pieces[j];
            const cpu::SweepPart* begin = s.sweep.parts.data() + piece.first_part;
            const cpu::SweepPart* end = s.sweep.parts.data() + piece.last_part;
            s.coefficient.resize(size_t(end - begin));
            const double merged =
                cpu::merge_parts(begin, end, s.alpha.data(), s.coefficient.data());
            if (k < s.kept.size() && s.kept[k] == j) {
                double* row = s.values.data() + k * channels;
                double share = 0.0; // the main image's alpha as a colour of the merge
                for (const cpu::SweepPart* q = begin; q != end; ++q)
                    if (q->sample < m.count)
                        share += s.coefficient[size_t(q - begin)] * s.alpha[q->sample];
                const double scale = p > 0.0 ? t / p : 0.0;
                row[m_layout.alphas[g]] = std::min(1.0, scale * share);
                for (int c : m_layout.colours[g]) {
                    const float* colour = m_image.floats(c) + m.first;
                    double sum = 0.0;
                    for (const cpu::SweepPart* q = begin; q != end; ++q)
                        if (q->sample < m.count)
                            sum += s.coefficient[size_t(q - begin)] * double(colour[q->sample]);
                    row[c] = scale * sum;
                }
                p = std::max(0.0, p - t * share);
                ++k;
            }
            t = detail::is_opaque(merged) ? 0.0 : t * (1.0 - merged);
        }
    }

    /// The main sample giving a piece's ids: its first main part with non-zero alpha in any
    /// group, else its first main part.
    uint32_t id_part(const cpu::SweepPiece& piece, PixelRef m, const HoldoutScratch& s) const
    {
        uint32_t first_main = UINT32_MAX;
        for (uint32_t q = piece.first_part; q < piece.last_part; ++q) {
            const uint32_t sample = s.sweep.parts[q].sample;
            if (sample >= m.count)
                continue;
            if (first_main == UINT32_MAX)
                first_main = sample;
            for (int a : m_layout.alphas)
                if (m_image.floats(a)[m.first + sample] > 0.0f)
                    return sample;
        }
        return first_main;
    }

    const DeepImage& m_image;
    const DeepImage& m_holdout;
    const HoldoutLayout& m_layout;
};

} // namespace

DeepImage deep_holdout(const DeepImage& image, const DeepImage& holdout, const Exec& exec)
{
    const HoldoutLayout layout = detail::make_holdout_layout(image, holdout);
    // Backend::Auto stays on the CPU: the GPU holdout has not been measured against it yet.
    if (exec.backend == Backend::Cuda) {
        resolve_backend(Backend::Cuda); // Error(NoDevice) without a usable device
#if FPC_HAVE_CUDA
        return cuda::deep_holdout(image, holdout, layout);
#endif
    }
    const PixelHoldout pixels(image, holdout, layout);
    DeepImage dst(image.data_window(), image.display_window(), image.channels());
    const Box2i& w = image.data_window();
    std::vector<uint8_t> held(size_t(image.pixel_count()));
    std::atomic<bool> untidy_copy{false};
    const int threads = exec.threads > 0 ? exec.threads : tbb::task_arena::automatic;
    tbb::task_arena arena(threads);
    arena.execute([&] {
        tbb::enumerable_thread_specific<HoldoutScratch> scratch;
        std::vector<uint32_t> counts(size_t(image.pixel_count()));
        tbb::parallel_for(int64_t(0), image.pixel_count(), [&](int64_t p) {
            const int x = w.xmin + int(p % w.width()), y = w.ymin + int(p / w.width());
            held[size_t(p)] = detail::holds_out(holdout, layout, x, y) ? 1 : 0;
            counts[size_t(p)] =
                held[size_t(p)] ? pixels.sweep(x, y, scratch.local()) : image.samples_in_pixel(p);
            if (!held[size_t(p)] && counts[size_t(p)] > 1)
                untidy_copy = true;
        });
        dst.set_sample_counts(counts.data());
        tbb::parallel_for(int64_t(0), image.pixel_count(), [&](int64_t p) {
            const int x = w.xmin + int(p % w.width()), y = w.ymin + int(p / w.width());
            if (!held[size_t(p)]) {
                detail::copy_pixel(image, p, dst);
                return;
            }
            HoldoutScratch& s = scratch.local();
            pixels.sweep(x, y, s);
            pixels.write(x, y, s, dst);
        });
    });
    dst.set_state(untidy_copy && image.state() != DeepState::Tidy ? image.state()
                                                                  : DeepState::Tidy);
    return dst;
}

FPC_NAMESPACE_END
