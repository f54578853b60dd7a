// Flatten: composite every deep pixel front to back (SPEC.md section 4).
//
// Common rules of the flatten functions:
// - dst must have the channels flatten_channels(src.channels()) returns, and a data window that
//   contains src's; only the pixels of src's data window are written. A band of a larger image
//   is flattened by passing the band as src and the whole flat image as dst.
// - Samples may be in any order and may overlap: each pixel is treated as its tidy form (sorted
//   by Z then ZBack, split at every other sample's boundaries, coincident samples merged).
// - Each alpha channel (A, AR, ...) forms an alpha group that composites the colour channels
//   associated with it. Output alpha = accumulated alpha; output colour = sum over the tidy
//   samples of (transmittance in front) * colour. Accumulation stops once alpha reaches 1.
// - Every output channel has a policy (channel_policy.h: composite, front, min, max, depth),
//   from its role unless FlattenOptions::channel_rules say otherwise. With the defaults:
//   colours and alphas composite; Z takes the front depth (the Z of the first sample in sorted
//   order with non-zero alpha in any alpha group); ZBack is not written; UINT identifiers take
//   the value of that same front sample. Ids are never blended (no rule can make them).
// - FlattenOptions::z_mode picks how Z is flattened (ZMode in channel_policy.h); range mode also
//   writes ZBack (added as a float channel after Z when the input has none).
// - Empty pixels, and pixels whose samples all have zero alpha (in every group), get colour 0,
//   alpha 0, ids 0 and depths FlattenOptions::empty_depth (+inf unless asked), whatever colour
//   their samples carry (SPEC.md section 4).
// - FlattenOptions::inverse_depth writes 1/z in every Z and ZBack output (Nuke's convention),
//   after the mode and the fill: +inf becomes 0, 0 becomes +inf.
// - OpenDCX mask and flag channels (is_subpixel_mask_channel in subpixel_mask.h: deepabuf.sp1,
//   deepabuf.sp2, deepmeta.flags, ...) hold bit patterns, not values: they are neither read nor
//   written (flatten_channels leaves them out), so the masks are ignored and every sample
//   covers its whole pixel. flatten_subpixel_masks composites per subpixel instead.
// - FlattenOptions::colour_matrix, when given, multiplies three composited colour channels by
//   a 3x3 matrix after the composite (colour_matrix.h), on every backend; the result equals the
//   flatten of the samples with the matrix applied to their premultiplied colours.
// - Throws Error(MissingChannel) when a colour channel has no associated alpha, and
//   Error(InvalidArgument) for a rule that cannot apply to its channel (channel_policy()) or a
//   colour matrix whose channels are not composited colours of one alpha group.
// - Input values are not checked here; see validate.h.
#pragma once

#include <fpc/channel_policy.h>
#include <fpc/colour_matrix.h>
#include <fpc/config.h>
#include <fpc/deep_image.h>
#include <fpc/exec.h>
#include <fpc/flat_image.h>

#include <iosfwd>
#include <limits>
#include <optional>
#include <string_view>
#include <vector>

FPC_NAMESPACE_BEGIN

/// How work is spread over threads (the paper's two schedules).
enum class Schedule {
    Auto,     ///< picks per band from its depth histogram (see SchedulePolicy)
    Pixel,    ///< pixel-parallel composite (PPC): one task walks one pixel's samples
    Fragment, ///< fragment-parallel composite (FPC): segmented scan of transmittance, then
              ///< segmented sum, over all samples of a band at once
};
const char* to_string(Schedule schedule) noexcept;
/// Parses "auto", "pixel"/"ppc" or "fragment"/"fpc"; throws Error(InvalidArgument).
Schedule parse_schedule(std::string_view word);

/// Thresholds that `Schedule::Auto` uses. Printable and comparable so that the choice is logged.
struct SchedulePolicy {
    /// A band is composited fragment-parallel when its deepest pixel has at least this many
    /// samples times the mean of its non-empty pixels (a long tail serialises PPC) ...
    double fragment_tail_ratio = 32.0;
    /// ... and at least this many samples.
    uint32_t fragment_min_depth = 256;

    friend bool operator==(const SchedulePolicy& a, const SchedulePolicy& b)
    {
        return a.fragment_tail_ratio == b.fragment_tail_ratio &&
               a.fragment_min_depth == b.fragment_min_depth;
    }
};
std::ostream& operator<<(std::ostream& os, const SchedulePolicy& policy);

/// Options of flatten().
struct FlattenOptions {
    Schedule schedule = Schedule::Auto;
    SchedulePolicy policy = {};
    /// Per-channel policy overrides, applied in order, the last match winning
    /// (parse_policy_rules in channel_policy.h reads "P.*=front,N.*=front").
    std::vector<PolicyRule> channel_rules;
    ZMode z_mode = ZMode::Front;
    /// Write 1/z in Z and ZBack outputs (Nuke stores flat depth this way).
    bool inverse_depth = false;
    /// Depth written for pixels without a defined depth: empty pixels, all-zero alpha pixels,
    /// opaque mode without an opaque sample, filtered mode with zero coverage alpha.
    float empty_depth = std::numeric_limits<float>::infinity();
    /// A linear colour conversion of three composited colours, run after the composite
    /// (colour_matrix.h). It does not count as a semantic option: it changes no weight.
    std::optional<ColourMatrix> colour_matrix;

    /// Whether any option beyond the schedule differs from its default.
    bool has_semantic_options() const
    {
        return !channel_rules.empty() || z_mode != ZMode::Front || inverse_depth ||
               !(empty_depth == std::numeric_limits<float>::infinity());
    }
};

/// The channels a flatten of an image with `channels` writes under `options`, in input order,
/// with the same names, types and roles: every channel except ZBack and the OpenDCX mask
/// channels; ZBack too when the z mode
/// is range or a rule gives it front, min or max (a float "ZBack" is added after Z in range mode
/// when the input has Z and no ZBack). Throws Error(InvalidArgument) for a rule that cannot
/// apply to its channel.
std::vector<Channel> flatten_channels(const std::vector<Channel>& channels,
                                      const FlattenOptions& options = {});

/// Whether a flatten of an image with `channels` accepts `options.colour_matrix` (set): its
/// three channels exist, are float colours under the composite policy and share one alpha, so
/// that the matrix commutes with the composite. Where this is false, flatten throws
/// Error(InvalidArgument) saying why.
bool colour_matrix_applies(const std::vector<Channel>& channels, const FlattenOptions& options);

/// A flat image ready to receive the flatten of `src` (windows of src, flatten_channels).
FlatImage make_flat_image(const DeepImage& src, const FlattenOptions& options = {});
FlatImage make_flat_image(const Box2i& data_window, const Box2i& display_window,
                          const std::vector<Channel>& deep_channels,
                          const FlattenOptions& options = {});

/// Flattens src into dst (rules at the top of this header) on flatten_backend(options,
/// exec.backend). Deterministic for a given input, backend, schedule and thread count;
/// schedules and backends agree to float rounding.
void flatten(FlatImage& dst, const DeepImage& src, const FlattenOptions& options = {},
             const Exec& exec = {});

/// The backend flatten() runs on: resolve_backend(requested). Every option runs on both
/// backends, with the same results to float rounding.
Backend flatten_backend(const FlattenOptions& options, Backend requested);

/// Which schedule `Schedule::Auto` picks for this image.
Schedule choose_schedule(const DeepImage& src, const SchedulePolicy& policy);

FPC_NAMESPACE_END
