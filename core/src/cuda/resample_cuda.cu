// resample on the GPU (resample.h's rules): the host's ResamplePlan (resample_plan.cpp: windows,
// kernel, per axis the input pixel of every tap and the normalised weights) is uploaded, never
// re-derived here. Separable kernels run as two passes, rows into an image of the output's
// width, then columns; other kernels as one 2D gather that evaluates the kernel on the device
// (filter_kernel_pvt.cuh) at the plan's tap offsets; flatten_filtered's merged form as one
// gather per chunk of composited rows, with the products of the separable weights
// (cuda/flatten_filtered_cuda.cpp). Every output pixel is one thread that visits its taps in
// the CPU's order (cpu/resample_cpu.cpp, cpu/flatten_filtered.cpp), sums in double and picks Z,
// ZBack and ids by the same comparisons, so results equal the CPU's to float rounding.
#include "cuda/cuda_check_pvt.cuh"
#include "cuda/device.h"
#include "cuda/filter_kernel_pvt.cuh"
#include "cuda/resample_cuda.h"
#include "cuda/resample_cuda_pvt.h"
#include "cuda/workspace_pvt.cuh"

#include <fpc/error.h>

#include <algorithm>
#include <climits>
#include <cmath>
#include <cstdint>
#include <vector>

FPC_NAMESPACE_BEGIN
namespace cuda {
namespace detail {
namespace {

/// An image's planes on the device: plane c at base + c * stride, 4-byte values. The planes
/// this file lays out are dense (stride = pixels); a Flattener's outputs are padded.
struct PlanesView {
    uint32_t* base = nullptr;
    int64_t stride = 0;

    __device__ float* f(int c) const { return reinterpret_cast<float*>(base + c * stride); }
    __device__ uint32_t* u(int c) const { return base + c * stride; }
};

/// Linear channels one launch of a gather kernel sums (grid.y walks the groups).
constexpr int kGroup = 4;

enum GatherMode : int {
    kRows,    ///< separable pass 1: input rows along x into the output's columns
    kColumns, ///< separable pass 2: pass 1's rows along y into the output
    k2D,      ///< non-separable: the kernel over both axes at once
    kMerged,  ///< flatten_filtered's merged form: a chunk's composited pixels, weight wy * wx
};

/// One launch of a gather: which image it reads and writes, the taps of each output pixel, and
/// how resample.h treats each channel (ResampleChannels, uploaded).
struct GatherView {
    PlanesView in, in_lo, in_hi;       ///< in_lo/in_hi: the input's ranges (pass 2 under clamp)
    PlanesView out, out_lo, out_hi;    ///< out_lo/out_hi: ranges to write (pass 1 under clamp)
    int out_width = 0, out_height = 0; ///< this pass's output grid (out_height rows of it)
    int out_first_row = 0;             ///< kMerged: the output row of the launch's first row
    int in_width = 0;                  ///< row length of the input
    int first_row = 0; ///< the input row of: kRows: output row 0; kColumns, kMerged: input row 0
    const int* linear = nullptr;
    int linear_count = 0;
    int z = -1, zback = -1;
    const int* ids = nullptr;
    int id_count = 0;
    bool ranges = false; ///< track each sum's input range (clamp)
    bool clamp_sums = false;
    // Separable: the tap list of the pass's axis (AxisPlan::source and weight).
    const int* source = nullptr;
    const float* weight = nullptr;
    int taps = 0;
    // 2D and kMerged: both axes' sources; 2D: their kernel offsets (AxisPlan::offset) and the
    // kernel; kMerged: their weights.
    const int* xsource = nullptr;
    const int* ysource = nullptr;
    const float* xweight = nullptr;
    const float* yweight = nullptr;
    const float* xoffset = nullptr;
    const float* yoffset = nullptr;
    int taps_x = 0, taps_y = 0;
    KernelView kernel;
};

/// One output pixel's sums over its taps: TapGather of cpu/resample_cpu.cpp, for the group of
/// linear channels [c0, c0 + n) and, when `depths`, Z, ZBack and the ids.
struct TapSums {
    double sum[kGroup];
    float lo[kGroup], hi[kGroup];
    float z = INFINITY;
    float zback = -INFINITY;
    float heaviest = 0.0f;
    int64_t id_from = -1;

