// OpenDCX's surface flags on subpixels: additive runs merged, matte samples held out.
//
// Per subpixel, in depth order (Z, then the back depth):
// - A run of adjacent additive point samples with the same matte bit becomes one sample at the
//   run's first: per alpha group, alpha S = the sum of the run's alphas and every colour the
//   sum of its colours, both scaled by 1 / S when S > 1 (alpha never exceeds 1). So the run's
//   samples add, as OpenDCX composites them all under one visibility, instead of each being
//   laid over the next. Other channels (Z, ids) are the first sample's.
// - Matte samples cut out what is behind them and add neither colour nor alpha (OpenDCX's
//   cutout alpha): the subpixels are held out by their own matte samples (deep_holdout), which
//   is exact for any mix of points and volumes under SPEC.md's rules.
#include "deep_flags_pvt.h"

#include <fpc/holdout.h>

#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <numeric>
#include <vector>

FPC_NAMESPACE_BEGIN
namespace detail {
namespace {

/// One output sample: the run [begin, end) of a pixel's samples in depth order (one sample, or
/// an additive run of several).
struct Run {
    uint32_t begin, end;
    bool matte;
};

class FlagPlanner {
public:
    FlagPlanner(const DeepImage& image, int flags) : m_image(image), m_flags(flags)
    {
        for (int c = 0; c < image.channel_count(); ++c) {
            const ChannelRole role = image.channels()[size_t(c)].role;
            if (role == ChannelRole::Z)
                m_z = c;
            else if (role == ChannelRole::ZBack)
                m_zback = c;
        }
    }

    uint32_t flags(uint64_t i) const { return deep_flags_of(m_image.floats(m_flags)[i]); }

    /// The pixel's samples in depth order (stable) into `order`, its output samples into `runs`.
    void plan(int64_t p, std::vector<uint64_t>& order, std::vector<Run>& runs) const
    {
        const uint64_t s = m_image.offsets()[p], e = m_image.offsets()[p + 1];
        order.resize(size_t(e - s));
        std::iota(order.begin(), order.end(), s);
        std::stable_sort(order.begin(), order.end(), [&](uint64_t a, uint64_t b) {
            return z(a) < z(b) || (z(a) == z(b) && back(a) < back(b));
        });
        runs.clear();
        for (uint32_t k = 0; k < uint32_t(order.size());) {
            const uint32_t f = flags(order[k]);
            const bool matte = (f & k_matte_flag) != 0;
            uint32_t end = k + 1;
            if ((f & k_additive_flag) && is_point(order[k]))
                while (end < order.size() && is_point(order[end]) &&
                       (flags(order[end]) & (k_additive_flag | k_matte_flag)) ==
                           (f & (k_additive_flag | k_matte_flag)))
                    ++end;
            runs.push_back({k, end, matte});
            k = end;
        }
    }

private:
    float z(uint64_t i) const { return m_z >= 0 ? m_image.floats(m_z)[i] : 0.0f; }
    float back(uint64_t i) const
    {
        return m_zback >= 0 ? std::max(z(i), m_image.floats(m_zback)[i]) : z(i);
    }
    bool is_point(uint64_t i) const { return back(i) <= z(i); }

    const DeepImage& m_image;
    int m_flags;
    int m_z = -1, m_zback = -1;
};

/// Writes the run's sample at output index o: channel `from[c]` of the input feeds output c.
void write_run(const DeepImage& in, const std::vector<int>& from,
               const std::vector<uint64_t>& order, const Run& run, DeepImage& out, uint64_t o)
{
    const uint64_t first = order[run.begin];
    // Per input alpha channel, the factor that keeps the run's alpha at most 1.
    std::vector<double> scale(size_t(in.channel_count()), 1.0);
    for (int a = 0; a < in.channel_count(); ++a) {
        if (in.channels()[size_t(a)].role != ChannelRole::Alpha)
            continue;
        double sum = 0.0;
        for (uint32_t k = run.begin; k < run.end; ++k)
            sum += double(in.floats(a)[order[k]]);
        scale[size_t(a)] = sum > 1.0 ? 1.0 / sum : 1.0;
    }
    for (size_t c = 0; c < from.size(); ++c) {
        const Channel& ch = in.channels()[size_t(from[c])];
        if (ch.type == PixelType::Uint) {
            out.uints(int(c))[o] = in.uints(from[c])[first];
            continue;
        }
        const bool summed =
            ch.role == ChannelRole::Alpha || (ch.role == ChannelRole::Color && ch.alpha >= 0);
        if (!summed || run.end - run.begin == 1) {
            out.floats(int(c))[o] = in.floats(from[c])[first];
            continue;
        }
        double sum = 0.0;
        for (uint32_t k = run.begin; k < run.end; ++k)
            sum += double(in.floats(from[c])[order[k]]);
        out.floats(int(c))[o] = float(sum * scale[size_t(ch.alpha)]);
    }
}

} // namespace

uint32_t deep_flags_of(float value)
{
    return value >= 0.0f && value < 16777216.0f ? uint32_t(value) : 0u;
}

bool has_surface_flags(const DeepImage& image, int flags)
{
    const float* values = image.floats(flags);
    for (uint64_t i = 0; i < image.sample_count(); ++i)
        if (deep_flags_of(values[i]) & (k_matte_flag | k_additive_flag))
            return true;
    return false;
}

DeepImage apply_surface_flags(const DeepImage& image, int flags, const Exec& exec)
{
    std::vector<ChannelSpec> specs;
    std::vector<int> from;
    for (int c = 0; c < image.channel_count(); ++c)
        if (c != flags) {
            specs.push_back({image.channels()[size_t(c)].name, image.channels()[size_t(c)].type});
            from.push_back(c);
        }
    const std::vector<Channel> channels = make_channel_table(specs);
    DeepImage main(image.data_window(), image.display_window(), channels);
    DeepImage mattes(image.data_window(), image.display_window(), channels);
    const FlagPlanner planner(image, flags);
    const int64_t pixels = image.pixel_count();
    tbb::task_arena arena(exec.threads > 0 ? exec.threads : tbb::task_arena::automatic);
    arena.execute([&] {
        const size_t count = static_cast<size_t>(pixels);
        std::vector<uint32_t> main_counts(count), matte_counts(count);
        tbb::parallel_for(int64_t(0), pixels, [&](int64_t p) {
            std::vector<uint64_t> order;
            std::vector<Run> runs;
            planner.plan(p, order, runs);
            for (const Run& r : runs)
                ++(r.matte ? matte_counts : main_counts)[size_t(p)];
        });
        main.set_sample_counts(main_counts.data());
        mattes.set_sample_counts(matte_counts.data());
        tbb::parallel_for(int64_t(0), pixels, [&](int64_t p) {
            std::vector<uint64_t> order;
            std::vector<Run> runs;
            planner.plan(p, order, runs);
            uint64_t to_main = main.offsets()[p], to_matte = mattes.offsets()[p];
            for (const Run& r : runs)
                write_run(image, from, order, r, r.matte ? mattes : main,
                          r.matte ? to_matte++ : to_main++);
        });
    });
    if (mattes.sample_count() == 0)
        return main;
    return deep_holdout(main, mattes, exec);
}

} // namespace detail
FPC_NAMESPACE_END
