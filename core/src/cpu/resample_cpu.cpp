// fpc::resample on oneTBB: separable kernels in two passes (rows into an image of the output's
// width, then columns), others as one 2D gather per output pixel (resample.h's rules); on the
// GPU when the backend resolves to CUDA (cuda/resample_cuda.h).
#include "resample_plan_pvt.h"

#include <fpc/error.h>
#include <fpc/resample.h>

#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#if FPC_HAVE_CUDA
#include "cuda/resample_cuda.h"
#endif

#include <algorithm>
#include <cmath>
#include <limits>
#include <type_traits>

FPC_NAMESPACE_BEGIN
namespace {

constexpr float k_inf = std::numeric_limits<float>::infinity();

/// The planes of an image, in ResampleChannels order: read-only (Float = const float) or writable.
/// lo/hi, when set, hold the range of the input values behind each linear value (a first
/// pass's output); otherwise the value itself is its range.
template <class Float, class Uint> struct Planes {
    std::vector<Float*> linear, lo, hi;
    Float* z = nullptr;
    Float* zback = nullptr;
    std::vector<Uint*> ids;
};
using InPlanes = Planes<const float, const uint32_t>;
using OutPlanes = Planes<float, uint32_t>;

/// Image is FlatImage (writable planes) or const FlatImage (read-only ones).
template <class Image>
auto planes_of(Image& image, const detail::ResampleChannels& k, Image* lo, Image* hi)
{
    Planes<std::remove_pointer_t<decltype(image.floats(0))>,
           std::remove_pointer_t<decltype(image.uints(0))>>
        p;
    for (int c : k.linear) {
        p.linear.push_back(image.floats(c));
        if (lo && hi) {
            p.lo.push_back(lo->floats(c));
            p.hi.push_back(hi->floats(c));
        }
    }
    p.z = k.z >= 0 ? image.floats(k.z) : nullptr;
    p.zback = k.zback >= 0 ? image.floats(k.zback) : nullptr;
    for (int c : k.ids)
        p.ids.push_back(image.uints(c));
    return p;
}

InPlanes in_planes(const FlatImage& image, const detail::ResampleChannels& k, const FlatImage* lo,
                   const FlatImage* hi)
{
    return planes_of<const FlatImage>(image, k, lo, hi);
}

OutPlanes out_planes(FlatImage& image, const detail::ResampleChannels& k, FlatImage* lo,
                     FlatImage* hi)
{
    return planes_of<FlatImage>(image, k, lo, hi);
}

/// Accumulates one output pixel from weighted taps; a tap index < 0 reads an empty pixel
/// (colour and alpha 0, no Z, id 0).
class TapGather {
public:
    TapGather(const InPlanes& in, bool clamp) : m_in(in), m_clamp(clamp)
    {
        m_sum.resize(in.linear.size());
        m_lo.resize(in.linear.size());
        m_hi.resize(in.linear.size());
    }

    void begin()
    {
        std::fill(m_sum.begin(), m_sum.end(), 0.0);
        std::fill(m_lo.begin(), m_lo.end(), k_inf);
        std::fill(m_hi.begin(), m_hi.end(), -k_inf);
        m_z = k_inf;
        m_zback = -k_inf;
        m_heaviest = 0.0f;
        m_id_from = -1;
    }

    void tap(float w, int64_t i)
    {
        if (w == 0.0f)
            return;
        for (size_t c = 0; c < m_sum.size(); ++c) {
            const float v = i >= 0 ? m_in.linear[c][i] : 0.0f;
            m_sum[c] += double(w) * double(v);
            if (m_clamp) {
                m_lo[c] = std::min(m_lo[c], i >= 0 && !m_in.lo.empty() ? m_in.lo[c][i] : v);
                m_hi[c] = std::max(m_hi[c], i >= 0 && !m_in.hi.empty() ? m_in.hi[c][i] : v);
            }
        }
        if (m_in.z) {
            // The front tap gives Z and the ids; ties keep the first.
            const float z = i >= 0 ? m_in.z[i] : k_inf;
            if (z < m_z) {
                m_z = z;
                m_id_from = i;
            }
        } else if (std::fabs(w) > m_heaviest) {
            m_heaviest = std::fabs(w);
            m_id_from = i;
        }
        // +inf is the flatten's mark of a pixel without depth: it never wins the back.
        if (m_in.zback && i >= 0 && m_in.zback[i] < k_inf)
            m_zback = std::max(m_zback, m_in.zback[i]);
    }

