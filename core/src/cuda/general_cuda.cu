// The general path (volumes, coincident samples): per-sample weights from the continuous
// formulation (docs/ARCHITECTURE.md, "General pixels"), with device-wide segmented scans.
//
// For every general sample j two boundary records are made: (segment, Z) and (segment, ZBack)
// (a point's second record sits at its Z and adds nothing). Records are sorted by (segment,
// depth); equal keys form a group: one distinct depth p_g of the pixel. At each group the point
// samples at p_g form a point event, then the interval [p_g, p_{g+1}) crossed by the active
// volumes forms an interval event. Segmented scans over the records give the active density
// (sum of u/L of the non-opaque volumes) and the point sums of every group, the transmittance in
// front of every event, and prefix sums of each interval's emission integral, from which every
// sample's weight W_j follows in O(1). Colours are then sum_j W_j c_j per pixel. The filtered
// z mode's depth is a sum over events, T * alpha * midpoint, reduced per pixel.
#include "cuda/cuda_check_pvt.cuh"
#include "cuda/general_pvt.cuh"
#include "cuda/workspace_pvt.cuh"

#include <fpc/detail/sample_math.h>

#include <cub/device/device_radix_sort.cuh>
#include <cub/device/device_reduce.cuh>
#include <cub/device/device_scan.cuh>

