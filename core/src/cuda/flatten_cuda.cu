// The CUDA flatten: host entry (cuda::flatten), dispatch (Flattener: channel plan, workspace,
// schedule choice, launches). Kernels: composite_pvt.cuh (classify, PPC, FPC, front),
// sort_cuda.cu (binned sorts), general_cuda.cu (volumes and coincident samples).
#include "channel_groups_pvt.h"
#include "cuda/band_pvt.cuh"
#include "cuda/composite_pvt.cuh"
#include "cuda/cuda_check_pvt.cuh"
#include "cuda/deep_block_pvt.cuh"
#include "cuda/deep_long_pvt.cuh"
#include "cuda/deep_pass_pvt.cuh"
#include "cuda/device.h"
#include "cuda/flatten_cuda.h"
#include "cuda/flatten_cuda_pvt.h"
#include "cuda/general_pvt.cuh"
#include "cuda/shallow_pvt.cuh"
#include "cuda/sort_composite_pvt.cuh"
#include "cuda/sort_pvt.cuh"
#include "cuda/workspace_pvt.cuh"
#include "flatten_layout_pvt.h"

#include <fpc/error.h>

#include <nvtx3/nvToolsExt.h>

#include <algorithm>
#include <array>
#include <cstring>
#include <ostream>
#include <string>
#include <type_traits>
#include <vector>

FPC_NAMESPACE_BEGIN
namespace cuda {

namespace detail {

[[noreturn]] void throw_cuda_error(cudaError_t err, const char* op, const char* file, int line)
{
    const char* base = std::strrchr(file, '/');
    std::string message = std::string(op) + " " + (base ? base + 1 : file) + ":" +
                          std::to_string(line) + ": " + cudaGetErrorName(err) + " (" +
                          cudaGetErrorString(err) + ")";
    if (err == cudaErrorMemoryAllocation) {
        cudaGetLastError(); // not sticky: clear it
        throw Error(ErrorCode::OutOfMemory, message);
    }
    throw Error(ErrorCode::Device, message);
}

void* device_alloc(size_t bytes, const char* what, const char* file, int line)
{
    void* ptr = nullptr;
    const cudaError_t err = cudaMalloc(&ptr, bytes);
    if (err != cudaSuccess) {
        const std::string op =
            std::string("cudaMalloc(") + std::to_string(bytes) + " bytes, " + what + ")";
        throw_cuda_error(err, op.c_str(), file, line);
    }
    return ptr;
}

DeviceBuffer::~DeviceBuffer()
{
    if (m_ptr)
        cudaFree(m_ptr); // errors at process exit (runtime already unloaded) are ignored
}

void* DeviceBuffer::reserve(size_t bytes, cudaStream_t stream)
{
    if (bytes <= m_size && m_ptr)
        return m_ptr;
    FPC_CUDA_CHECK(cudaStreamSynchronize(stream));
    if (m_ptr) {
        FPC_CUDA_CHECK(cudaFree(m_ptr));
        m_ptr = nullptr;
        m_size = 0;
    }
    // Grow by a quarter at least, in 2 MiB steps, so that a stream of slightly larger bands does
    // not reallocate every time.
    size_t want = std::max(bytes, m_size + m_size / 4);
    want =
        (std::max<size_t>(want, 1) + (size_t(2) << 20) - 1) / (size_t(2) << 20) * (size_t(2) << 20);
    m_ptr = device_alloc(want, "CUDA flatten workspace", __FILE__, __LINE__);
    m_size = want;
    return m_ptr;
}

namespace {

/// Which deep channels the flatten reads, which outputs it writes (flatten_channels) and how:
/// the composite passes (STYLE 5: the plan comes from depth and alpha; every colour channel goes
/// through the same weighted sum), the front/min/max channels and the depth mode, all under
/// the options' policies (channel_policy.h), as the CPU's FlattenLayout resolves them. In the
/// filtered z mode, Z times the coverage alpha is one more colour of the coverage group
/// (kPremultipliedDepth, composited into Z; general pixels write their tidy midpoints there),
/// and the group's alpha goes to a scratch buffer when its own output is not composited.
struct ChannelPlan {
    static constexpr int kNone = -1;
    static constexpr int kPremultipliedDepth = -2; ///< Pass::col: Z times the coverage alpha
    static constexpr int kCoverageScratch = -2;    ///< Pass::alpha_out: the scratch buffer