    /// Writes the pixel: sums times `scale` (clamped to the taps' range when `clamp_sums`);
    /// the range itself where `out` has lo/hi planes.
    void end(const OutPlanes& out, int64_t d, double scale, bool clamp_sums) const
    {
        for (size_t c = 0; c < m_sum.size(); ++c) {
            float v = float(m_sum[c] * scale);
            const bool any = m_lo[c] <= m_hi[c];
            if (clamp_sums && any)
                v = std::clamp(v, m_lo[c], m_hi[c]);
            out.linear[c][d] = v;
            if (!out.lo.empty()) {
                out.lo[c][d] = any ? m_lo[c] : 0.0f;
                out.hi[c][d] = any ? m_hi[c] : 0.0f;
            }
        }
        if (out.z)
            out.z[d] = m_z;
        if (out.zback)
            out.zback[d] = m_zback > -k_inf ? m_zback : k_inf;
        for (size_t k = 0; k < out.ids.size(); ++k)
            out.ids[k][d] = m_id_from >= 0 ? m_in.ids[k][m_id_from] : 0u;
    }

private:
    const InPlanes& m_in;
    bool m_clamp;
    std::vector<double> m_sum;
    std::vector<float> m_lo, m_hi;
    float m_z = k_inf;
    float m_zback = -k_inf;
    float m_heaviest = 0.0f;
    int64_t m_id_from = -1;
};

void resample_separable(const FlatImage& src, FlatImage& dst, const detail::ResamplePlan& plan,
                        const detail::ResampleChannels& kinds, bool clamp)
{
    const auto [first_row, last_row] = detail::rows_read(plan.y);
    const Box2i& out = plan.data_window;
    // Pass 1: every input row that is read, filtered along x to the output's columns.
    Box2i mid_window{out.xmin, src.data_window().ymin + first_row, out.xmax,
                     src.data_window().ymin + last_row};
    if (first_row > last_row)
        mid_window = Box2i{};
    FlatImage mid(mid_window, mid_window, src.channels());
    FlatImage mid_lo, mid_hi;
    if (clamp) {
        mid_lo = FlatImage(mid_window, mid_window, src.channels());
        mid_hi = FlatImage(mid_window, mid_window, src.channels());
    }
    const int src_width = src.data_window().width();
    const int taps_x = plan.x.taps();
    {
        const InPlanes in = in_planes(src, kinds, nullptr, nullptr);
        const OutPlanes to =
            out_planes(mid, kinds, clamp ? &mid_lo : nullptr, clamp ? &mid_hi : nullptr);
        tbb::parallel_for(0, mid_window.height(), [&](int r) {
            TapGather gather(in, clamp);
            const int64_t row = int64_t(first_row + r) * src_width;
            for (int o = 0; o < out.width(); ++o) {
                gather.begin();
                const size_t k0 = size_t(o) * size_t(taps_x);
                for (int t = 0; t < taps_x; ++t) {
                    const int s = plan.x.source[k0 + size_t(t)];
                    gather.tap(plan.x.weight[k0 + size_t(t)], s >= 0 ? row + s : -1);
                }
                gather.end(to, int64_t(r) * out.width() + o, 1.0, false);
            }
        });
    }
    // Pass 2: the output's rows from pass 1's, along y.
    const InPlanes in = in_planes(mid, kinds, clamp ? &mid_lo : nullptr, clamp ? &mid_hi : nullptr);
    const OutPlanes to = out_planes(dst, kinds, nullptr, nullptr);
    const int taps_y = plan.y.taps();
    tbb::parallel_for(0, out.height(), [&](int oy) {
        TapGather gather(in, clamp);
        const size_t k0 = size_t(oy) * size_t(taps_y);
        for (int x = 0; x < out.width(); ++x) {
            gather.begin();
            for (int t = 0; t < taps_y; ++t) {
                const int s = plan.y.source[k0 + size_t(t)];
                const int64_t i = s >= 0 ? int64_t(s - first_row) * out.width() + x : -1;
                gather.tap(plan.y.weight[k0 + size_t(t)], i);
            }
            gather.end(to, int64_t(oy) * out.width() + x, 1.0, clamp);
        }
    });
}

void resample_2d(const FlatImage& src, FlatImage& dst, const detail::ResamplePlan& plan,
                 const detail::ResampleChannels& kinds, bool clamp)
{
    const InPlanes in = in_planes(src, kinds, nullptr, nullptr);
    const OutPlanes to = out_planes(dst, kinds, nullptr, nullptr);
    const Box2i& out = plan.data_window;
    const int src_width = src.data_window().width();
    const int taps_x = plan.x.taps(), taps_y = plan.y.taps();
    tbb::parallel_for(0, out.height(), [&](int oy) {
        TapGather gather(in, clamp);
        for (int ox = 0; ox < out.width(); ++ox) {
            gather.begin();
            double total = 0.0;
            for (int j = 0; j < taps_y; ++j) {
                const int sy = plan.y.source[size_t(oy) * size_t(taps_y) + size_t(j)];
                const float y = plan.y.offset(oy, j);
                for (int i = 0; i < taps_x; ++i) {
                    const int sx = plan.x.source[size_t(ox) * size_t(taps_x) + size_t(i)];
                    const float w = plan.filter.evaluate(plan.x.offset(ox, i), y);
                    total += double(w);
                    gather.tap(w, sx >= 0 && sy >= 0 ? int64_t(sy) * src_width + sx : -1);
                }
            }
            gather.end(to, int64_t(oy) * out.width() + ox, total != 0.0 ? 1.0 / total : 0.0, clamp);
        }
    });
}

} // namespace

FlatImage resample(const FlatImage& src, const ResampleOptions& options, const Exec& exec)
{
    const detail::ResamplePlan plan =
        detail::make_resample_plan(src.data_window(), src.display_window(), options);
#if FPC_HAVE_CUDA
    if (resolve_backend(exec.backend) == Backend::Cuda)
        return cuda::resample(src, plan, options.clamp);
#else
    resolve_backend(exec.backend); // throws for Backend::Cuda: this build has no CUDA backend
#endif
    FlatImage dst(plan.data_window, plan.display_window, src.channels());
    if (dst.pixel_count() == 0)
        return dst;
    const detail::ResampleChannels kinds = detail::resample_channels(src.channels());
    tbb::task_arena arena(exec.threads > 0 ? exec.threads : tbb::task_arena::automatic);
    arena.execute([&] {
        if (plan.filter.separable())
            resample_separable(src, dst, plan, kinds, options.clamp);
        else
            resample_2d(src, dst, plan, kinds, options.clamp);
    });
    return dst;
}

FPC_NAMESPACE_END
