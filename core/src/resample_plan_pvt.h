// The prepare step of resample and flatten_filtered: output windows, the kernel, and per axis
// where every output pixel samples the input and which input pixels its taps read. All
// positions and weights are computed in float with OpenImageIO 2.4's operations so that taps on
// the edge of a kernel's support fall the same way as in `oiiotool --resize`.
#pragma once

#include <fpc/box.h>
#include <fpc/channel.h>
#include <fpc/filter.h>
#include <fpc/resample.h>

#include <utility>
#include <vector>

FPC_NAMESPACE_BEGIN
namespace detail {

/// One axis of a resample.
struct AxisPlan {
    float ratio = 1.0f; ///< output size / input size of the display windows
    int radius = 0;     ///< taps reach `radius` input pixels either side of the sample position
    int outputs = 0;    ///< output pixels along the axis (the output data window)
    /// Per output pixel: the input pixel under the sample position (display coordinates), and
    /// the position's fraction within it.
    std::vector<int> base;
    std::vector<float> frac;
    /// Per output pixel and tap (taps() per output): the input pixel the tap reads, as an index
    /// into the input data window, or -1 for an empty pixel (clamp wrap, resample.h).
    std::vector<int> source;
    /// Separable kernels: per output pixel and tap, the normalised weight (all 0 when the taps
    /// sum to 0). Empty for non-separable kernels.
    std::vector<float> weight;

    int taps() const { return 2 * radius + 1; }
    /// The kernel's argument for tap t of output o (output pixels from the sample position).
    float offset(int o, int t) const
    {
        return ratio * (float(t - radius) - (frac[size_t(o)] - 0.5f));
    }
};

struct ResamplePlan {
    Box2i data_window;    ///< output
    Box2i display_window; ///< output
    Filter filter;        ///< widened when enlarging (resample_filter)
    AxisPlan x, y;
};

/// How resample treats each channel (resample.h): indices into the image's channels.
struct ResampleChannels {
    std::vector<int> linear; ///< colour and alpha: weighted sums
    int z = -1;              ///< smallest Z of the taps
    int zback = -1;          ///< largest ZBack of the taps that have one
    std::vector<int> ids;    ///< UINT: the value of the front (or heaviest) tap
};
ResampleChannels resample_channels(const std::vector<Channel>& channels);

/// The rows of the input (data-window indices) that some output row reads with a non-zero
/// weight (separable plans): [first, last], or first > last when none.
std::pair<int, int> rows_read(const AxisPlan& y);

/// Resolves options against an input's windows. Throws Error(InvalidArgument) for an empty
/// output display window.
ResamplePlan make_resample_plan(const Box2i& input_data, const Box2i& input_display,
                                const ResampleOptions& options);

/// Whether no input pixel is read by two output pixels along this axis, counting only taps
/// with a non-zero weight (separable plans only).
bool footprints_are_disjoint(const AxisPlan& axis, int input_count);

/// Per output pixel of a separable axis: the first and last input pixel (data-window index)
/// that its taps with a non-zero weight read, first > last when none.
std::vector<std::pair<int, int>> footprints(const AxisPlan& axis);

/// Whether flatten_filtered's merged form can run on chunks of whole input rows (the GPU's):
/// the input is not empty, the kernel separable, its footprints disjoint on both axes, and
/// the rows' footprints in order (each non-empty one ends before the next non-empty one
/// begins), so that a cut between two of them leaves every output row's input rows in one
/// chunk.
bool merges_by_rows(const ResamplePlan& plan, const Box2i& input_data);

/// Whether output pixel o of this axis is input pixel o with weight 1 and nothing else, for
/// every o (separable plans only): a box at the input resolution.
bool is_identity(const AxisPlan& axis);

} // namespace detail
FPC_NAMESPACE_END