    __device__ TapSums()
    {
#pragma unroll
        for (int k = 0; k < kGroup; ++k) {
            sum[k] = 0.0;
            lo[k] = INFINITY;
            hi[k] = -INFINITY;
        }
    }

    /// Tap of weight w reading input pixel i (< 0: an empty pixel, colour and alpha 0, no Z).
    __device__ void tap(const GatherView& g, int c0, int n, bool depths, float w, int64_t i)
    {
        if (w == 0.0f)
            return;
#pragma unroll
        for (int k = 0; k < kGroup; ++k) {
            if (k >= n)
                break;
            const int c = g.linear[c0 + k];
            const float v = i >= 0 ? g.in.f(c)[i] : 0.0f;
            sum[k] += double(w) * double(v);
            if (g.ranges) {
                lo[k] = fminf(lo[k], i >= 0 && g.in_lo.base ? g.in_lo.f(c)[i] : v);
                hi[k] = fmaxf(hi[k], i >= 0 && g.in_hi.base ? g.in_hi.f(c)[i] : v);
            }
        }
        if (!depths)
            return;
        if (g.z >= 0) {
            // The front tap gives Z and the ids; ties keep the first.
            const float zi = i >= 0 ? g.in.f(g.z)[i] : INFINITY;
            if (zi < z) {
                z = zi;
                id_from = i;
            }
        } else if (fabsf(w) > heaviest) {
            heaviest = fabsf(w);
            id_from = i;
        }
        // +inf is the flatten's mark of a pixel without depth: it never wins the back.
        if (g.zback >= 0 && i >= 0) {
            const float zb = g.in.f(g.zback)[i];
            if (zb < INFINITY)
                zback = fmaxf(zback, zb);
        }
    }

