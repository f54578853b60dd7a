// Colour conversions of stack images through OpenColorIO (--colorconvert, --tocolorspace,
// --ociodisplay, --ociolook).
//
// On deep images a conversion waits. At --flatten the leading matrices run in the flatten's
// finish (the CPU's, or the GPU's with --backend cuda) where the flatten accepts them
// (colour_matrix_applies: R, G, B composited under one alpha; exact there, a 3x3 matrix on
// premultiplied colour commutes with a composite that weights R, G, B alike); otherwise on the
// samples first (a rule that picks R, G or B values, or alphas of their own, weight them
// differently). What waits after a non-matrix step
// runs on the flat result: the conversion of the flattened image, as oiiotool's, which differs from
// flattening converted samples. When a deep image is written or its channels are changed, a
// conversion runs on every sample, a matrix on the premultiplied values and anything else on
// unpremultiplied ones, premultiplied again after. On flat images, as in oiiotool 2.4, colour is
// divided by alpha first only with :unpremult=1.
#pragma once

#include "colour_config_pvt.h"

#include <fpc/config.h>
#include <fpc/deep_image.h>
#include <fpc/flat_image.h>

#include <array>
#include <optional>
#include <string>
#include <utility>
#include <vector>

FPC_NAMESPACE_BEGIN
namespace oiio {

/// One conversion, ready to apply.
struct ColourStep {
    OCIO::ConstCPUProcessorRcPtr cpu;
    /// The row-major 3x3 matrix the conversion is, when OpenColorIO's optimised processor is
    /// only matrices without offset (exact on premultiplied colour; a flatten can run it).
    std::optional<std::array<double, 9>> matrix;
    bool unpremult = true; ///< others run on colour divided by alpha (oiiotool's default)
    std::string from;      ///< colour space of the input, for messages
    std::string to;        ///< colour space of the result

    bool linear() const { return matrix.has_value(); }
};

/// OpenColorIO context variables set for one conversion (oiiotool's :key=K1,K2:value=V1,V2), in
/// order: a config's `$SHOT` in a FileTransform path resolves to the value given for SHOT.
using ContextVars = std::vector<std::pair<std::string, std::string>>;

/// The row-major 3x3 product a * b (the conversion b, then a).
std::array<double, 9> matrix_product(const std::array<double, 9>& a,
                                     const std::array<double, 9>& b);

/// The conversion from colour space `from` to `to` (names as the config knows them).
ColourStep colour_conversion(const ColourConfig& config, const std::string& from,
                             const std::string& to, const ContextVars& context, bool unpremult);
/// The looks `looks` ("a", "a, +b, -c", "a|b": OpenColorIO's syntax, - for a look's inverse,
/// | between alternatives) from
/// colour space `from` to `to`, or their inverse (oiiotool's --ociolook).
ColourStep look_conversion(const ColourConfig& config, const std::string& from,
                           const std::string& to, const std::string& looks, bool inverse,
                           const ContextVars& context, bool unpremult);
/// The display and view transform of `display` and `view`, from colour space `from`, after
/// `looks` (none when empty) applied from `from` to `from` (what oiiotool's
/// --ociodisplay:looks= meant with OpenColorIO 1: the looks, in place of the view's own, before
/// the view's transform; with OpenColorIO 2 oiiotool 2.4 drops them).
ColourStep display_conversion(const ColourConfig& config, const std::string& from,
                              const std::string& display, const std::string& view,
                              const std::string& looks, const ContextVars& context, bool unpremult);
/// Throws Error(InvalidArgument) unless OpenColorIO can apply `looks` (its syntax: "a, -b",
/// and "a|b" for the first option whose looks exist and whose files are found) with the
/// context variables `context`, naming an unknown look and the nearest known one.
void check_looks(const ColourConfig& config, const std::string& looks, const ContextVars& context,
                 const std::string& what);
/// Throws Error(InvalidArgument) unless the config has that display and view.
void check_display_view(const ColourConfig& config, const std::string& display,
                        const std::string& view);

/// Applies the conversion to R, G, B of a flat image (each divided by its associated alpha first
/// when step.unpremult, except for a matrix, which needs no division). `label` names the image in
/// errors (no R, G, B).
void apply_colour(FlatImage& image, const ColourStep& step, const std::string& label);
/// Applies the conversion to every sample's R, G, B: a matrix on the premultiplied values,
/// anything else on values divided by the sample's alpha (whatever step.unpremult says).
void apply_colour(DeepImage& image, const ColourStep& step, const std::string& label);

} // namespace oiio
FPC_NAMESPACE_END