    int z = -1;
    int zback = -1;
    std::vector<Channel> outputs; ///< flatten_channels(channels, options)
    std::vector<int> alphas;      ///< deep indices of the alpha channels (visibility)
    struct Pass {
        int alpha = -1;
        int alpha_out = kNone; ///< output index on the group's first pass
        int ncol = 0;
        int col[kPassColours] = {};     ///< deep index
        int col_out[kPassColours] = {}; ///< output index
        int depth_col = -1;             ///< slot of kPremultipliedDepth, -1 when none
    };
    std::vector<Pass> passes;
    struct Selected {
        int in;
        int out;
        ChannelPolicy policy;
        bool back;
        bool depth;
    };
    std::vector<Selected> selected;
    int z_out = kNone;        ///< output of Z under the depth policy
    int zback_out = kNone;    ///< output of ZBack under the depth policy (range mode)
    int coverage = -1;        ///< deep index of the coverage alpha (opaque and filtered modes)
    bool filtered = false;    ///< filtered z mode with a Z output
    int coverage_out = kNone; ///< filtered: output of the coverage alpha, or kCoverageScratch
    ZMode z_mode = ZMode::Front;
    bool inverse_depth = false;
    float empty_depth = INFINITY;
    bool defaults = true; ///< default options: a single PPC pass may finish its own pixels
    int matrix_out[3] = {kNone, kNone, kNone}; ///< outputs of FlattenOptions::colour_matrix
    double matrix[9] = {};
};

int output_index(const std::vector<Channel>& outputs, const std::string& name)
{
    return find_channel(outputs, name);
}

int find_role(const std::vector<Channel>& channels, ChannelRole role)
{
    for (size_t c = 0; c < channels.size(); ++c)
        if (channels[c].role == role)
            return int(c);
    return -1;
}

void plan_passes(ChannelPlan& plan, const fpc::detail::ChannelGroups& groups,
                 const std::vector<Channel>& channels, const FlattenOptions& options)
{
    for (size_t g = 0; g < groups.alphas.size(); ++g) {
        const int a = groups.alphas[g];
        std::vector<int> cols, outs;
        for (int c : groups.colours[g]) {
            if (channel_policy(channels[size_t(c)], options.channel_rules) ==
                ChannelPolicy::Composite) {
                cols.push_back(c);
                outs.push_back(output_index(plan.outputs, channels[size_t(c)].name));
            }
        }
        int alpha_out = ChannelPlan::kNone;
        if (channel_policy(channels[a], options.channel_rules) == ChannelPolicy::Composite)
            alpha_out = output_index(plan.outputs, channels[a].name);
        if (plan.filtered && a == plan.coverage) {
            cols.push_back(ChannelPlan::kPremultipliedDepth);
            outs.push_back(plan.z_out);
            if (alpha_out == ChannelPlan::kNone)
                alpha_out = ChannelPlan::kCoverageScratch;
            plan.coverage_out = alpha_out;
        }
        size_t at = 0;
        do {
            ChannelPlan::Pass pass;
            pass.alpha = a;
            pass.alpha_out = at == 0 ? alpha_out : ChannelPlan::kNone;
            while (at < cols.size() && pass.ncol < kPassColours) {
                if (cols[at] == ChannelPlan::kPremultipliedDepth)
                    pass.depth_col = pass.ncol;
                pass.col[pass.ncol] = cols[at];
                pass.col_out[pass.ncol++] = outs[at++];
            }
            if (pass.ncol > 0 || pass.alpha_out != ChannelPlan::kNone)
                plan.passes.push_back(pass);
        } while (at < cols.size());
    }
}

ChannelPlan plan_channels(const std::vector<Channel>& channels, const FlattenOptions& options)
{
    ChannelPlan plan;
    plan.outputs = flatten_channels(channels, options); // throws for a rule that cannot apply
    plan.z_mode = options.z_mode;
    plan.inverse_depth = options.inverse_depth;
    plan.empty_depth = options.empty_depth;
    plan.defaults = !options.has_semantic_options();
    plan.coverage = fpc::detail::coverage_alpha_channel(channels);
    const fpc::detail::ChannelGroups groups =
        fpc::detail::make_channel_groups(channels, "flatten", "the deep image");
    plan.z = groups.z;
    plan.zback = groups.zback;
    plan.alphas = groups.alphas;
    for (size_t c = 0; c < channels.size(); ++c) {
        const Channel& ch = channels[c];
        const int out = output_index(plan.outputs, ch.name);
        if (out < 0 && ch.role != ChannelRole::ZBack)
            continue; // not written (OpenDCX masks: flatten_channels)
        const ChannelPolicy policy = channel_policy(ch, options.channel_rules);
        const bool depth = ch.role == ChannelRole::Z || ch.role == ChannelRole::ZBack;
        if (ch.role != ChannelRole::Id && ch.type == PixelType::Uint)
            throw Error(ErrorCode::InvalidArgument,
                        "flatten: UINT channel \"" + ch.name + "\" is not an identifier");
        if (policy == ChannelPolicy::Depth) {
            if (ch.role == ChannelRole::Z)
                plan.z_out = out;
            else if (options.z_mode == ZMode::Range)
                plan.zback_out = out;
        } else if (policy != ChannelPolicy::Composite) {
            plan.selected.push_back({int(c), out, policy, ch.role == ChannelRole::ZBack, depth});
        }
    }
    if (plan.zback < 0 && plan.z >= 0 && options.z_mode == ZMode::Range)
        plan.zback_out = output_index(plan.outputs, "ZBack"); // added by flatten_channels
    plan.filtered = options.z_mode == ZMode::Filtered && plan.z_out >= 0;
    plan_passes(plan, groups, channels, options);
    if (options.colour_matrix) {
        const std::array<int, 3> in = fpc::detail::colour_matrix_channels(channels, options);
        for (size_t k = 0; k < 3; ++k)
            plan.matrix_out[k] = output_index(plan.outputs, channels[size_t(in[k])].name);
        std::copy(options.colour_matrix->m.begin(), options.colour_matrix->m.end(), plan.matrix);
    }
    return plan;
}

/// Device buffers of one uploaded chunk (they depend on its size and channels only). One
/// routine sizes and carves them.
struct InputBuffers {
    uint64_t* off64 = nullptr;
    uint32_t* off = nullptr;
    uint32_t* flags = nullptr;
    uint32_t* order = nullptr;
    std::vector<float*> floats;   ///< per deep channel (nullptr for UINT)
    std::vector<uint32_t*> uints; ///< per deep channel (nullptr for float)
    float* zero_z = nullptr;      ///< Z = 0 when the image has no Z channel
    FpcPartials partials;
    int* tile_first = nullptr; ///< BandView::tile_first
    int* tile_last = nullptr;
    DevStats* stats = nullptr;
    BinLists lists;
    const float** alpha_ptrs = nullptr;
};

InputBuffers input_layout(Layout& layout, const std::vector<Channel>& channels, int npix,
                          uint32_t nsamp)
{
    InputBuffers b;
    b.off64 = layout.take<uint64_t>(size_t(npix) + 1);
    b.off = layout.take<uint32_t>(size_t(npix) + 1);
    b.flags = layout.take<uint32_t>(size_t(npix));
    b.order = layout.take<uint32_t>(nsamp);
    b.floats.assign(channels.size(), nullptr);
    b.uints.assign(channels.size(), nullptr);
    size_t alphas = 0;
    bool has_z = false;
    for (size_t c = 0; c < channels.size(); ++c) {
        if (channels[c].type == PixelType::Uint)
            b.uints[c] = layout.take<uint32_t>(nsamp);
        else
            b.floats[c] = layout.take<float>(nsamp);
        alphas += channels[c].role == ChannelRole::Alpha;
        has_z = has_z || channels[c].role == ChannelRole::Z;
    }
    if (!has_z)
        b.zero_z = layout.take<float>(nsamp);
    const size_t tiles = (size_t(nsamp) + kTile - 1) / kTile + 1;
    b.partials.head_t = layout.take<double>(tiles);
    b.partials.tail_t = layout.take<double>(tiles);
    b.partials.head_c = layout.take<double>(tiles * kPassColours);
    b.partials.tail_c = layout.take<double>(tiles * kPassColours);
    b.tile_first = layout.take<int>(tiles);
    b.tile_last = layout.take<int>(tiles);
    b.stats = layout.take<DevStats>(1);
    for (int bin = 0; bin < kSortBins; ++bin)
        b.lists.list[bin] = layout.take<uint32_t>(nsamp / (bin_floor(bin) + 1) + 1);
    DeepLongList& l = b.lists.deep_long;
    l.pixel = layout.take<uint32_t>(kDeepLongMax);
    l.first = layout.take<uint32_t>(kDeepLongMax);
    l.joined = layout.take<uint32_t>(kDeepLongMax);
    const size_t parts = deep_long_parts_max(nsamp);
    l.owner = layout.take<uint32_t>(parts);
    l.t = layout.take<double>(parts);
    l.c = layout.take<double>(parts * kPassColours);
    l.found = layout.take<uint32_t>(parts);
    l.state = layout.take<uint32_t>(parts);
    b.alpha_ptrs = layout.take<const float*>(alphas + 1);
    return b;
}

/// Device buffers of one run: its outputs and the tables of its kernels.
struct OutputBuffers {
    std::vector<uint32_t*> out;           ///< per output channel (float or uint32 bits)
    float** composited = nullptr;         ///< [composited_count]
    SelectedView* selected = nullptr;     ///< [plan.selected.size()]
    float* premultiplied_depth = nullptr; ///< filtered mode: [nsamp] Z times the coverage alpha
    float* coverage_scratch = nullptr;    ///< filtered mode: [npix] when kCoverageScratch
};

OutputBuffers output_layout(Layout& layout, const ChannelPlan& plan, int npix, uint32_t nsamp)
{
    OutputBuffers b;
    for (size_t o = 0; o < plan.outputs.size(); ++o)
        b.out.push_back(layout.take<uint32_t>(size_t(npix)));
    if (plan.filtered)
        b.premultiplied_depth = layout.take<float>(nsamp);
    if (plan.coverage_out == ChannelPlan::kCoverageScratch)
        b.coverage_scratch = layout.take<float>(size_t(npix));
    b.composited = layout.take<float*>(plan.passes.size() * (kPassColours + 1) + 1);
    b.selected = layout.take<SelectedView>(plan.selected.size() + 1);
    return b;
}

/// Blocks of `threads` of `kernel`, with `smem` bytes of dynamic shared memory, a multiprocessor
/// holds at once (at least 1).
template <class Kernel> int resident_blocks(Kernel kernel, int threads, size_t smem = 0)
{
    int per_sm = 0;
    FPC_CUDA_CHECK(cudaOccupancyMaxActiveBlocksPerMultiprocessor(&per_sm, kernel, threads, smem));
    return std::max(1, per_sm);
}

unsigned grid(uint64_t n, unsigned threads = 256)
{
    return unsigned((n + threads - 1) / threads);
}

/// Calls f(std::integral_constant<int, NC>()) for a pass of ncol colours: every kernel that
/// composites colours is instantiated for 0 to kPassColours of them, a PassView's most.
template <class F> void with_colours(int ncol, F&& f)
{
    static_assert(kPassColours == 4, "instantiations for 0 to kPassColours colours");
    switch (ncol) {
    case 0: f(std::integral_constant<int, 0>()); break;
    case 1: f(std::integral_constant<int, 1>()); break;
    case 2: f(std::integral_constant<int, 2>()); break;
    case 3: f(std::integral_constant<int, 3>()); break;
    default: f(std::integral_constant<int, 4>()); break;
    }
}

template <bool FRONT, PpcForm FORM>
void launch_ppc(int ncol, cudaStream_t s, const BandView& b, const PassView& pv,
                const FinishView& fv)
{
    const uint64_t threads = uint64_t(b.npix) * ppc_lanes(FORM);
    const unsigned blocks = grid(threads, kPpcThreads);
    with_colours(ncol, [&](auto nc) {
        ppc_kernel<decltype(nc)::value, FRONT, FORM><<<blocks, kPpcThreads, 0, s>>>(b, pv, fv);
    });
    FPC_CUDA_CHECK_LAUNCH(ppc_kernel);
}

/// How the PPC kernel reads a chunk: a warp per pixel where the policy says so
/// (GpuSchedulePolicy::warp_per_pixel); else a group of group_lanes lanes per pixel
/// (ppc_group_lanes) when more than 1; else without shared memory up to kPpcDirect / 32
/// samples per pixel on average (its warps would nearly all read directly anyway), staged in
/// shared memory beyond, and with the warp walk for deep warps from kWarpWalkMean
/// (kUnsortedWarpWalkMean when the chunk has unsorted pixels).
PpcForm ppc_form(const BandView& b, uint32_t group_lanes, bool any_unsorted, bool warp_per_pixel)
{
    const uint64_t samples = uint64_t(b.nsamp), pixels = uint64_t(b.npix);
    if (warp_per_pixel)
        return PpcForm::WarpPerPixel;
    switch (group_lanes) {
    case 4: return PpcForm::Group4;
    case 8: return PpcForm::Group8;
    case 16: return PpcForm::Group16;
    default: break;
    }
    if (samples >= pixels * (any_unsorted ? kUnsortedWarpWalkMean : kWarpWalkMean))
        return PpcForm::Walk;
    if (samples * 32u > pixels * kPpcDirect)
        return PpcForm::Staged;
    return PpcForm::Direct;
}

template <bool FRONT>
void launch_ppc(PpcForm form, int ncol, cudaStream_t s, const BandView& b, const PassView& pv,
                const FinishView& fv)
{
    switch (form) {
    case PpcForm::Direct: launch_ppc<FRONT, PpcForm::Direct>(ncol, s, b, pv, fv); break;
    case PpcForm::Staged: launch_ppc<FRONT, PpcForm::Staged>(ncol, s, b, pv, fv); break;
    case PpcForm::Walk: launch_ppc<FRONT, PpcForm::Walk>(ncol, s, b, pv, fv); break;
    case PpcForm::Group4: launch_ppc<FRONT, PpcForm::Group4>(ncol, s, b, pv, fv); break;
    case PpcForm::Group8: launch_ppc<FRONT, PpcForm::Group8>(ncol, s, b, pv, fv); break;
    case PpcForm::Group16: launch_ppc<FRONT, PpcForm::Group16>(ncol, s, b, pv, fv); break;
    case PpcForm::WarpPerPixel: launch_ppc<FRONT, PpcForm::WarpPerPixel>(ncol, s, b, pv, fv); break;
    }
}

/// shallow_kernel over a band, a grid of as many blocks as the device holds at once (its loop
/// strides over the pixels; the statistics take one set of atomics per block).
template <int NC, bool MARK>
void launch_shallow(int sms, cudaStream_t s, const BandView& b, const PassView& pv,
                    const FinishView& fv, DevStats* st, const BinLists& lists)
{
    const unsigned blocks =
        std::min(grid(uint64_t(b.npix), kShallowThreads),
                 unsigned(resident_blocks(shallow_kernel<NC, MARK>, kShallowThreads) * sms));
    shallow_kernel<NC, MARK><<<blocks, kShallowThreads, 0, s>>>(b, pv, fv, st, lists);
    FPC_CUDA_CHECK_LAUNCH(shallow_kernel);
}

/// The first one pass (outputs); the marking one takes no colours.
void launch_shallow(int ncol, int sms, cudaStream_t s, const BandView& b, const PassView& pv,
                    const FinishView& fv, DevStats* st, const BinLists& lists)
{
    with_colours(ncol, [&](auto nc) {
        launch_shallow<decltype(nc)::value, false>(sms, s, b, pv, fv, st, lists);
    });
}

/// deep_pass_kernel over a chunk, a grid of as many blocks as the device holds at once (or one
/// warp per pixel, if fewer); kSortLong gives it the shared memory to sort pixels past one step.
template <int NC, bool kSortLong>
void launch_deep_pass(int sms, cudaStream_t s, const BandView& b, const PassView& pv,
                      const FinishView& fv, DevStats* st, const BinLists& lists, uint32_t max_len)
{
    const size_t smem = kSortLong ? kDeepPassSortBytes : 0;
    const unsigned blocks = std::min(
        grid(uint64_t(b.npix) * 32u, kDeepPassThreads),
        unsigned(resident_blocks(deep_pass_kernel<NC, kSortLong>, kDeepPassThreads, smem) * sms));
    deep_pass_kernel<NC, kSortLong>
        <<<blocks, kDeepPassThreads, smem, s>>>(b, pv, fv, st, lists, max_len);
    FPC_CUDA_CHECK_LAUNCH(deep_pass_kernel);
}

void launch_deep_pass(int ncol, int sms, cudaStream_t s, const BandView& b, const PassView& pv,
                      const FinishView& fv, DevStats* st, const BinLists& lists, uint32_t max_len,
                      bool sort_long)
{
    with_colours(ncol, [&](auto nc) {
        constexpr int kNC = decltype(nc)::value;
        if (sort_long)
            launch_deep_pass<kNC, true>(sms, s, b, pv, fv, st, lists, max_len);
        else
            launch_deep_pass<kNC, false>(sms, s, b, pv, fv, st, lists, max_len);
    });
}

/// deep_block_kernel over a chunk, a block per pixel, at most as many as the device holds at once.
void launch_deep_block(int ncol, int sms, cudaStream_t s, const BandView& b, const PassView& pv,
                       const FinishView& fv, DevStats* st, const BinLists& lists, uint32_t max_len)
{
    with_colours(ncol, [&](auto nc) {
        constexpr int kNC = decltype(nc)::value;
        const unsigned blocks =
            std::min(unsigned(b.npix),
                     unsigned(resident_blocks(deep_block_kernel<kNC>, kDeepPassThreads) * sms));
        deep_block_kernel<kNC>
            <<<std::max(1u, blocks), kDeepPassThreads, 0, s>>>(b, pv, fv, st, lists, max_len);
    });
    FPC_CUDA_CHECK_LAUNCH(deep_block_kernel);
}

/// deep_long_kernel over the parts of the pixels the deep pass or its block form listed, a block
/// each.
void launch_deep_long(int ncol, cudaStream_t s, const BandView& b, const PassView& pv,
                      const FinishView& fv, DevStats* st, const BinLists& lists, uint32_t parts)
{
    with_colours(ncol, [&](auto nc) {
        deep_long_kernel<decltype(nc)::value>
            <<<parts, kDeepPassThreads, 0, s>>>(b, pv, fv, st, lists);
    });
    FPC_CUDA_CHECK_LAUNCH(deep_long_kernel);
}

/// deep_long_sorted_kernel over the same parts, after the band sorts.
void launch_deep_long_sorted(int ncol, cudaStream_t s, const BandView& b, const PassView& pv,
                             const FinishView& fv, const BinLists& lists, uint32_t parts)
{
    with_colours(ncol, [&](auto nc) {
        deep_long_sorted_kernel<decltype(nc)::value>
            <<<parts, kDeepPassThreads, 0, s>>>(b, pv, fv, lists);
    });
    FPC_CUDA_CHECK_LAUNCH(deep_long_sorted_kernel);
}

void launch_fpc(int ncol, unsigned tiles, cudaStream_t s, const BandView& b, const PassView& pv,
                const FpcPartials& part)
{
    with_colours(ncol, [&](auto nc) {
        fpc_kernel<decltype(nc)::value><<<tiles, kTileThreads, 0, s>>>(b, pv, part);
    });
    FPC_CUDA_CHECK_LAUNCH(fpc_kernel);
    const unsigned blocks = grid(tiles);
    with_colours(ncol, [&](auto nc) {
        fpc_fixup_kernel<decltype(nc)::value><<<blocks, 256, 0, s>>>(b, pv, part, tiles);
    });
    FPC_CUDA_CHECK_LAUNCH(fpc_fixup_kernel);
}

/// One named NVTX range per public entry (STYLE 7).
struct Range {
    explicit Range(const char* name) { nvtxRangePushA(name); }
    ~Range() { nvtxRangePop(); }
};

} // namespace
} // namespace detail

using namespace detail;

std::ostream& operator<<(std::ostream& os, const GpuSchedulePolicy& policy)
{
    return os << "GpuSchedulePolicy{pixel_max_mean=" << policy.pixel_max_mean
              << ", unsorted_pixel_max_mean=" << policy.unsorted_pixel_max_mean
              << ", pixel_max_depth=" << policy.pixel_max_depth
              << ", pixel_min_pixels=" << policy.pixel_min_pixels
              << ", one_pass_max_mean=" << policy.one_pass_max_mean
              << ", classify_max_mean=" << policy.classify_max_mean
              << ", unsorted_walk_min_mean=" << policy.unsorted_walk_min_mean
              << ", unsorted_walk_max_mean=" << policy.unsorted_walk_max_mean
              << ", warp_pixel_min_mean=" << policy.warp_pixel_min_mean
              << ", warp_pixel_min_pixels=" << policy.warp_pixel_min_pixels
              << ", warp_pixel_max_pixels=" << policy.warp_pixel_max_pixels
              << ", warp_pixel_max_depth_share=" << policy.warp_pixel_max_depth_share
              << ", deep_one_pass=" << policy.deep_one_pass
              << ", deep_rest_max_pixels=" << policy.deep_rest_max_pixels
              << ", deep_sort_max_mean=" << policy.deep_sort_max_mean
              << ", deep_pass_min_mean=" << policy.deep_pass_min_mean
              << ", deep_block_min_mean=" << policy.deep_block_min_mean
              << ", deep_block_max_depth_share=" << policy.deep_block_max_depth_share
              << ", unsorted_one_pass_max_mean=" << policy.unsorted_one_pass_max_mean
              << ", thread_pixel_max_depth_share=" << policy.thread_pixel_max_depth_share
              << ", small_one_pass_max_mean=" << policy.small_one_pass_max_mean
              << ", small_one_pass_max_pixels=" << policy.small_one_pass_max_pixels << "}";
}

std::ostream& operator<<(std::ostream& os, const GpuRunStats& s)
{
    return os << "pixels=" << s.pixels << " nonempty=" << s.nonempty_pixels
              << " samples=" << s.samples << " max_depth=" << s.max_depth
              << " unsorted=" << s.unsorted_pixels << "/" << s.unsorted_samples
              << " general=" << s.general_pixels << "/" << s.general_samples
              << " one_pass=" << s.one_pass_pixels << " (sorted " << s.one_pass_sorted << ")"
              << " long_walked=" << s.long_walked << " ppc_lanes=" << s.ppc_lanes
              << " sort_composited=" << s.sort_composited << " (finished " << s.sort_finished
              << ") schedule=" << to_string(s.schedule);
}

struct Flattener::Impl {
    cudaStream_t stream = nullptr;
    DeviceBuffer input;
    DeviceBuffer output;
    DeviceBuffer work;
    DevStats* h_stats = nullptr; // pinned
    cudaEvent_t stats_copied = nullptr;

