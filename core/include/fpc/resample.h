// Resampling a flat image with a reconstruction filter (SPEC.md section 4, "Filter"), and the
// filtered flatten of a deep image.
//
// Rules, chosen so that resample() equals `oiiotool --resize` (OpenImageIO 2.4's
// ImageBufAlgo::resize) on colour and alpha:
// - Geometry lives in the display windows. With (fx, fw) the input display window's origin and
//   width and (gx, gw) the output's, output pixel x samples the input at
//   sx = fx + (x - gx + 0.5) * fw / gw, and likewise in y: the ratio of each axis is
//   r = gw / fw (2 enlarges, 0.5 shrinks). Each axis has its own ratio, so a change of pixel
//   aspect (see resampled_pixel_aspect) is a change of ratio on one axis.
// - The kernel is measured in output pixels: an input pixel whose centre is d input pixels from
//   sx weighs f(r * d). A kernel whose size the caller did not fix (Filter::explicit_size()
//   false) is widened to width * max(1, r) on each axis, so that enlarging interpolates instead
//   of leaving gaps; an explicit size is used as it is.
// - Every output pixel divides by the sum of the weights of its taps (per axis for separable
//   kernels, which run as two passes: rows, then columns). Taps outside the input's data window
//   read the input as OpenImageIO's clamp wrap does: the position is clamped to the input's
//   display window; a position that is then inside the data window reads that pixel, otherwise
//   an empty pixel (colour and alpha 0). So an image whose data window is its display window
//   repeats its edge pixels; pixels outside a smaller data window are empty.
// - Colour and alpha (and every other float channel of role Color or Alpha) are filtered alike,
//   alpha with the colour. Negative lobes are kept: values may leave [0, 1] unless `clamp`.
// - Z is not a colour: it takes the smallest Z of the taps that have a non-zero weight (the
//   front surface under the kernel), +inf when there is none; ZBack (written by some Z modes)
//   the largest of those taps' ZBacks below +inf (+inf, the flatten's default fill, marks a
//   pixel without depth), +inf when there is none. UINT ids take the value of the tap that gave Z,
//   0 when no tap has a Z below +inf (as the flatten writes for pixels without depth), or,
//   without a Z channel, of the tap with the largest weight. oiiotool blends Z and ids like
//   colours; compare them only where it does not matter.
// - The tap window is sized from the kernel's width on both axes, as OpenImageIO 2.4 sizes it:
//   a kernel taller than wide (a default-width kernel where y enlarges more than x) can lose
//   its outer rows, in both. For non-separable kernels with different ratios on the two axes
//   OpenImageIO 2.4 also walks its window misaligned, so only equal ratios line up with it.
// - Channels that flatten's policies gave front, min or max (channel_policy.h) are float
//   channels of role Color here and are filtered like colour; only Z, ZBack and ids are not.
#pragma once

#include <fpc/box.h>
#include <fpc/config.h>
#include <fpc/deep_image.h>
#include <fpc/exec.h>
#include <fpc/filter.h>
#include <fpc/flat_image.h>
#include <fpc/flatten.h>

#include <optional>
#include <string_view>

FPC_NAMESPACE_BEGIN

/// Options of resample() and flatten_filtered().
struct ResampleOptions {
    /// The kernel. Empty: blackman-harris when either axis enlarges, else lanczos3, at their
    /// default widths (what `oiiotool --resize` picks).
    std::optional<Filter> filter;
    /// The output display window. Empty: the input's (no change of size).
    Box2i display_window;
    /// The output data window. Empty: the input's data window carried into the new display
    /// window as oiiotool does: xmin = gx + floor((xmin_in - fx) * r) and
    /// width = ceil(width_in * r), likewise in y (see resampled_data_window).
    Box2i data_window;
    /// Limit every filtered value to the range of the input values under the kernel's non-zero
    /// taps (no overshoot from negative lobes; alpha stays in [0, 1]).
    bool clamp = false;
};

/// An output display window from a resolution: "WxH" (both > 0; one of them may be 0 to keep
/// the input's aspect: the other is rounded from it), "S%" (both axes) or "SX%xSY%". The origin
/// stays the input's. Sizes are rounded as oiiotool does (int(w * s + 0.5)). Throws
/// Error(InvalidArgument) naming the text when it is malformed or gives an empty window.
Box2i parse_resolution(std::string_view text, const Box2i& input_display);

