// FlattenLayout: the prepare step of flatten (STYLE.md practice 3). It resolves, once per call,
// which input channel feeds which output channel, through which alpha group or policy, and
// checks that the images and options can work together. Backends never redo these checks.
#pragma once

#include <fpc/channel_policy.h>
#include <fpc/deep_image.h>
#include <fpc/flat_image.h>
#include <fpc/flatten.h>

#include <array>
#include <vector>

FPC_NAMESPACE_BEGIN
namespace detail {

struct FlattenLayout {
    int z = -1;         ///< input Z channel, -1 when absent
    int zback = -1;     ///< input ZBack channel, -1 when absent
    int z_out = -1;     ///< output Z under the depth policy, -1 when absent or another policy
    int zback_out = -1; ///< output ZBack under the depth policy (range mode only), else -1
    ZMode z_mode = ZMode::Front;
    int coverage_group = -1; ///< the group whose alpha opaque and filtered modes use
    bool inverse_depth = false;
    float empty_depth = 0.0f;

    /// One alpha group per alpha channel: the input channel and the output channel (-1 when the
    /// alpha channel's own output has another policy than composite).
    struct Group {
        int alpha_in;
        int alpha_out;
    };
    std::vector<Group> groups;

    /// A colour (or auxiliary) channel composited with group `group`.
    struct Colour {
        int in;
        int out;
        int group;
    };
    std::vector<Colour> colours;

    /// A channel under the front, min or max policy (UINT ids included).
    struct Selected {
        int in;
        int out;
        ChannelPolicy policy;
        ChannelRole role;
    };
    std::vector<Selected> selected;

    /// FlattenOptions::colour_matrix: its three output channels (-1 without a matrix), its rows.
    std::array<int, 3> matrix_out = {-1, -1, -1};
    std::array<double, 9> matrix = {};
};

/// Resolves the layout of flattening `src` into `dst` under `options`. Throws
/// Error(MissingChannel) when a colour channel has no associated alpha or there is no alpha,
/// Error(InvalidArgument) when dst's window does not contain src's, dst lacks a channel
/// flatten_channels() would write, or a rule cannot apply to its channel.
FlattenLayout make_flatten_layout(const DeepImage& src, const FlatImage& dst,
                                  const FlattenOptions& options = {});

/// The deep channels FlattenOptions::colour_matrix applies to, in its order. Throws
/// Error(InvalidArgument) unless they are colour channels under the composite policy that share
/// one alpha channel (the condition for the matrix to commute with the composite).
std::array<int, 3> colour_matrix_channels(const std::vector<Channel>& channels,
                                          const FlattenOptions& options);

/// Index of the coverage alpha among `channels` (ZMode in channel_policy.h): the base-layer
/// "A", else the first alpha channel; -1 without alpha.
int coverage_alpha_channel(const std::vector<Channel>& channels);

} // namespace detail
FPC_NAMESPACE_END