    // The uploaded chunk.
    std::vector<Channel> channels;
    InputBuffers buf;
    int z = -1, zback = -1;
    int width = 0, xmin = 0, y0 = 0, y1 = -1;
    int npix = 0;
    uint32_t nsamp = 0;
    int sms = 1;
    unsigned stats_blocks = 1024; ///< grid of the stats kernels: as many blocks as run at once
    size_t max_shared = 0;        ///< the most shared memory a block may take (opt-in)

    // The last run.
    ChannelPlan plan;
    OutputBuffers obuf;
    GpuRunStats stats;

    Impl()
    {
        if (usable_device_count() <= 0)
            throw Error(ErrorCode::NoDevice,
                        "CUDA flatten: no usable CUDA device (" + device_status() + ")");
        FPC_CUDA_CHECK(cudaStreamCreateWithFlags(&stream, cudaStreamNonBlocking));
        FPC_CUDA_CHECK(cudaMallocHost(&h_stats, sizeof(DevStats)));
        FPC_CUDA_CHECK(cudaEventCreateWithFlags(&stats_copied, cudaEventDisableTiming));
        int device = 0;
        FPC_CUDA_CHECK(cudaGetDevice(&device));
        FPC_CUDA_CHECK(cudaDeviceGetAttribute(&sms, cudaDevAttrMultiProcessorCount, device));
        sms = std::max(1, sms);
        max_shared = max_shared_per_block();
        stats_blocks = unsigned(sms * std::min(resident_blocks(stats_kernel<false>, kStatsThreads),
                                               resident_blocks(stats_kernel<true>, kStatsThreads)));
    }
    ~Impl()
    {
        if (stream)
            cudaStreamSynchronize(stream);
        if (stats_copied)
            cudaEventDestroy(stats_copied);
        if (h_stats)
            cudaFreeHost(h_stats);
        if (stream)
            cudaStreamDestroy(stream);
    }