    __device__ void write(const GatherView& g, int c0, int n, bool depths, int64_t d,
                          double scale) const
    {
        for (int k = 0; k < n; ++k) {
            const int c = g.linear[c0 + k];
            float v = float(sum[k] * scale);
            const bool any = lo[k] <= hi[k];
            if (g.clamp_sums && any)
                v = fminf(fmaxf(v, lo[k]), hi[k]);
            g.out.f(c)[d] = v;
            if (g.out_lo.base) {
                g.out_lo.f(c)[d] = any ? lo[k] : 0.0f;
                g.out_hi.f(c)[d] = any ? hi[k] : 0.0f;
            }
        }
        if (!depths)
            return;
        if (g.z >= 0)
            g.out.f(g.z)[d] = z;
        if (g.zback >= 0)
            g.out.f(g.zback)[d] = zback > -INFINITY ? zback : INFINITY;
        for (int k = 0; k < g.id_count; ++k)
            g.out.u(g.ids[k])[d] = id_from >= 0 ? g.in.u(g.ids[k])[id_from] : 0u;
    }
};

/// One thread per output pixel of the pass; grid.y is the group of linear channels, and group 0
/// also does Z, ZBack and the ids.
template <int MODE> __global__ void gather_kernel(GatherView g)
{
    const int64_t local = int64_t(blockIdx.x) * blockDim.x + threadIdx.x;
    if (local >= int64_t(g.out_width) * g.out_height)
        return;
    const int64_t d = local + int64_t(g.out_first_row) * g.out_width;
    const int ox = int(d % g.out_width);
    const int oy = int(d / g.out_width);
    const int c0 = int(blockIdx.y) * kGroup;
    const int n = min(kGroup, g.linear_count - c0);
    const bool depths = blockIdx.y == 0;
    TapSums sums;
    double scale = 1.0;
    if (MODE == kRows) {
        const int64_t row = int64_t(g.first_row + oy) * g.in_width;
        for (int t = 0; t < g.taps; ++t) {
            const int k = ox * g.taps + t;
            const int s = g.source[k];
            sums.tap(g, c0, n, depths, g.weight[k], s >= 0 ? row + s : -1);
        }
    } else if (MODE == kColumns) {
        for (int t = 0; t < g.taps; ++t) {
            const int k = oy * g.taps + t;
            const int s = g.source[k];
            sums.tap(g, c0, n, depths, g.weight[k],
                     s >= 0 ? int64_t(s - g.first_row) * g.in_width + ox : -1);
        }
    } else if (MODE == k2D) {
        double total = 0.0;
        for (int j = 0; j < g.taps_y; ++j) {
            const int sy = g.ysource[oy * g.taps_y + j];
            const float y = g.yoffset[oy * g.taps_y + j];
            for (int i = 0; i < g.taps_x; ++i) {
                const int sx = g.xsource[ox * g.taps_x + i];
                const float w = evaluate_kernel(g.kernel, g.xoffset[ox * g.taps_x + i], y);
                total += double(w);
                sums.tap(g, c0, n, depths, w,
                         sx >= 0 && sy >= 0 ? int64_t(sy) * g.in_width + sx : -1);
            }
        }
        scale = total != 0.0 ? 1.0 / total : 0.0;
    } else {
        // in: the chunk's composited planes, input rows from first_row on. The separable
        // weights are normalised per axis, so their products sum to 1 too.
        for (int j = 0; j < g.taps_y; ++j) {
            const int sy = g.ysource[oy * g.taps_y + j];
            const float wy = g.yweight[oy * g.taps_y + j];
            for (int i = 0; wy != 0.0f && i < g.taps_x; ++i) {
                const int sx = g.xsource[ox * g.taps_x + i];
                sums.tap(g, c0, n, depths, wy * g.xweight[ox * g.taps_x + i],
                         sx >= 0 && sy >= 0 ? int64_t(sy - g.first_row) * g.in_width + sx : -1);
            }
        }
    }
    sums.write(g, c0, n, depths, d, scale);
}

/// The fill and 1/z of flatten_filtered on one depth plane.
__global__ void finish_depth_kernel(float* depth, int64_t pixels, DepthFinish finish)
{
    const int64_t p = int64_t(blockIdx.x) * blockDim.x + threadIdx.x;
    if (p >= pixels)
        return;
    const float z = depth[p] == INFINITY ? finish.empty_depth : depth[p];
    depth[p] = finish.inverse_depth ? 1.0f / z : z;
}

unsigned blocks_of(int64_t n, unsigned threads = 256)
{
    return unsigned((n + threads - 1) / threads);
}

/// The plan's tables and the channel lists on the device. One routine sizes and carves them.
struct PlanTables {
    int* xsource = nullptr;
    int* ysource = nullptr;
    float* xweight = nullptr; ///< separable only
    float* yweight = nullptr;
    float* xoffset = nullptr; ///< 2D only
    float* yoffset = nullptr;
    float* kernel_table = nullptr;
    int* linear = nullptr;
    int* ids = nullptr;
};

PlanTables table_layout(Layout& layout, const fpc::detail::ResamplePlan& plan,
                        const fpc::detail::ResampleChannels& kinds)
{
    PlanTables t;
    t.xsource = layout.take<int>(plan.x.source.size());
    t.ysource = layout.take<int>(plan.y.source.size());
    if (plan.filter.separable()) {
        t.xweight = layout.take<float>(plan.x.weight.size());
        t.yweight = layout.take<float>(plan.y.weight.size());
    } else {
        t.xoffset = layout.take<float>(plan.x.source.size());
        t.yoffset = layout.take<float>(plan.y.source.size());
        t.kernel_table = layout.take<float>(plan.filter.table_values().size());
    }
    t.linear = layout.take<int>(kinds.linear.size());
    t.ids = layout.take<int>(kinds.ids.size());
    return t;
}

/// AxisPlan::offset for every output and tap, as the CPU's 2D gather computes it.
std::vector<float> offsets_of(const fpc::detail::AxisPlan& axis)
{
    std::vector<float> offsets(axis.source.size());
    const int taps = axis.taps();
    for (int o = 0; o < axis.outputs; ++o)
        for (int t = 0; t < taps; ++t)
            offsets[size_t(o) * size_t(taps) + size_t(t)] = axis.offset(o, t);
    return offsets;
}

KernelView kernel_view(const Filter& filter, const float* device_table)
{
    KernelView k;
    k.width = filter.width();
    k.height = filter.height();
    switch (filter.shape()) {
    case Filter::Shape::RadialLanczos3:
        k.shape = KernelView::RadialLanczos3;
        // filter.cpp's shape_scale for lanczos shapes, in the same float operation.
        k.xscale = 6.0f / filter.width();
        k.yscale = 6.0f / filter.height();
        break;
    case Filter::Shape::Disk: k.shape = KernelView::Disk; break;
    case Filter::Shape::Table2D:
        k.shape = KernelView::Table2D;
        k.table = device_table;
        k.columns = filter.table_columns();
        k.rows = int(filter.table_values().size()) / std::max(1, k.columns);
        break;
    default:
        throw Error(ErrorCode::InvalidArgument,
                    "CUDA resample: filter \"" + filter.name() + "\" is separable");
    }
    return k;
}

template <class T> void copy_to_device(T* device, const std::vector<T>& host, cudaStream_t stream)
{
    // Pageable source: cudaMemcpyAsync returns once it has staged it.
    if (!host.empty())
        FPC_CUDA_CHECK(cudaMemcpyAsync(device, host.data(), host.size() * sizeof(T),
                                       cudaMemcpyHostToDevice, stream));
}

} // namespace
} // namespace detail

using namespace detail;

struct Resampler::Impl {
    cudaStream_t stream = nullptr;
    DeviceBuffer input, middle, output, tables;
    std::vector<Channel> channels; ///< of the input (and the output)
    Box2i window;                  ///< the input's data window
    uint32_t* planes = nullptr;    ///< the input's planes, channel after channel
    PlanesView result;             ///< the last output (filter() or begin_merged())
    int64_t result_pixels = 0;
    fpc::detail::ResampleChannels kinds; ///< of `channels`
    GatherView merged;                   ///< begin_merged()'s launch, less its chunk

