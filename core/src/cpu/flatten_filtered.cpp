// fpc::flatten_filtered: the paper's merged composite-and-filter where the kernel's footprints
// do not overlap, composite-then-resample otherwise (resample.h); on the GPU when the backend
// resolves to CUDA (cuda/resample_cuda.h, which has its own merged form).
//
// Merged form: every fragment f of input pixel s gets the weight kappa_s * W_f, where W_f is its
// composite weight (the paper's T_f: cpu::simple_sums; generalised to volumes and coincident
// depths: cpu::general_weights) and kappa_s the filter weight of s in its one output pixel;
// each output pixel is then one sum over all the fragments of all its input pixels. No
// full-resolution flat image is made.
#include "cpu/band_access_pvt.h"
#include "cpu/colour_matrix_pvt.h"
#include "cpu/pixel_composite_pvt.h"
#include "flatten_layout_pvt.h"
#include "resample_plan_pvt.h"

#include <fpc/flatten.h>
#include <fpc/resample.h>

#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#if FPC_HAVE_CUDA
#include "cuda/resample_cuda.h"
#endif

#include <cmath>
#include <limits>

FPC_NAMESPACE_BEGIN
namespace {

/// Whether the CPU takes its merged form (the backend is the CPU's).
bool cpu_merges(const detail::ResamplePlan& plan, const Box2i& input_data,
                const ResampleOptions& options, const FlattenOptions& flatten_options)
{
    return !flatten_options.has_semantic_options() && !options.clamp && plan.filter.separable() &&
           detail::footprints_are_disjoint(plan.x, input_data.width()) &&
           detail::footprints_are_disjoint(plan.y, input_data.height());
}

/// One output pixel's sums over the fragments of its input pixels.
struct MergedPixel {
    std::vector<double> alpha;  ///< per alpha group
    std::vector<double> colour; ///< per FlattenLayout::colours entry
    float z = std::numeric_limits<float>::infinity();
    int64_t id_sample = -1; ///< the sample that gives the ids (resample.h's rule)
    float heaviest = 0.0f;  ///< without Z: the largest filter weight seen

    void reset()
    {
        std::fill(alpha.begin(), alpha.end(), 0.0);
        std::fill(colour.begin(), colour.end(), 0.0);
        z = std::numeric_limits<float>::infinity();
        id_sample = -1;
        heaviest = 0.0f;
    }
};

/// Adds input pixel p (-1: a tap outside the data window, an empty pixel) with filter weight
/// kappa to the output pixel's sums.
void add_input_pixel(const cpu::BandAccess& band, int64_t p, float kappa, MergedPixel& out,
                     cpu::PixelScratch& scratch)
{
    // Without Z the ids come from the heaviest input pixel, empty or not, as resample takes
    // them from the heaviest tap of the flat image.
    const bool heaviest = !band.z && std::fabs(kappa) > out.heaviest;
    if (heaviest) {
        out.heaviest = std::fabs(kappa);
        out.id_sample = -1;
    }
    const uint32_t n = p >= 0 ? band.samples(p) : 0u;
    const int64_t front = n > 0 ? cpu::front_sample(band, p, false) : -1;
    if (front < 0)
        return; // an empty pixel (or all alphas 0) composites to nothing (SPEC.md section 4)
    const uint64_t first = band.offsets[p];
    if (band.z && band.depth(first + uint64_t(front)) < out.z) {
        out.z = band.depth(first + uint64_t(front));
        out.id_sample = int64_t(first) + front;
    } else if (heaviest) {
        out.id_sample = int64_t(first) + front;
    }
    // Sorted point samples at distinct depths, the common case, composite in one pass as in
    // the plain flatten; the continuous formulation takes the others.
    const bool simple = cpu::is_simple_pixel(band, p);
    if (simple)
        cpu::simple_sums(band, p, scratch);
    else
        cpu::general_weights(band, p, scratch);
    for (int g = 0; g < band.groups(); ++g)
        out.alpha[size_t(g)] += double(kappa) * scratch.group_alpha[size_t(g)];
    for (size_t c = 0; c < band.colour.size(); ++c)
        out.colour[c] +=
            double(kappa) * (simple ? scratch.sums[c] : cpu::weighted_colour(band, p, c, scratch));
}

/// The merged form under the default policies and z mode, and `colour_matrix` if any: the
/// merged sums are linear in colour too, so the matrix commutes with them.
FlatImage flatten_merged(const DeepImage& src, const detail::ResamplePlan& plan,
                         const std::optional<ColourMatrix>& colour_matrix)
{
    FlatImage dst(plan.data_window, plan.display_window, flatten_channels(src.channels()));
    // The layout depends on the channels only; the band's own outputs are not used.
    FlatImage no_output(Box2i{}, Box2i{}, dst.channels());
    FlattenOptions options;
    options.colour_matrix = colour_matrix;
    const detail::FlattenLayout layout = detail::make_flatten_layout(
        DeepImage(Box2i{}, Box2i{}, src.channels()), no_output, options);
    std::vector<float> unused_midpoints, unused_coverage; // filtered z mode only
    const cpu::BandAccess band =
        cpu::make_band_access(src, no_output, layout, unused_midpoints, unused_coverage);
    const int src_width = src.data_window().width();
    const int out_width = plan.data_window.width();
    const int taps_x = plan.x.taps(), taps_y = plan.y.taps();
    tbb::parallel_for(0, plan.data_window.height(), [&](int oy) {
        cpu::PixelScratch scratch;
        MergedPixel pixel;
        pixel.alpha.resize(layout.groups.size());
        pixel.colour.resize(layout.colours.size());
        for (int ox = 0; ox < out_width; ++ox) {
            pixel.reset();
            for (int j = 0; j < taps_y; ++j) {
                const size_t ky = size_t(oy) * size_t(taps_y) + size_t(j);
                const int sy = plan.y.source[ky];
                const float wy = plan.y.weight[ky];
                for (int i = 0; wy != 0.0f && i < taps_x; ++i) {
                    const size_t kx = size_t(ox) * size_t(taps_x) + size_t(i);
                    const int sx = plan.x.source[kx];
                    if (plan.x.weight[kx] != 0.0f)
                        add_input_pixel(band,
                                        sx >= 0 && sy >= 0 ? int64_t(sy) * src_width + sx : -1,
                                        wy * plan.x.weight[kx], pixel, scratch);
                }
            }
            const int64_t d = int64_t(oy) * out_width + ox;
            for (size_t g = 0; g < layout.groups.size(); ++g)
                dst.floats(layout.groups[g].alpha_out)[d] = float(pixel.alpha[g]);
            for (size_t c = 0; c < layout.colours.size(); ++c)
                dst.floats(layout.colours[c].out)[d] = float(pixel.colour[c]);
            if (layout.z_out >= 0)
                dst.floats(layout.z_out)[d] = pixel.z;
            // Default options: the selected outputs are the ids, under the front policy.
            for (size_t k = 0; k < layout.selected.size(); ++k)
                dst.uints(layout.selected[k].out)[d] =
                    pixel.id_sample >= 0 ? band.selected[k].in_u[pixel.id_sample] : 0u;
        }
    });
    if (layout.matrix_out[0] >= 0)
        cpu::apply_colour_matrix(dst, dst.data_window(), layout.matrix_out, layout.matrix);
    return dst;
}

/// The fill and 1/z of `options` (flatten.h) on the filtered Z and ZBack outputs.
void finish_depths(FlatImage& image, const FlattenOptions& options)
{
    for (int c = 0; c < image.channel_count(); ++c) {
        const Channel& channel = image.channels()[size_t(c)];
        if (channel.role != ChannelRole::Z && channel.role != ChannelRole::ZBack)
            continue;
        float* depth = image.floats(c);
        for (int64_t p = 0; p < image.pixel_count(); ++p) {
            const bool none = depth[p] == std::numeric_limits<float>::infinity();
            const float z = none ? options.empty_depth : depth[p];
            depth[p] = options.inverse_depth ? 1.0f / z : z;
        }
    }
}

} // namespace