    BandView band() const
    {
        BandView b;
        b.npix = npix;
        b.nsamp = nsamp;
        b.off = buf.off;
        b.z = z >= 0 ? buf.floats[z] : buf.zero_z;
        b.zback = zback >= 0 ? buf.floats[zback] : nullptr;
        b.flags = buf.flags;
        b.order = buf.order;
        b.tile_first = buf.tile_first;
        b.tile_last = buf.tile_last;
        return b;
    }

    float* out_f(int output) const { return reinterpret_cast<float*>(obuf.out[output]); }

    /// The buffer of a pass's alpha_out: an output, the coverage scratch, or none.
    float* coverage_or_output(int alpha_out) const
    {
        if (alpha_out == ChannelPlan::kCoverageScratch)
            return obuf.coverage_scratch;
        return alpha_out >= 0 ? out_f(alpha_out) : nullptr;
    }

    std::vector<PassView> pass_views() const
    {
        std::vector<PassView> views;
        for (const ChannelPlan::Pass& p : plan.passes) {
            PassView v;
            v.alpha = buf.floats[p.alpha];
            v.alpha_out = coverage_or_output(p.alpha_out);
            v.ncol = p.ncol;
            for (int k = 0; k < p.ncol; ++k) {
                v.col[k] = p.col[k] == ChannelPlan::kPremultipliedDepth ? obuf.premultiplied_depth
                                                                        : buf.floats[p.col[k]];
                v.col_out[k] = out_f(p.col_out[k]);
            }
            v.depth_col = p.depth_col;
            views.push_back(v);
        }
        return views;
    }