    Impl()
    {
        if (usable_device_count() <= 0)
            throw Error(ErrorCode::NoDevice,
                        "CUDA resample: no usable CUDA device (" + device_status() + ")");
        FPC_CUDA_CHECK(cudaStreamCreateWithFlags(&stream, cudaStreamNonBlocking));
    }
    ~Impl()
    {
        if (stream) {
            cudaStreamSynchronize(stream);
            cudaStreamDestroy(stream);
        }
    }

    int64_t input_pixels() const { return window.area(); }

    PlanesView planes_in(DeviceBuffer& buffer, int64_t pixels, int copies)
    {
        Layout sizing;
        sizing.take<uint32_t>(size_t(pixels) * channels.size() * size_t(copies));
        uint32_t* base = static_cast<uint32_t*>(buffer.reserve(sizing.size(), stream));
        return {base, pixels};
    }

    /// Uploads the plan's tables (the weights of separable plans, not yet the 2D offsets and
    /// kernel) and makes room for the output: a launch with the output, the tap tables and
    /// how each channel is treated, less its input and grid.
    GatherView prepare(const fpc::detail::ResamplePlan& plan, bool clamp, PlanTables& t)
    {
        kinds = fpc::detail::resample_channels(channels);
        Layout sizing;
        table_layout(sizing, plan, kinds);
        Layout carving(tables.reserve(sizing.size(), stream));
        t = table_layout(carving, plan, kinds);
        copy_to_device(t.xsource, plan.x.source, stream);
        copy_to_device(t.ysource, plan.y.source, stream);
        copy_to_device(t.xweight, plan.x.weight, stream);
        copy_to_device(t.yweight, plan.y.weight, stream);
        copy_to_device(t.linear, kinds.linear, stream);
        copy_to_device(t.ids, kinds.ids, stream);
        result_pixels = plan.data_window.area();
        result = planes_in(output, result_pixels, 1);
        GatherView g;
        g.out = result;
        g.linear = t.linear;
        g.linear_count = int(kinds.linear.size());
        g.z = kinds.z;
        g.zback = kinds.zback;
        g.ids = t.ids;
        g.id_count = int(kinds.ids.size());
        g.ranges = clamp;
        g.out_width = plan.data_window.width();
        g.out_height = plan.data_window.height();
        return g;
    }