bool flatten_filtered_is_merged(const Box2i& input_data, const Box2i& input_display,
                                const ResampleOptions& options,
                                const FlattenOptions& flatten_options, const Exec& exec)
{
    const detail::ResamplePlan plan =
        detail::make_resample_plan(input_data, input_display, options);
    if (flatten_backend(flatten_options, exec.backend) == Backend::Cuda)
        return detail::merges_by_rows(plan, input_data);
    return cpu_merges(plan, input_data, options, flatten_options);
}

FlatImage flatten_filtered(const DeepImage& src, const ResampleOptions& options,
                           const FlattenOptions& flatten_options, const Exec& exec)
{
    const detail::ResamplePlan plan =
        detail::make_resample_plan(src.data_window(), src.display_window(), options);
    if (plan.filter.separable() && plan.data_window == src.data_window() &&
        plan.display_window == src.display_window() && detail::is_identity(plan.x) &&
        detail::is_identity(plan.y)) {
        // A box at the input resolution: the plain flatten, bit for bit (SPEC.md section 4).
        FlatImage flat = make_flat_image(src, flatten_options);
        flatten(flat, src, flatten_options, exec);
        return flat;
    }
#if FPC_HAVE_CUDA
    if (flatten_backend(flatten_options, exec.backend) == Backend::Cuda)
        return cuda::flatten_filtered(src, plan, options.clamp, flatten_options);
#endif
    // The merged form has the default channel policies and z mode only.
    if (!cpu_merges(plan, src.data_window(), options, flatten_options)) {
        // The front and back folds of resample need plain z and +inf for "no depth": a finite
        // fill would beat real depths, and the least 1/z is the farthest surface.
        FlattenOptions plain_depths = flatten_options;
        plain_depths.inverse_depth = false;
        plain_depths.empty_depth = std::numeric_limits<float>::infinity();
        FlatImage flat = make_flat_image(src, plain_depths);
        flatten(flat, src, plain_depths, exec);
        FlatImage dst = resample(flat, options, {Backend::Cpu, exec.threads});
        finish_depths(dst, flatten_options);
        return dst;
    }
    tbb::task_arena arena(exec.threads > 0 ? exec.threads : tbb::task_arena::automatic);
    FlatImage dst;
    arena.execute([&] { dst = flatten_merged(src, plan, flatten_options.colour_matrix); });
    return dst;
}

FPC_NAMESPACE_END