    /// Carves this run's output buffers and uploads its small tables: the passes over them and
    /// the finish kernel's view.
    FinishView prepare_outputs(std::vector<PassView>& passes)
    {
        Layout sizing;
        output_layout(sizing, plan, npix, nsamp);
        Layout carving(output.reserve(sizing.size(), stream));
        obuf = output_layout(carving, plan, npix, nsamp);
        passes = pass_views();

        std::vector<float*> composited;
        for (const PassView& v : passes) {
            if (v.alpha_out)
                composited.push_back(v.alpha_out);
            for (int k = 0; k < v.ncol; ++k)
                composited.push_back(v.col_out[k]);
        }
        std::vector<SelectedView> selected;
        for (const ChannelPlan::Selected& s : plan.selected) {
            SelectedView v;
            if (channels[s.in].type == PixelType::Uint) {
                v.in_u = buf.uints[s.in];
                v.out_u = obuf.out[s.out];
            } else {
                v.in_f = buf.floats[s.in];
                v.out_f = out_f(s.out);
            }
            v.policy = s.policy == ChannelPolicy::Min   ? SelectedView::Min
                       : s.policy == ChannelPolicy::Max ? SelectedView::Max
                                                        : SelectedView::Front;
            v.back = s.back;
            v.depth = s.depth;
            selected.push_back(v);
        }
        // Pageable sources: cudaMemcpyAsync returns once it has staged them.
        if (!composited.empty())
            FPC_CUDA_CHECK(cudaMemcpyAsync(obuf.composited, composited.data(),
                                           composited.size() * sizeof(float*),
                                           cudaMemcpyHostToDevice, stream));
        if (!selected.empty())
            FPC_CUDA_CHECK(cudaMemcpyAsync(obuf.selected, selected.data(),
                                           selected.size() * sizeof(SelectedView),
                                           cudaMemcpyHostToDevice, stream));
        FinishView fv;
        fv.alphas = buf.alpha_ptrs;
        fv.alpha_count = int(plan.alphas.size());
        fv.composited = obuf.composited;
        fv.composited_count = int(composited.size());
        fv.selected = obuf.selected;
        fv.selected_count = int(selected.size());
        fv.z_out = plan.z_out >= 0 ? out_f(plan.z_out) : nullptr;
        fv.zback_out = plan.zback_out >= 0 ? out_f(plan.zback_out) : nullptr;
        fv.depth_mode = plan.z_mode == ZMode::Opaque     ? kDepthOpaque
                        : plan.z_mode == ZMode::Range    ? kDepthRange
                        : plan.z_mode == ZMode::Filtered ? kDepthFiltered
                                                         : kDepthFront;
        if (plan.coverage >= 0)
            fv.coverage = buf.floats[plan.coverage];
        fv.coverage_out = coverage_or_output(plan.coverage_out);
        fv.inverse_depth = plan.inverse_depth;
        fv.empty_depth = plan.empty_depth;
        return fv;
    }