/// The data window that resample() gives by default (ResampleOptions::data_window).
Box2i resampled_data_window(const Box2i& input_data, const Box2i& input_display,
                            const Box2i& output_display);

/// The pixel aspect ratio (width / height of a pixel) that keeps the picture's shape on screen
/// when an image of `input_aspect` is resampled from `input_display` to `output_display`:
/// - a uniform scale keeps `input_aspect` (a 2:1 anamorphic plate at 50% stays 2:1). A size
///   counts as uniform when one scale s gives both of its sides as parse_resolution rounds them,
///   int(fw * s + 0.5) == gw and int(fh * s + 0.5) == gh ("S%", "Wx0" and "0xH" always are):
///   the sides then differ from s * input by rounding to whole pixels, not by a new shape;
/// - any other size is a new pixel grid: input_aspect * (fw / gw) / (fh / gh), e.g. a 2:1
///   1024x858 desqueezed to 2048x858 gives 1.
/// Empty windows keep `input_aspect`. oiiotool 2.4 keeps the input's ratio in every case, so it
/// stretches the picture when the grid changes shape.
float resampled_pixel_aspect(float input_aspect, const Box2i& input_display,
                             const Box2i& output_display);

/// The kernel resample() uses for these images and options: the chosen filter, widened when
/// enlarging (rules above).
Filter resample_filter(const ResampleOptions& options, const Box2i& input_display,
                       const Box2i& output_display);

/// Resamples src (rules at the top of this header). The result has src's channels. Runs on the
/// CPU (oneTBB, Exec::threads) or, when Exec::backend resolves to Cuda, on the GPU (upload,
/// filter, download); the two agree to float rounding (sums in double on both). Deterministic
/// for a given input and backend. Throws Error(InvalidArgument) for an empty output display
/// window, Error(NoDevice) for Backend::Cuda without a usable device.
FlatImage resample(const FlatImage& src, const ResampleOptions& options, const Exec& exec = {});

/// Flattens src and resamples the result in one step: equal to
/// resample(flatten(src)), which is how it runs for wide kernels. When the kernel's footprints
/// do not overlap (each input pixel feeds at most one output pixel, e.g. a box at an integer
/// shrink ratio: a render at k times the final resolution flattened to the final size), it
/// uses the paper's merged form instead (where flatten_filtered_is_merged says so): the filter
/// weight is folded into each input pixel's composite and each output pixel is one weighted
/// sum over its input pixels, without a full-resolution flat image. Z and ids follow
/// resample's rules. Depths are filtered as plain z with +inf where a pixel has none;
/// FlattenOptions::empty_depth and inverse_depth then apply to the filtered Z and ZBack (a
/// pixel all of whose taps lack a depth gets the fill). When the backend resolves to Cuda
/// (flatten_backend) it runs on the GPU: composite there, then filter there, one download;
/// its merged form composites chunks of whole input rows and sums each output pixel from its
/// chunk's composited pixels (the only intermediate is one chunk's composite); otherwise the
/// composite of the whole input stays on the device and is filtered there.
FlatImage flatten_filtered(const DeepImage& src, const ResampleOptions& options,
                           const FlattenOptions& flatten_options = {}, const Exec& exec = {});

/// Whether flatten_filtered takes the merged form for an input with these windows. On the CPU
/// (flatten_backend resolves to Cpu): the kernel is separable, along each axis no input pixel
/// has a non-zero weight in two output pixels, `clamp` is off and flatten_options are the
/// defaults but for colour_matrix (FlattenOptions::has_semantic_options false). On the GPU: the
/// kernel is separable, the footprints are disjoint along each axis and each output row's input
/// rows end before the next one's begin, and the input is not empty; clamp and FlattenOptions
/// do not matter (the CUDA flatten composites each input pixel under them). Otherwise it
/// composites, then gathers; so does the GPU, beyond what windows tell, when the input rows of
/// one output row hold more samples or pixels than one pass of the CUDA flatten takes (2^27
/// each). A box at the input resolution is the plain flatten either way.
bool flatten_filtered_is_merged(const Box2i& input_data, const Box2i& input_display,
                                const ResampleOptions& options,
                                const FlattenOptions& flatten_options = {}, const Exec& exec = {});

FPC_NAMESPACE_END