FPC_NAMESPACE_BEGIN
namespace cuda {
namespace detail {
namespace {

using fpc::detail::alpha_of_depth;
using fpc::detail::emission_weight;
using fpc::detail::escape_ratio;
using fpc::detail::is_opaque;
using fpc::detail::merge_weight;
using fpc::detail::optical_depth;

// ---- scan value types ----------------------------------------------------------------------

/// Volumes entering (+) and leaving (-) at a record: density of the non-opaque ones, their
/// count, and the count of opaque ones.
struct VolAgg {
    double s;
    int n;
    int nop;
};
struct VolSum {
    __device__ __forceinline__ VolAgg operator()(const VolAgg& a, const VolAgg& b) const
    {
        return VolAgg{a.s + b.s, a.n + b.n, a.nop + b.nop};
    }
};

/// Point samples of a group: optical depth sum of the non-opaque ones, count, opaque count, and
/// the alpha sum (the alpha itself when the group holds one point).
struct PtAgg {
    double u;
    int n;
    int nop;
    float a;
};
struct PtSum {
    __device__ __forceinline__ PtAgg operator()(const PtAgg& a, const PtAgg& b) const
    {
        return PtAgg{a.u + b.u, a.n + b.n, a.nop + b.nop, a.a + b.a};
    }
};

struct Mul {
    __device__ __forceinline__ double operator()(double a, double b) const { return a * b; }
};

/// Emission integral of non-opaque intervals (g) and transmittance share of opaque ones (h).
struct GH {
    double g;
    double h;
};
struct GHSum {
    __device__ __forceinline__ GH operator()(const GH& a, const GH& b) const
    {
        return GH{a.g + b.g, a.h + b.h};
    }
};

struct Colours {
    double c[kPassColours];
};
struct ColourSum {
    __device__ __forceinline__ Colours operator()(const Colours& a, const Colours& b) const
    {
        Colours r;
#pragma unroll
        for (int k = 0; k < kPassColours; ++k)
            r.c[k] = a.c[k] + b.c[k];
        return r;
    }
};

/// Point-group modes: merged coefficient for opaque points only, a single point, merged points.
enum : int { kModeOpaque = 0, kModeSingle = 1, kModeMerged = 2 };

// ---- buffers -------------------------------------------------------------------------------

struct Buffers {
    uint64_t* selv = nullptr; // per pixel: (samples << 32) | 1 for general pixels
    uint64_t* selx = nullptr; // its exclusive prefix sum
    uint32_t* gpix = nullptr; // general pixel k -> band pixel
    uint32_t* goff = nullptr; // general pixel k -> first compact sample (pixels + 1)
    uint32_t* gidx = nullptr; // compact sample j -> stored index in the band
    uint32_t* gseg = nullptr; // compact sample j -> general pixel k
    uint64_t* rkey_in = nullptr;
    uint64_t* rkey = nullptr; // records sorted: (segment << 32) | depth key
    uint32_t* rval_in = nullptr;
    uint32_t* rval = nullptr; // (sample << 1) | is_back
    uint32_t* rseg = nullptr;
    uint32_t* rhead = nullptr;
    uint32_t* rgid = nullptr; // 1-based group number of each record
    uint32_t* rs = nullptr;   // sample -> position of its front record
    uint32_t* re = nullptr;   // sample -> position of its back record
    VolAgg* vd_in = nullptr;
    VolAgg* vd = nullptr;
    PtAgg* pa_in = nullptr;
    PtAgg* pa = nullptr;
    double* f = nullptr;
    double* tp = nullptr;
    GH* gh_in = nullptr;
    GH* gh = nullptr;
    double* grp_tp = nullptr;
    double* grp_coef = nullptr;
    int* grp_mode = nullptr;
    double* w = nullptr;
    Colours* prod = nullptr;
    Colours* agg = nullptr;
    uint32_t* uniq = nullptr;
    uint32_t* nruns = nullptr;
    double* mid = nullptr;     // filtered depth: per record, its group's T * alpha * midpoint
    double* mid_sum = nullptr; // per general pixel
    void* temp = nullptr;
    size_t temp_bytes = 0;
    int end_bit = 64;
};

size_t max_size(size_t a, size_t b)
{
    return a > b ? a : b;
}

Buffers general_layout(const GeneralPlan& plan, void* base, size_t* total)
{
    Layout layout(base);
    Buffers b;
    const uint64_t ng = plan.pixels, ns = plan.samples, nr = 2 * ns;
    b.selv = layout.take<uint64_t>(plan.npix);
    b.selx = layout.take<uint64_t>(plan.npix);
    b.gpix = layout.take<uint32_t>(ng);
    b.goff = layout.take<uint32_t>(ng + 1);
    b.gidx = layout.take<uint32_t>(ns);
    b.gseg = layout.take<uint32_t>(ns);
    b.rkey_in = layout.take<uint64_t>(nr);
    b.rkey = layout.take<uint64_t>(nr);
    b.rval_in = layout.take<uint32_t>(nr);
    b.rval = layout.take<uint32_t>(nr);
    b.rseg = layout.take<uint32_t>(nr);
    b.rhead = layout.take<uint32_t>(nr);
    b.rgid = layout.take<uint32_t>(nr);
    b.rs = layout.take<uint32_t>(ns);
    b.re = layout.take<uint32_t>(ns);
    b.vd_in = layout.take<VolAgg>(nr);
    b.vd = layout.take<VolAgg>(nr);
    b.pa_in = layout.take<PtAgg>(nr);
    b.pa = layout.take<PtAgg>(nr);
    b.f = layout.take<double>(nr);
    b.tp = layout.take<double>(nr);
    b.gh_in = layout.take<GH>(nr);
    b.gh = layout.take<GH>(nr);
    b.grp_tp = layout.take<double>(nr);
    b.grp_coef = layout.take<double>(nr);
    b.grp_mode = layout.take<int>(nr);
    b.w = layout.take<double>(ns);
    b.prod = layout.take<Colours>(ns);
    b.agg = layout.take<Colours>(ng);
    b.uniq = layout.take<uint32_t>(ng);
    b.nruns = layout.take<uint32_t>(1);
    if (plan.filtered_depth) {
        b.mid = layout.take<double>(nr);
        b.mid_sum = layout.take<double>(ng);
    }

    int seg_bits = 0;
    while (seg_bits < 32 && (uint64_t(1) << seg_bits) < ng)
        ++seg_bits;
    b.end_bit = 32 + seg_bits;

    // CUB temporary storage: the largest of the calls below (same types and sizes).
    size_t bytes = 0, need = 0;
    FPC_CUDA_CHECK(
        cub::DeviceScan::ExclusiveSum(nullptr, bytes, b.selv, b.selx, int64_t(plan.npix)));
    need = max_size(need, bytes);
    FPC_CUDA_CHECK(cub::DeviceRadixSort::SortPairs(nullptr, bytes, b.rkey_in, b.rkey, b.rval_in,
                                                   b.rval, int64_t(nr), 0, b.end_bit));
    need = max_size(need, bytes);
    FPC_CUDA_CHECK(cub::DeviceScan::InclusiveSum(nullptr, bytes, b.rhead, b.rgid, int64_t(nr)));
    need = max_size(need, bytes);
    FPC_CUDA_CHECK(cub::DeviceScan::InclusiveScanByKey(nullptr, bytes, b.rseg, b.vd_in, b.vd,
                                                       VolSum(), int64_t(nr)));
    need = max_size(need, bytes);
    FPC_CUDA_CHECK(cub::DeviceScan::InclusiveScanByKey(nullptr, bytes, b.rgid, b.pa_in, b.pa,
                                                       PtSum(), int64_t(nr)));
    need = max_size(need, bytes);
    FPC_CUDA_CHECK(cub::DeviceScan::ExclusiveScanByKey(nullptr, bytes, b.rseg, b.f, b.tp, Mul(),
                                                       1.0, int64_t(nr)));
    need = max_size(need, bytes);
    FPC_CUDA_CHECK(cub::DeviceScan::ExclusiveScanByKey(nullptr, bytes, b.rseg, b.gh_in, b.gh,
                                                       GHSum(), GH{0.0, 0.0}, int64_t(nr)));
    need = max_size(need, bytes);
    FPC_CUDA_CHECK(cub::DeviceReduce::ReduceByKey(nullptr, bytes, b.gseg, b.uniq, b.prod, b.agg,
                                                  b.nruns, ColourSum(), int64_t(ns)));
    need = max_size(need, bytes);
    if (plan.filtered_depth) {
        FPC_CUDA_CHECK(cub::DeviceReduce::ReduceByKey(nullptr, bytes, b.rseg, b.uniq, b.mid,
                                                      b.mid_sum, b.nruns, ::cuda::std::plus<>(),
                                                      int64_t(nr)));
        need = max_size(need, bytes);
    }
    b.temp_bytes = need;
    b.temp = layout.take_bytes(need);
    *total = layout.size();
    return b;
}

// ---- kernels -------------------------------------------------------------------------------

__device__ __forceinline__ uint32_t thread_index()
{
    return blockIdx.x * blockDim.x + threadIdx.x;
}

__global__ void select_kernel(BandView band, uint64_t* selv)
{
    const uint32_t p = thread_index();
    if (p >= uint32_t(band.npix))
        return;
    const uint32_t n = band.off[p + 1] - band.off[p];
    selv[p] = (n > 0 && is_general(band.flags[p])) ? ((uint64_t(n) << 32) | 1u) : 0u;
}

__global__ void scatter_pixels_kernel(BandView band, const uint64_t* selv, const uint64_t* selx,
                                      uint32_t* gpix, uint32_t* goff, uint32_t ng, uint32_t ns)
{
    const uint32_t p = thread_index();
    if (p == 0)
        goff[ng] = ns;
    if (p >= uint32_t(band.npix) || selv[p] == 0)
        return;
    const uint32_t k = uint32_t(selx[p]);
    gpix[k] = p;
    goff[k] = uint32_t(selx[p] >> 32);
}

__global__ void records_kernel(BandView band, const uint32_t* gpix, const uint32_t* goff,
                               uint32_t ng, uint32_t ns, uint32_t* gidx, uint32_t* gseg,
                               uint64_t* rkey, uint32_t* rval)
{
    const uint32_t j = thread_index();
    if (j >= ns)
        return;
    const int k = find_pixel(goff, 0, int(ng) - 1, j);
    const uint32_t p = gpix[k];
    const uint32_t pos = band.off[p] + (j - goff[k]);
    const uint32_t idx = stored_index(band, band.flags[p], pos);
    gidx[j] = idx;
    gseg[j] = uint32_t(k);
    const float z = band.z[idx];
    const float zb = zback_of(band, idx, z);
    const uint64_t seg = uint64_t(k) << 32;
    rkey[2 * j] = seg | order_key(z);
    rkey[2 * j + 1] = seg | order_key(zb > z ? zb : z);
    rval[2 * j] = 2 * j;
    rval[2 * j + 1] = 2 * j + 1;
}

__global__ void post_sort_kernel(uint32_t nr, const uint64_t* rkey, const uint32_t* rval,
                                 uint32_t* rseg, uint32_t* rhead, uint32_t* rs, uint32_t* re)
{
    const uint32_t r = thread_index();
    if (r >= nr)
        return;
    rseg[r] = uint32_t(rkey[r] >> 32);
    rhead[r] = (r == 0 || rkey[r] != rkey[r - 1]) ? 1u : 0u;
    const uint32_t v = rval[r];
    if (v & 1u)
        re[v >> 1] = r;
    else
        rs[v >> 1] = r;
}

struct SampleGeom {
    uint32_t idx;
    float z, zb;
    bool volume;
};

__device__ __forceinline__ SampleGeom geom(const BandView& band, const uint32_t* gidx, uint32_t j)
{
    SampleGeom s;
    s.idx = gidx[j];
    s.z = band.z[s.idx];
    s.zb = zback_of(band, s.idx, s.z);
    s.volume = s.zb > s.z;
    return s;
}

__global__ void deltas_kernel(BandView band, const float* alpha, uint32_t nr, const uint32_t* rval,
                              const uint32_t* gidx, VolAgg* vd, PtAgg* pa)
{
    const uint32_t r = thread_index();
    if (r >= nr)
        return;
    const uint32_t v = rval[r];
    const bool back = (v & 1u) != 0;
    const SampleGeom s = geom(band, gidx, v >> 1);
    const float a = alpha[s.idx];
    VolAgg d{0.0, 0, 0};
    PtAgg q{0.0, 0, 0, 0.0f};
    if (s.volume) {
        if (is_opaque(a)) {
            d.nop = back ? -1 : 1;
        } else {
            const double dens = optical_depth(double(a)) / (double(s.zb) - double(s.z));
            d.s = back ? -dens : dens;
            d.n = back ? -1 : 1;
        }
    } else if (!back) {
        q.n = 1;
        q.a = a;
        if (is_opaque(a))
            q.nop = 1;
        else
            q.u = optical_depth(double(a));
    }
    vd[r] = d;
    pa[r] = q;
}

/// The events of the group whose last record is r.
struct GroupEvent {
    double alpha_p = 0.0; ///< point event
    double coef = 0.0;
    int mode = kModeSingle;
    bool interval = false; ///< an interval [p_g, p_{g+1}) follows
    double alpha_i = 0.0;
    double length = 0.0;
    double x = 0.0; ///< optical depth of a non-opaque interval
    int opaque = 0; ///< active opaque volumes
};

__device__ GroupEvent group_event(uint32_t r, uint32_t nr, const uint64_t* rkey,
                                  const uint32_t* rseg, const VolAgg* vd, const PtAgg* pa)
{
    GroupEvent e;
    const PtAgg q = pa[r];
    if (q.n == 0) {
        e.alpha_p = 0.0;
    } else if (q.nop > 0) {
        e.alpha_p = 1.0;
        e.mode = kModeOpaque;
        e.coef = 1.0 / double(q.nop);
    } else if (q.n == 1) {
        e.alpha_p = double(q.a);
        e.mode = kModeSingle;
        e.coef = 1.0;
    } else {
        e.alpha_p = alpha_of_depth(q.u);
        e.mode = kModeMerged;
        e.coef = merge_weight(e.alpha_p, q.u);
    }
    e.interval = r + 1 < nr && rseg[r + 1] == rseg[r];
    if (e.interval) {
        const VolAgg d = vd[r];
        e.length = double(key_float(uint32_t(rkey[r + 1]))) - double(key_float(uint32_t(rkey[r])));
        if (d.nop > 0) {
            e.alpha_i = 1.0;
            e.opaque = d.nop;
        } else {
            // No active volume: exactly 0, whatever the cancellation of the running sum left.
            const double dens = d.n > 0 ? fmax(d.s, 0.0) : 0.0;
            e.x = dens * e.length;
            e.alpha_i = alpha_of_depth(e.x);
        }
    }
    return e;
}

__device__ __forceinline__ bool group_last(uint32_t r, uint32_t nr, const uint32_t* rgid)
{
    return r + 1 == nr || rgid[r + 1] != rgid[r];
}

__global__ void factor_kernel(uint32_t nr, const uint64_t* rkey, const uint32_t* rseg,
                              const uint32_t* rgid, const VolAgg* vd, const PtAgg* pa, double* f)
{
    const uint32_t r = thread_index();
    if (r >= nr)
        return;
    if (!group_last(r, nr, rgid)) {
        f[r] = 1.0;
        return;
    }
    const GroupEvent e = group_event(r, nr, rkey, rseg, vd, pa);
    f[r] = (1.0 - e.alpha_p) * (1.0 - e.alpha_i);
}

__global__ void event_weight_kernel(uint32_t nr, const uint64_t* rkey, const uint32_t* rseg,
                                    const uint32_t* rgid, const VolAgg* vd, const PtAgg* pa,
                                    const double* tp, GH* gh, double* grp_tp, double* grp_coef,
                                    int* grp_mode, const uint32_t* gpix, float* alpha_out)
{
    const uint32_t r = thread_index();
    if (r >= nr)
        return;
    if (!group_last(r, nr, rgid)) {
        gh[r] = GH{0.0, 0.0};
        return;
    }
    const GroupEvent e = group_event(r, nr, rkey, rseg, vd, pa);
    const double t_point = tp[r];
    const double t_interval = t_point * (1.0 - e.alpha_p);
    GH v{0.0, 0.0};
    if (e.interval) {
        if (e.opaque > 0)
            v.h = t_interval / double(e.opaque);
        else
            v.g = t_interval * e.length * escape_ratio(e.x);
    }
    gh[r] = v;
    const uint32_t g = rgid[r] - 1;
    grp_tp[g] = t_point;
    grp_coef[g] = e.coef;
    grp_mode[g] = e.mode;
    if (!e.interval && alpha_out) // the pixel's last event: what remains is its transmittance
        alpha_out[gpix[rseg[r]]] = float(1.0 - t_interval);
}

__global__ void sample_weight_kernel(BandView band, const float* alpha, uint32_t ns,
                                     const uint32_t* gidx, const uint32_t* rs, const uint32_t* re,
                                     const uint32_t* rgid, const GH* gh, const double* grp_tp,
                                     const double* grp_coef, const int* grp_mode, double* w)
{
    const uint32_t j = thread_index();
    if (j >= ns)
        return;
    const SampleGeom s = geom(band, gidx, j);
    const float a = alpha[s.idx];
    double weight;
    if (s.volume) {
        const GH front = gh[rs[j]], back = gh[re[j]];
        if (is_opaque(a))
            weight = back.h - front.h;
        else
            weight = emission_weight(double(a)) / (double(s.zb) - double(s.z)) * (back.g - front.g);
    } else {
        const uint32_t g = rgid[rs[j]] - 1;
        const double t = grp_tp[g];
        const int mode = grp_mode[g];
        if (mode == kModeOpaque)
            weight = is_opaque(a) ? t * grp_coef[g] : 0.0;
        else if (mode == kModeSingle)
            weight = t;
        else
            weight = t * grp_coef[g] * emission_weight(double(a));
    }
    w[j] = weight;
}

__global__ void products_kernel(PassView pass, uint32_t ns, const uint32_t* gidx, const double* w,
                                Colours* prod)
{
    const uint32_t j = thread_index();
    if (j >= ns)
        return;
    const uint32_t idx = gidx[j];
    Colours c;
#pragma unroll
    for (int k = 0; k < kPassColours; ++k)
        c.c[k] = k < pass.ncol && w[j] != 0.0 ? w[j] * double(pass.col[k][idx]) : 0.0;
    prod[j] = c;
}

__global__ void store_colours_kernel(PassView pass, uint32_t ng, const uint32_t* gpix,
                                     const Colours* agg)
{
    const uint32_t k = thread_index();
    if (k >= ng)
        return;
    const uint32_t p = gpix[k];
#pragma unroll
    for (int c = 0; c < kPassColours; ++c)
        if (c < pass.ncol && c != pass.depth_col)
            pass.col_out[c][p] = float(agg[k].c[c]);
}

/// Filtered depth: each group's events weighted by their midpoints, T * alpha * depth for the
/// point event and T * alpha * centre for the interval after it (0 on the other records).
__global__ void midpoint_kernel(uint32_t nr, const uint64_t* rkey, const uint32_t* rseg,
                                const uint32_t* rgid, const VolAgg* vd, const PtAgg* pa,
                                const double* tp, double* mid)
{
    const uint32_t r = thread_index();
    if (r >= nr)
        return;
    if (!group_last(r, nr, rgid)) {
        mid[r] = 0.0;
        return;
    }
    const GroupEvent e = group_event(r, nr, rkey, rseg, vd, pa);
    const double depth = double(key_float(uint32_t(rkey[r])));
    double m = tp[r] * e.alpha_p * depth;
    if (e.interval) {
        const double centre = depth + 0.5 * e.length;
        m += tp[r] * (1.0 - e.alpha_p) * e.alpha_i * centre;
    }
    mid[r] = m;
}

__global__ void store_depth_kernel(float* out, uint32_t ng, const uint32_t* gpix,
                                   const double* mid_sum)
{
    const uint32_t k = thread_index();
    if (k < ng)
        out[gpix[k]] = float(mid_sum[k]);
}

unsigned blocks(uint64_t n, unsigned threads = 256)
{
    return unsigned((n + threads - 1) / threads);
}

} // namespace

size_t general_workspace_bytes(const GeneralPlan& plan)
{
    size_t total = 0;
    general_layout(plan, nullptr, &total);
    return total;
}

void run_general(const BandView& band, const GeneralPlan& plan, const PassView* passes,
                 int pass_count, void* workspace, cudaStream_t stream)
{
    if (plan.pixels == 0)
        return;
    size_t total = 0;
    Buffers b = general_layout(plan, workspace, &total);
    const uint32_t ng = plan.pixels, ns = plan.samples, nr = 2 * ns;
    size_t bytes = 0;
#define FPC_CUB_TEMP (bytes = b.temp_bytes) // each CUB call gets the whole temporary region

    // Compact the general pixels (deterministic: a scan, not atomics) and make the records.
    select_kernel<<<blocks(uint64_t(plan.npix)), 256, 0, stream>>>(band, b.selv);
    FPC_CUDA_CHECK_LAUNCH(select_kernel);
    FPC_CUDA_CHECK(cub::DeviceScan::ExclusiveSum(b.temp, FPC_CUB_TEMP, b.selv, b.selx,
                                                 int64_t(plan.npix), stream));
    scatter_pixels_kernel<<<blocks(uint64_t(plan.npix)), 256, 0, stream>>>(band, b.selv, b.selx,
                                                                           b.gpix, b.goff, ng, ns);
    FPC_CUDA_CHECK_LAUNCH(scatter_pixels_kernel);
    records_kernel<<<blocks(ns), 256, 0, stream>>>(band, b.gpix, b.goff, ng, ns, b.gidx, b.gseg,
                                                   b.rkey_in, b.rval_in);
    FPC_CUDA_CHECK_LAUNCH(records_kernel);
    FPC_CUDA_CHECK(cub::DeviceRadixSort::SortPairs(b.temp, FPC_CUB_TEMP, b.rkey_in, b.rkey,
                                                   b.rval_in, b.rval, int64_t(nr), 0, b.end_bit,
                                                   stream));
    post_sort_kernel<<<blocks(nr), 256, 0, stream>>>(nr, b.rkey, b.rval, b.rseg, b.rhead, b.rs,
                                                     b.re);
    FPC_CUDA_CHECK_LAUNCH(post_sort_kernel);
    FPC_CUDA_CHECK(
        cub::DeviceScan::InclusiveSum(b.temp, FPC_CUB_TEMP, b.rhead, b.rgid, int64_t(nr), stream));

    const float* weights_of = nullptr; // alpha whose weights b.w holds
    for (int i = 0; i < pass_count; ++i) {
        const PassView& pass = passes[i];
        if (pass.alpha != weights_of) {
            deltas_kernel<<<blocks(nr), 256, 0, stream>>>(band, pass.alpha, nr, b.rval, b.gidx,
                                                          b.vd_in, b.pa_in);
            FPC_CUDA_CHECK_LAUNCH(deltas_kernel);
            FPC_CUDA_CHECK(cub::DeviceScan::InclusiveScanByKey(b.temp, FPC_CUB_TEMP, b.rseg,
                                                               b.vd_in, b.vd, VolSum(), int64_t(nr),
                                                               ::cuda::std::equal_to<>(), stream));
            FPC_CUDA_CHECK(cub::DeviceScan::InclusiveScanByKey(b.temp, FPC_CUB_TEMP, b.rgid,
                                                               b.pa_in, b.pa, PtSum(), int64_t(nr),
                                                               ::cuda::std::equal_to<>(), stream));
            factor_kernel<<<blocks(nr), 256, 0, stream>>>(nr, b.rkey, b.rseg, b.rgid, b.vd, b.pa,
                                                          b.f);
            FPC_CUDA_CHECK_LAUNCH(factor_kernel);
            FPC_CUDA_CHECK(cub::DeviceScan::ExclusiveScanByKey(b.temp, FPC_CUB_TEMP, b.rseg, b.f,
                                                               b.tp, Mul(), 1.0, int64_t(nr),
                                                               ::cuda::std::equal_to<>(), stream));
            event_weight_kernel<<<blocks(nr), 256, 0, stream>>>(
                nr, b.rkey, b.rseg, b.rgid, b.vd, b.pa, b.tp, b.gh_in, b.grp_tp, b.grp_coef,
                b.grp_mode, b.gpix, pass.alpha_out);
            FPC_CUDA_CHECK_LAUNCH(event_weight_kernel);
            FPC_CUDA_CHECK(cub::DeviceScan::ExclusiveScanByKey(
                b.temp, FPC_CUB_TEMP, b.rseg, b.gh_in, b.gh, GHSum(), GH{0.0, 0.0}, int64_t(nr),
                ::cuda::std::equal_to<>(), stream));
            sample_weight_kernel<<<blocks(ns), 256, 0, stream>>>(band, pass.alpha, ns, b.gidx, b.rs,
                                                                 b.re, b.rgid, b.gh, b.grp_tp,
                                                                 b.grp_coef, b.grp_mode, b.w);
            FPC_CUDA_CHECK_LAUNCH(sample_weight_kernel);
            weights_of = pass.alpha;
        }
        if (pass.ncol == 0)
            continue;
        products_kernel<<<blocks(ns), 256, 0, stream>>>(pass, ns, b.gidx, b.w, b.prod);
        FPC_CUDA_CHECK_LAUNCH(products_kernel);
        FPC_CUDA_CHECK(cub::DeviceReduce::ReduceByKey(b.temp, FPC_CUB_TEMP, b.gseg, b.uniq, b.prod,
                                                      b.agg, b.nruns, ColourSum(), int64_t(ns),
                                                      stream));
        store_colours_kernel<<<blocks(ng), 256, 0, stream>>>(pass, ng, b.gpix, b.agg);
        FPC_CUDA_CHECK_LAUNCH(store_colours_kernel);
        if (pass.depth_col < 0)
            continue;
        // The records still hold this alpha group's events (weights_of).
        midpoint_kernel<<<blocks(nr), 256, 0, stream>>>(nr, b.rkey, b.rseg, b.rgid, b.vd, b.pa,
                                                        b.tp, b.mid);
        FPC_CUDA_CHECK_LAUNCH(midpoint_kernel);
        FPC_CUDA_CHECK(cub::DeviceReduce::ReduceByKey(b.temp, FPC_CUB_TEMP, b.rseg, b.uniq, b.mid,
                                                      b.mid_sum, b.nruns, ::cuda::std::plus<>(),
                                                      int64_t(nr), stream));
        store_depth_kernel<<<blocks(ng), 256, 0, stream>>>(pass.col_out[pass.depth_col], ng, b.gpix,
                                                           b.mid_sum);
        FPC_CUDA_CHECK_LAUNCH(store_depth_kernel);
    }
#undef FPC_CUB_TEMP
}

} // namespace detail
} // namespace cuda
FPC_NAMESPACE_END