    /// Queues the copy of the band's statistics into h_stats. wait_for_stats() waits for that
    /// copy alone: kernels queued after it run on while the host reads.
    void copy_stats()
    {
        FPC_CUDA_CHECK(
            cudaMemcpyAsync(h_stats, buf.stats, sizeof(DevStats), cudaMemcpyDeviceToHost, stream));
        FPC_CUDA_CHECK(cudaEventRecord(stats_copied, stream));
    }
    void wait_for_stats() { FPC_CUDA_CHECK(cudaEventSynchronize(stats_copied)); }
    void read_stats()
    {
        copy_stats();
        wait_for_stats();
    }
};

Flattener::Flattener() : m_impl(std::make_unique<Impl>()) {}
Flattener::~Flattener() = default;

const GpuRunStats& Flattener::stats() const
{
    return m_impl->stats;
}

void Flattener::synchronize()
{
    FPC_CUDA_CHECK(cudaStreamSynchronize(m_impl->stream));
}

void Flattener::upload(const DeepImage& src, int y0, int y1)
{
    Range range("fpc::cuda::Flattener::upload");
    Impl& m = *m_impl;
    const Box2i& dw = src.data_window();
    if (y0 < dw.ymin || y1 > dw.ymax || y1 < y0 - 1)
        throw Error(ErrorCode::InvalidArgument, "CUDA flatten: rows " + std::to_string(y0) + ".." +
                                                    std::to_string(y1) +
                                                    " are outside the data window");
    const int width = dw.width();
    const int64_t p0 = int64_t(y0 - dw.ymin) * width;
    const int64_t p1 = int64_t(y1 - dw.ymin + 1) * width;
    const int64_t npix = p1 - p0;
    const uint64_t base = npix > 0 ? src.offsets()[p0] : 0;
    const uint64_t nsamp = npix > 0 ? src.offsets()[p1] - base : 0;
    if (npix > kMaxPixels || nsamp > kMaxSamples)
        throw Error(ErrorCode::OutOfMemory,
                    "CUDA flatten: rows " + std::to_string(y0) + ".." + std::to_string(y1) +
                        " hold " + std::to_string(nsamp) + " samples in " + std::to_string(npix) +
                        " pixels, more than one pass of the CUDA backend takes");

    m.channels = src.channels();
    m.z = find_role(m.channels, ChannelRole::Z);
    m.zback = find_role(m.channels, ChannelRole::ZBack);
    m.width = width;
    m.xmin = dw.xmin;
    m.y0 = y0;
    m.y1 = y1;
    m.npix = int(npix);
    m.nsamp = uint32_t(nsamp);

    Layout sizing;
    input_layout(sizing, m.channels, m.npix, m.nsamp);
    void* base_ptr = m.input.reserve(sizing.size(), m.stream);
    Layout carving(base_ptr);
    m.buf = input_layout(carving, m.channels, m.npix, m.nsamp);

    if (npix == 0)
        return;
    cudaStream_t s = m.stream;
    FPC_CUDA_CHECK(cudaMemcpyAsync(m.buf.off64, src.offsets() + p0,
                                   size_t(npix + 1) * sizeof(uint64_t), cudaMemcpyHostToDevice, s));
    offsets_kernel<<<grid(uint64_t(npix) + 1), 256, 0, s>>>(m.buf.off64, m.buf.off, int(npix + 1));
    FPC_CUDA_CHECK_LAUNCH(offsets_kernel);
    if (nsamp > 0) {
        for (size_t c = 0; c < m.channels.size(); ++c) {
            if (m.buf.floats[c])
                FPC_CUDA_CHECK(cudaMemcpyAsync(m.buf.floats[c], src.floats(int(c)) + base,
                                               nsamp * sizeof(float), cudaMemcpyHostToDevice, s));
            else
                FPC_CUDA_CHECK(cudaMemcpyAsync(m.buf.uints[c], src.uints(int(c)) + base,
                                               nsamp * sizeof(uint32_t), cudaMemcpyHostToDevice,
                                               s));
        }
        if (m.buf.zero_z)
            FPC_CUDA_CHECK(cudaMemsetAsync(m.buf.zero_z, 0, nsamp * sizeof(float), s));
    }
    std::vector<const float*> alphas;
    for (size_t c = 0; c < m.channels.size(); ++c)
        if (m.channels[c].role == ChannelRole::Alpha)
            alphas.push_back(m.buf.floats[c]);
    // Pageable source: cudaMemcpyAsync returns once it has staged it, so the vector may go.
    if (!alphas.empty())
        FPC_CUDA_CHECK(cudaMemcpyAsync(m.buf.alpha_ptrs, alphas.data(),
                                       alphas.size() * sizeof(void*), cudaMemcpyHostToDevice, s));
}

void Flattener::run(const FlattenOptions& options, const GpuSchedulePolicy& policy)
{
    Range range("fpc::cuda::Flattener::run");
    Impl& m = *m_impl;
    cudaStream_t s = m.stream;
    GpuRunStats& st = m.stats;
    st = GpuRunStats{};
    st.pixels = m.npix;
    st.samples = m.nsamp;
    st.schedule = options.schedule == Schedule::Auto ? Schedule::Pixel : options.schedule;
    m.plan = plan_channels(m.channels, options);
    if (m.npix == 0)
        return;
    const BandView b = m.band();
    // Shallow chunks under the fused PPC's conditions take the one pass, which finishes most of
    // their pixels (and marks and classifies all of them when it leaves some); other shallow ones
    // are classified pixel by pixel in the statistics pass, which writes every pixel's flags.
    // Deeper ones sample-parallel in tiles, or'ing into cleared flags.
    const bool classify_pixels =
        m.nsamp > 0 && double(m.nsamp) <= policy.classify_max_mean * double(m.npix);
    FPC_CUDA_CHECK(cudaMemsetAsync(m.buf.stats, 0, sizeof(DevStats), s));

    std::vector<PassView> passes;
    FinishView fv = m.prepare_outputs(passes);
    const bool one_front_pass = passes.size() == 1 && m.plan.defaults;
    const bool one_pass_conditions =
        m.nsamp > 0 && one_front_pass && options.schedule != Schedule::Fragment;
    const double chunk_mean = double(m.nsamp) / double(m.npix);
    bool one_pass = one_pass_conditions && policy.shallow_pass(uint64_t(m.npix), chunk_mean);
    const bool deep_pass_conditions = one_pass_conditions && !one_pass;
    const bool deep_pass = deep_pass_conditions && policy.deep_pass(uint64_t(m.npix), chunk_mean);
    const bool deep_block =
        deep_pass_conditions && !deep_pass && policy.deep_block(uint64_t(m.npix), chunk_mean);
    if (!one_pass && !classify_pixels && !deep_pass && !deep_block)
        FPC_CUDA_CHECK(cudaMemsetAsync(m.buf.flags, 0, size_t(m.npix) * sizeof(uint32_t), s));
    bool fused_front = false; // the PPC pass (or the one pass) also wrote Z, ids and empty pixels
    uint64_t general_pixels = 0;
    if (m.nsamp > 0) {
        if (m.plan.filtered) {
            premultiply_depth_kernel<<<grid(m.nsamp), 256, 0, s>>>(b, m.buf.floats[m.plan.coverage],
                                                                   m.obuf.premultiplied_depth);
            FPC_CUDA_CHECK_LAUNCH(premultiply_depth_kernel);
        }
        const unsigned tiles = unsigned((uint64_t(m.nsamp) + kTile - 1) / kTile);
        const unsigned stats_grid = std::min(grid(uint64_t(m.npix), kStatsThreads), m.stats_blocks);
        bool tiles_mapped = false; // the tiled kernels need the tile map
        auto map_tiles = [&] {
            if (tiles_mapped)
                return;
            tile_map_kernel<<<grid(uint64_t(m.npix)), 256, 0, s>>>(b);
            FPC_CUDA_CHECK_LAUNCH(tile_map_kernel);
            tiles_mapped = true;
        };
        auto run_one_pass = [&] {
            launch_shallow(passes[0].ncol, m.sms, s, b, passes[0], fv, m.buf.stats, m.buf.lists);
            m.read_stats();
            if (m.h_stats->done_pixels < m.h_stats->nonempty) { // pixels left: mark and classify
                FPC_CUDA_CHECK(cudaMemsetAsync(m.buf.stats, 0, sizeof(DevStats), s));
                launch_shallow<0, true>(m.sms, s, b, passes[0], fv, m.buf.stats, m.buf.lists);
                m.read_stats();
            }
        };
        if (one_pass) {
            run_one_pass();
        } else if (deep_pass) {
            launch_deep_pass(passes[0].ncol, m.sms, s, b, passes[0], fv, m.buf.stats, m.buf.lists,
                             policy.deep_pass_max_depth(uint64_t(m.nsamp)),
                             double(m.nsamp) <= policy.deep_sort_max_mean * double(m.npix));
            m.read_stats();
        } else if (deep_block) {
            launch_deep_block(passes[0].ncol, m.sms, s, b, passes[0], fv, m.buf.stats, m.buf.lists,
                              policy.deep_block_max_depth(uint64_t(m.nsamp)));
            m.read_stats();
        } else {
            if (classify_pixels) {
                stats_kernel<true>
                    <<<stats_grid, kStatsThreads, 0, s>>>(b, m.buf.stats, m.buf.lists, 0);
            } else {
                map_tiles();
                classify_kernel<<<tiles, kTileThreads, 0, s>>>(b, 0);
                FPC_CUDA_CHECK_LAUNCH(classify_kernel);
                stats_kernel<false>
                    <<<stats_grid, kStatsThreads, 0, s>>>(b, m.buf.stats, m.buf.lists, 0);
            }
            FPC_CUDA_CHECK_LAUNCH(stats_kernel);
            m.read_stats();
            // A mostly unsorted chunk the one pass can take: its warps sort the pixels together
            // in the read that composites them. It counts the statistics afresh.
            if (one_pass_conditions && chunk_mean <= policy.unsorted_one_pass_max_mean &&
                2 * m.h_stats->unsorted_samples >= m.nsamp) {
                FPC_CUDA_CHECK(cudaMemsetAsync(m.buf.stats, 0, sizeof(DevStats), s));
                one_pass = true;
                run_one_pass();
            }
        }
        if (m.h_stats->deep_long_walked > 0) { // the pixels the deep passes listed to walk
            launch_deep_long(passes[0].ncol, s, b, passes[0], fv, m.buf.stats, m.buf.lists,
                             uint32_t(m.h_stats->deep_long_parts));
            m.read_stats();
        }
        DevStats h = *m.h_stats;
        st.nonempty_pixels = int64_t(h.nonempty);
        st.max_depth = uint32_t(h.max_depth);
        st.unsorted_pixels = int64_t(h.unsorted_pixels);
        st.unsorted_samples = h.unsorted_samples;
        st.one_pass_pixels = int64_t(h.done_pixels);
        st.one_pass_sorted = int64_t(h.done_unsorted);
        st.long_walked = int64_t(h.deep_long_walked);
        // What the one pass left: pixels the passes below composite.
        const uint64_t rest_pixels = h.nonempty - h.done_pixels;
        const uint64_t rest_samples = m.nsamp - h.done_samples;

        // After a sort, the general pixels are counted again (ties found in depth order);
        // until those counts are read, h's (the other pixels' general ones) are a lower bound.
        bool general_pending = false;
        // Under the one pass's conditions the unsorted pixels of up to kBlockSortMax samples are
        // composited where they are sorted (sort_composite_pvt.cuh), unless the deep passes
        // listed long pixels, which deep_long_sorted_kernel may composite after the sorts.
        const bool sort_composites = one_pass_conditions && h.deep_long_left == 0;
        uint64_t sort_composited = 0; // pixels given to those sorts (a few may be left)
        if (h.unsorted_pixels > 0) {
            SortPlan sp;
            sp.rank_pixels = h.rank_unsorted;
            for (int bin = 0; bin < kSortBins; ++bin) {
                sp.bin_count[bin] = h.bin_count[bin];
                sp.bin_list[bin] = m.buf.lists.list[bin];
            }
            sp.big_samples = h.big_samples;
            // The block-sorted bins, when their sorts composite; a device whose blocks hold less
            // shared memory (99 KiB on sm_86 and sm_89, where the largest bins stage 108-176)
            // leaves those to the band sorts.
            SortPlan composited;
            if (sort_composites)
                with_colours(passes[0].ncol, [&](auto nc) {
                    sort_composited = take_rank_and_warp_bins(sp, composited);
                    sort_composited += take_sort_composite_bins<decltype(nc)::value>(
                        sp, composited, b.zback != nullptr, m.max_shared);
                });
            void* ws = m.work.reserve(sort_workspace_bytes(b, sp), s);
            map_tiles();
            run_sort(b, sp, ws, s);
            if (sort_composited > 0)
                with_colours(passes[0].ncol, [&](auto nc) {
                    constexpr int kNc = decltype(nc)::value;
                    if (composited.rank_pixels > 0)
                        rank_composite<kNc>(b, passes[0], fv, s);
                    sort_composite_warp_bins<kNc>(b, composited, passes[0], fv, s);
                    sort_composite_block_bins<kNc>(b, composited, passes[0], fv, s);
                });
            classify_kernel<<<tiles, kTileThreads, 0, s>>>(b, 1);
            FPC_CUDA_CHECK_LAUNCH(classify_kernel);
            // The general and the finished pixels, counted again (the finished ones for the
            // run's statistics only).
            static_assert(offsetof(DevStats, done_unsorted) - offsetof(DevStats, general_pixels) ==
                              4 * sizeof(unsigned long long),
                          "the general and the finished counts are five fields in a row");
            FPC_CUDA_CHECK(cudaMemsetAsync(&m.buf.stats->general_pixels, 0,
                                           5 * sizeof(unsigned long long), s));
            stats_kernel<false>
                <<<stats_grid, kStatsThreads, 0, s>>>(b, m.buf.stats, m.buf.lists, 1);
            FPC_CUDA_CHECK_LAUNCH(stats_kernel);
            // Only the general path needs these counts: read them while the composite runs.
            m.copy_stats();
            general_pending = true;
        }

        // When those sorts took every unsorted pixel, the passes below composite the sorted
        // ones (and the few of those the sorts leave: volumes, shared depths, NaNs).
        const bool sorts_take_unsorted =
            sort_composited > 0 && sort_composited == h.unsorted_pixels;
        const bool sorts_took_most = sorts_take_unsorted && 2 * h.unsorted_samples >= rest_samples;
        const uint64_t left_pixels = rest_pixels - (sorts_take_unsorted ? sort_composited : 0);
        const uint64_t left_samples = rest_samples - (sorts_take_unsorted ? h.unsorted_samples : 0);
        const uint64_t left_unsorted_samples = sorts_take_unsorted ? 0 : h.unsorted_samples;
        const double mean = left_pixels ? double(left_samples) / double(left_pixels) : 0.0;
        const bool mostly_unsorted = 2 * left_unsorted_samples >= left_samples;
        // When a one pass or those sorts (having taken most of the samples) leave few pixels,
        // PPC takes them (reading them through their order), where FPC would read the whole
        // chunk: each a warp in chunks of the size that gets a warp per pixel, else a thread
        // (PPC's lanes per pixel are launched for the finished pixels too), unless the longest
        // is past the bound for either (then FPC).
        const bool few_left = (one_pass || deep_pass || sorts_took_most) &&
                              left_pixels <= policy.deep_rest_max_pixels;
        const bool warp_each_left = few_left && policy.warp_pixel_window(uint64_t(m.npix));
        const uint32_t few_left_max_depth = warp_each_left
                                                ? policy.deep_pass_max_depth(uint64_t(m.nsamp))
                                                : policy.thread_pixel_max_depth(uint64_t(m.nsamp));
        // When the pixels left are all listed ones that deep_long_kernel left or did not walk
        // (unsorted ones now sorted, general ones the general path's), deep_long_sorted_kernel's
        // blocks composite them, through the order.
        const bool long_left = h.deep_long_left > 0 && rest_pixels == h.deep_long_left;
        // When every pixel left to composite was one of those sorts', PPC (a thread per pixel)
        // finishes what they left: the empty pixels and those of NaN depths.
        const bool sorts_composited_all =
            sorts_take_unsorted && left_pixels == uint64_t(h.general_pixels);
        st.sort_composited = int64_t(sort_composited);
        Schedule schedule = options.schedule;
        if (schedule == Schedule::Auto && rest_pixels == 0) {
            schedule = Schedule::Pixel; // the one pass was pixel-parallel
        } else if (schedule == Schedule::Auto && sorts_composited_all) {
            schedule = Schedule::Pixel;
        } else if (schedule == Schedule::Auto && long_left) {
            schedule = Schedule::Pixel;
        } else if (schedule == Schedule::Auto && few_left) {
            schedule = h.max_depth <= few_left_max_depth ? Schedule::Pixel : Schedule::Fragment;
        } else if (schedule == Schedule::Auto) {
            schedule = policy.pick(uint64_t(m.npix), left_pixels, mean, uint32_t(h.max_depth),
                                   mostly_unsorted);
        }
        st.schedule = schedule;
        const uint32_t group_lanes =
            few_left && !warp_each_left ? 1u : ppc_group_lanes(mean, mostly_unsorted);
        const PpcForm form =
            sorts_composited_all
                ? PpcForm::Direct
                : ppc_form(b, group_lanes, h.unsorted_pixels > 0,
                           warp_each_left ||
                               policy.warp_per_pixel(uint64_t(m.npix), mean, mostly_unsorted));

        // Simple pixels: the paper's two schedules.
        if (rest_pixels == 0) {
            fused_front = one_pass || deep_pass || deep_block; // the one pass finished them all
        } else if (schedule == Schedule::Pixel && long_left) {
            launch_deep_long_sorted(passes[0].ncol, s, b, passes[0], fv, m.buf.lists,
                                    uint32_t(h.deep_long_parts));
            fused_front = true;
        } else if (schedule == Schedule::Pixel && one_front_pass) {
            launch_ppc<true>(form, passes[0].ncol, s, b, passes[0], fv);
            st.ppc_lanes = ppc_lanes(form);
            fused_front = true;
        } else if (uint64_t(h.general_pixels) < rest_pixels) {
            // After a sort this is the lower bound (above): a band whose every remaining pixel
            // has ties once sorted runs these passes over pixels they then skip.
            for (const PassView& pv : passes) {
                if (schedule == Schedule::Pixel) {
                    launch_ppc<false>(form, pv.ncol, s, b, pv, fv);
                    st.ppc_lanes = ppc_lanes(form);
                } else {
                    map_tiles();
                    launch_fpc(pv.ncol, tiles, s, b, pv, m.buf.partials);
                }
            }
        }
        if (general_pending) {
            m.wait_for_stats();
            h.general_pixels = m.h_stats->general_pixels;
            h.general_samples = m.h_stats->general_samples;
            st.sort_finished = int64_t(m.h_stats->done_pixels - h.done_pixels);
        }
        st.general_pixels = int64_t(h.general_pixels);
        st.general_samples = h.general_samples;
        general_pixels = h.general_pixels;
        // General pixels: always fragment-parallel.
        if (h.general_pixels > 0) {
            GeneralPlan gp;
            gp.npix = m.npix;
            gp.pixels = uint32_t(h.general_pixels);
            gp.samples = uint32_t(h.general_samples);
            gp.filtered_depth = m.plan.filtered;
            void* ws = m.work.reserve(general_workspace_bytes(gp), s);
            run_general(b, gp, passes.data(), int(passes.size()), ws, s);
        }
    }
    // Front depth, policies, depth mode and empty pixels, unless the fused PPC pass did them all.
    if (!fused_front || general_pixels > 0) {
        fv.general_only = fused_front;
        finish_kernel<<<grid(uint64_t(m.npix)), 256, 0, s>>>(b, fv);
        FPC_CUDA_CHECK_LAUNCH(finish_kernel);
    }
    if (m.plan.matrix_out[0] != ChannelPlan::kNone) {
        MatrixView mv;
        for (int k = 0; k < 3; ++k)
            mv.out[k] = m.out_f(m.plan.matrix_out[k]);
        std::copy(m.plan.matrix, m.plan.matrix + 9, mv.m);
        colour_matrix_kernel<<<grid(uint64_t(m.npix)), 256, 0, s>>>(mv, m.npix);
        FPC_CUDA_CHECK_LAUNCH(colour_matrix_kernel);
    }
}

void Flattener::download(FlatImage& dst)
{
    Range range("fpc::cuda::Flattener::download");
    Impl& m = *m_impl;
    if (m.npix > 0) {
        const Box2i& dw = dst.data_window();
        const int rows = m.y1 - m.y0 + 1;
        const size_t row_bytes = size_t(m.width) * sizeof(uint32_t);
        for (size_t o = 0; o < m.plan.outputs.size(); ++o) {
            const Channel& ch = m.plan.outputs[o];
            const int dc = dst.find_channel(ch.name);
            const bool uint_channel = ch.type == PixelType::Uint;
            if (dc < 0 || (dst.channels()[dc].type == PixelType::Uint) != uint_channel)
                throw Error(ErrorCode::InvalidArgument,
                            "CUDA flatten: the flat image has no " +
                                std::string(uint_channel ? "UINT" : "float") + " channel \"" +
                                ch.name + "\" (make it with make_flat_image)");
            void* host = uint_channel ? static_cast<void*>(dst.uints(dc))
                                      : static_cast<void*>(dst.floats(dc));
            // The chunk's first pixel sits at the source data window's xmin on row y0.
            const int64_t first = int64_t(m.y0 - dw.ymin) * dw.width() + (m.xmin - dw.xmin);
            char* to = static_cast<char*>(host) + first * int64_t(sizeof(uint32_t));
            FPC_CUDA_CHECK(cudaMemcpy2DAsync(to, size_t(dw.width()) * sizeof(uint32_t),
                                             m.obuf.out[o], row_bytes, row_bytes, size_t(rows),
                                             cudaMemcpyDeviceToHost, m.stream));
        }
    }
    FPC_CUDA_CHECK(cudaStreamSynchronize(m.stream));
}

void Flattener::copy_output(int output, void* device_dst)
{
    Impl& m = *m_impl;
    if (m.npix > 0)
        FPC_CUDA_CHECK(cudaMemcpyAsync(device_dst, m.obuf.out[size_t(output)],
                                       size_t(m.npix) * sizeof(uint32_t), cudaMemcpyDeviceToDevice,
                                       m.stream));
}

Flattener::OutputPlanes Flattener::output_planes() const
{
    const Impl& m = *m_impl;
    OutputPlanes planes;
    planes.pixels = m.npix;
    if (m.npix == 0 || m.obuf.out.empty()) // run() carves no outputs for an empty chunk
        return planes;
    planes.base = m.obuf.out[0];
    // output_layout carves the outputs first, one after another: one stride apart.
    planes.plane_stride = m.obuf.out.size() > 1 ? m.obuf.out[1] - m.obuf.out[0] : m.npix;
    for (size_t o = 0; o < m.obuf.out.size(); ++o)
        if (m.obuf.out[o] != planes.base + int64_t(o) * planes.plane_stride)
            throw Error(ErrorCode::Device, "CUDA flatten: the outputs are not evenly spaced");
    return planes;
}

Flattener& thread_flattener()
{
    thread_local Flattener flattener;
    return flattener;
}

int chunk_last_row(const DeepImage& src, int y, uint64_t max_samples)
{
    const Box2i& dw = src.data_window();
    const int width = dw.width();
    const uint64_t* off = src.offsets();
    const int64_t p0 = int64_t(y - dw.ymin) * width;
    int y1 = y;
    while (y1 < dw.ymax) {
        const int64_t p1 = int64_t(y1 + 2 - dw.ymin) * width;
        if (p1 - p0 > Flattener::kMaxPixels || off[p1] - off[p0] > max_samples)
            break;
        ++y1;
    }
    return y1;
}

void flatten(FlatImage& dst, const DeepImage& src, const FlattenOptions& options)
{
    Range range("fpc::cuda::flatten");
    if (!dst.data_window().contains(src.data_window()))
        throw Error(ErrorCode::InvalidArgument,
                    "flatten: the flat image's data window does not contain the deep image's");
    // Throws for a colour channel without alpha or a rule that cannot apply, before any work.
    const ChannelPlan plan = plan_channels(src.channels(), options);
    for (const Channel& ch : plan.outputs)
        if (dst.find_channel(ch.name) < 0)
            throw Error(ErrorCode::InvalidArgument, "flatten: the flat image has no channel \"" +
                                                        ch.name +
                                                        "\" (make it with make_flat_image)");
    const Box2i& dw = src.data_window();
    if (dw.empty())
        return;
    Flattener& f = thread_flattener();
    for (int y = dw.ymin; y <= dw.ymax;) {
        const int y1 = chunk_last_row(src, y);
        f.upload(src, y, y1);
        f.run(options);
        f.download(dst);
        y = y1 + 1;
    }
}

} // namespace cuda
FPC_NAMESPACE_END