    /// Launches one gather over every group of linear channels.
    template <int MODE> void gather(const GatherView& g)
    {
        const int64_t n = int64_t(g.out_width) * g.out_height;
        if (n == 0)
            return;
        const unsigned groups = unsigned(std::max(1, (g.linear_count + kGroup - 1) / kGroup));
        gather_kernel<MODE><<<dim3(blocks_of(n), groups), 256, 0, stream>>>(g);
        FPC_CUDA_CHECK_LAUNCH(gather_kernel);
    }
};

Resampler::Resampler() : m_impl(std::make_unique<Impl>()) {}
Resampler::~Resampler() = default;

void Resampler::reserve_input(const std::vector<Channel>& channels, const Box2i& data_window)
{
    Impl& m = *m_impl;
    m.channels = channels;
    m.window = data_window;
    m.planes = m.planes_in(m.input, m.input_pixels(), 1).base;
}

void* Resampler::input_plane(int channel)
{
    return m_impl->planes + int64_t(channel) * m_impl->input_pixels();
}

void Resampler::upload(const FlatImage& src)
{
    reserve_input(src.channels(), src.data_window());
    Impl& m = *m_impl;
    for (int c = 0; c < src.channel_count(); ++c) {
        const void* host = src.channels()[size_t(c)].type == PixelType::Uint
                               ? static_cast<const void*>(src.uints(c))
                               : static_cast<const void*>(src.floats(c));
        FPC_CUDA_CHECK(cudaMemcpyAsync(input_plane(c), host,
                                       size_t(m.input_pixels()) * sizeof(uint32_t),
                                       cudaMemcpyHostToDevice, m.stream));
    }
}

void Resampler::filter(const fpc::detail::ResamplePlan& plan, bool clamp)
{
    Impl& m = *m_impl;
    PlanTables t;
    const GatherView g = m.prepare(plan, clamp, t);
    const Box2i& out = plan.data_window;
    const PlanesView in{m.planes, m.input_pixels()};
    if (plan.filter.separable()) {
        // Pass 1: every input row that is read, filtered along x to the output's columns, with
        // the range of each sum's taps under clamp.
        const auto [first_row, last_row] = fpc::detail::rows_read(plan.y);
        const int rows = first_row <= last_row ? last_row - first_row + 1 : 0;
        const int64_t mid_pixels = int64_t(rows) * out.width();
        const PlanesView mid = m.planes_in(m.middle, mid_pixels, clamp ? 3 : 1);
        const int64_t range_offset = mid_pixels * int64_t(m.channels.size());
        const PlanesView mid_lo{clamp ? mid.base + range_offset : nullptr, mid_pixels};
        const PlanesView mid_hi{clamp ? mid.base + 2 * range_offset : nullptr, mid_pixels};
        GatherView rows_pass = g;
        rows_pass.in = in;
        rows_pass.out = mid;
        rows_pass.out_lo = mid_lo;
        rows_pass.out_hi = mid_hi;
        rows_pass.out_height = rows;
        rows_pass.in_width = m.window.width();
        rows_pass.first_row = first_row;
        rows_pass.source = t.xsource;
        rows_pass.weight = t.xweight;
        rows_pass.taps = plan.x.taps();
        m.gather<kRows>(rows_pass);
        // Pass 2: the output's rows from pass 1's, along y, clamped to the taps' ranges.
        GatherView columns_pass = g;
        columns_pass.in = mid;
        columns_pass.in_lo = mid_lo;
        columns_pass.in_hi = mid_hi;
        columns_pass.in_width = out.width();
        columns_pass.first_row = first_row;
        columns_pass.clamp_sums = clamp;
        columns_pass.source = t.ysource;
        columns_pass.weight = t.yweight;
        columns_pass.taps = plan.y.taps();
        m.gather<kColumns>(columns_pass);
    } else {
        copy_to_device(t.xoffset, offsets_of(plan.x), m.stream);
        copy_to_device(t.yoffset, offsets_of(plan.y), m.stream);
        copy_to_device(t.kernel_table, plan.filter.table_values(), m.stream);
        GatherView gather_2d = g;
        gather_2d.in = in;
        gather_2d.in_width = m.window.width();
        gather_2d.clamp_sums = clamp;
        gather_2d.xsource = t.xsource;
        gather_2d.ysource = t.ysource;
        gather_2d.xoffset = t.xoffset;
        gather_2d.yoffset = t.yoffset;
        gather_2d.taps_x = plan.x.taps();
        gather_2d.taps_y = plan.y.taps();
        gather_2d.kernel = kernel_view(plan.filter, t.kernel_table);
        m.gather<k2D>(gather_2d);
    }
}

void Resampler::begin_merged(const fpc::detail::ResamplePlan& plan,
                             const std::vector<Channel>& channels, const Box2i& input_data,
                             bool clamp)
{
    if (!plan.filter.separable())
        throw Error(ErrorCode::InvalidArgument,
                    "CUDA flatten_filtered: the merged form needs a separable filter, not \"" +
                        plan.filter.name() + "\"");
    Impl& m = *m_impl;
    m.channels = channels;
    m.window = Box2i{};
    m.planes = nullptr;
    PlanTables t;
    GatherView& g = m.merged;
    g = m.prepare(plan, clamp, t);
    g.in_width = input_data.width();
    g.clamp_sums = clamp;
    g.xsource = t.xsource;
    g.ysource = t.ysource;
    g.xweight = t.xweight;
    g.yweight = t.yweight;
    g.taps_x = plan.x.taps();
    g.taps_y = plan.y.taps();
}

void Resampler::merge_rows(const uint32_t* chunk_planes, int64_t plane_stride, int first_row,
                           int oy0, int oy1)
{
    Impl& m = *m_impl;
    GatherView g = m.merged;
    // Read only: TapSums reads `in` and writes `out`.
    g.in = {const_cast<uint32_t*>(chunk_planes), plane_stride};
    g.first_row = first_row;
    g.out_first_row = oy0;
    g.out_height = oy1 - oy0 + 1;
    m.gather<kMerged>(g);
}

void Resampler::finish_depths(const DepthFinish& finish)
{
    Impl& m = *m_impl;
    for (int c : {m.kinds.z, m.kinds.zback})
        if (c >= 0 && m.result_pixels > 0) {
            float* depth = reinterpret_cast<float*>(m.result.base + int64_t(c) * m.result.stride);
            finish_depth_kernel<<<blocks_of(m.result_pixels), 256, 0, m.stream>>>(
                depth, m.result_pixels, finish);
            FPC_CUDA_CHECK_LAUNCH(finish_depth_kernel);
        }
}

void Resampler::download(FlatImage& dst)
{
    Impl& m = *m_impl;
    for (int c = 0; c < dst.channel_count(); ++c) {
        void* host = dst.channels()[size_t(c)].type == PixelType::Uint
                         ? static_cast<void*>(dst.uints(c))
                         : static_cast<void*>(dst.floats(c));
        FPC_CUDA_CHECK(cudaMemcpyAsync(host, m.result.base + int64_t(c) * m.result.stride,
                                       size_t(m.result_pixels) * sizeof(uint32_t),
                                       cudaMemcpyDeviceToHost, m.stream));
    }
    synchronize();
}

void Resampler::synchronize()
{
    FPC_CUDA_CHECK(cudaStreamSynchronize(m_impl->stream));
}

Resampler& thread_resampler()
{
    thread_local Resampler resampler;
    return resampler;
}

FlatImage resample(const FlatImage& src, const fpc::detail::ResamplePlan& plan, bool clamp)
{
    FlatImage dst(plan.data_window, plan.display_window, src.channels());
    if (dst.pixel_count() == 0)
        return dst;
    Resampler& r = thread_resampler();
    r.upload(src);
    r.filter(plan, clamp);
    r.download(dst);
    return dst;
}

} // namespace cuda
FPC_NAMESPACE_END
