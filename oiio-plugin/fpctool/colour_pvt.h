// Colour conversions of stack images through OpenColorIO (--colorconvert, --tocolorspace,
// --ociodisplay).
//
// On deep images a conversion waits until it can be applied exactly: at --flatten it runs on the
// flat result (a 3x3 matrix on premultiplied colour commutes with the composite, since
// flattening is linear in colour; anything else must see composited colour); when a deep image
// is written or its channels are changed, it runs on every sample, a matrix on the premultiplied
// values and anything else on unpremultiplied ones, premultiplied again after. A --flatten with
// policy rules (front/min/max pick values, they do not composite) runs the waiting matrices on
// the samples first. On flat images,
// as in oiiotool 2.4, colour is divided by alpha first only with :unpremult=1.
#pragma once

#include "colour_config_pvt.h"

#include <fpc/config.h>
#include <fpc/deep_image.h>
#include <fpc/flat_image.h>

#include <string>

FPC_NAMESPACE_BEGIN
namespace oiio {

/// One conversion, ready to apply.
struct ColourStep {
    OCIO::ConstCPUProcessorRcPtr cpu;
    bool linear = false;   ///< a matrix without offset (exact on premultiplied colour)
    bool unpremult = true; ///< others run on colour divided by alpha (oiiotool's default)
    std::string from;      ///< colour space of the input, for messages
    std::string to;        ///< colour space of the result
};

/// The conversion from colour space `from` to `to` (names as the config knows them).
ColourStep colour_conversion(const ColourConfig& config, const std::string& from,
                             const std::string& to, bool unpremult);
/// The display and view transform of `display` and `view`, from colour space `from`.
ColourStep display_conversion(const ColourConfig& config, const std::string& from,
                              const std::string& display, const std::string& view, bool unpremult);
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
