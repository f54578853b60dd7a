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
// - Z takes the front depth: the Z of the first sample in sorted order with non-zero alpha
//   (any alpha group); +inf for a pixel with none. ZBack is not written.
// - UINT identifiers take the value of the first sample in sorted order with non-zero alpha
//   (in any alpha group), 0 when there is none. They are never blended.
// - Empty pixels, and pixels whose samples all have zero alpha (in every group), get colour 0,
//   alpha 0, Z = +inf, id 0, whatever colour their samples carry (SPEC.md section 4).
// - Throws Error(MissingChannel) when a colour channel has no associated alpha.
// - Input values are not checked here; see validate.h.
#pragma once

#include <fpc/config.h>
#include <fpc/deep_image.h>
#include <fpc/exec.h>
#include <fpc/flat_image.h>

#include <iosfwd>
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
};

/// The channels a flatten of an image with `channels` writes: every channel except ZBack, in
/// order, with the same names, types and roles.
std::vector<Channel> flatten_channels(const std::vector<Channel>& channels);

/// A flat image ready to receive the flatten of `src` (windows of src, flatten_channels).
FlatImage make_flat_image(const DeepImage& src);
FlatImage make_flat_image(const Box2i& data_window, const Box2i& display_window,
                          const std::vector<Channel>& deep_channels);

/// Flattens src into dst (rules at the top of this header). Deterministic for a given input,
/// schedule and thread count; schedules agree to float rounding.
void flatten(FlatImage& dst, const DeepImage& src, const FlattenOptions& options = {},
             const Exec& exec = {});

/// Which schedule `Schedule::Auto` picks for this image.
Schedule choose_schedule(const DeepImage& src, const SchedulePolicy& policy);

FPC_NAMESPACE_END
