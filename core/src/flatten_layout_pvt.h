// FlattenLayout: the prepare step of flatten (STYLE.md practice 3). It resolves, once per call,
// which input channel feeds which output channel and through which alpha group, and checks that
// the images can work together. Backends never redo these checks.
#pragma once

#include <fpc/deep_image.h>
#include <fpc/flat_image.h>

#include <vector>

FPC_NAMESPACE_BEGIN
namespace detail {

struct FlattenLayout {
    int z = -1;     ///< input Z channel, -1 when absent
    int zback = -1; ///< input ZBack channel, -1 when absent
    int z_out = -1; ///< output Z channel, -1 when absent

    /// One alpha group per alpha channel: the input channel and the output channel.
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

    /// A UINT identifier: takes the front sample's value.
    struct Id {
        int in;
        int out;
    };
    std::vector<Id> ids;
};

/// Resolves the layout of flattening `src` into `dst`. Throws Error(MissingChannel) when a
/// colour channel has no associated alpha, Error(InvalidArgument) when dst's window does not
/// contain src's or dst lacks a channel flatten_channels() would write.
FlattenLayout make_flatten_layout(const DeepImage& src, const FlatImage& dst);

} // namespace detail
FPC_NAMESPACE_END
