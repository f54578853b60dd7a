#include "colour_pvt.h"
#include "nearest_name_pvt.h"

#include <fpc/error.h>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <functional>
#include <optional>
#include <string>
#include <vector>

FPC_NAMESPACE_BEGIN
namespace oiio {

namespace {

/// Samples or pixels converted per task.
constexpr size_t k_block = 4096;

/// The row-major 3x3 matrix `processor` is, when OpenColorIO's optimised form of it is only
/// forward matrices on colour, without offset and leaving alpha alone (the product of them in
/// order); none otherwise.
std::optional<std::array<double, 9>> matrix_of(const OCIO::ConstProcessorRcPtr& processor)
{
    const OCIO::ConstGroupTransformRcPtr group =
        processor->getOptimizedProcessor(OCIO::OPTIMIZATION_DEFAULT)->createGroupTransform();
    std::array<double, 9> total = {1, 0, 0, 0, 1, 0, 0, 0, 1};
    for (int i = 0; i < group->getNumTransforms(); ++i) {
        const auto matrix =
            OCIO::DynamicPtrCast<const OCIO::MatrixTransform>(group->getTransform(i));
        if (!matrix || matrix->getDirection() != OCIO::TRANSFORM_DIR_FORWARD)
            return std::nullopt;
        double m[16], offset[4];
        matrix->getMatrix(m);
        matrix->getOffset(offset);
        if (std::any_of(offset, offset + 4, [](double o) { return o != 0.0; }))
            return std::nullopt;
        if (m[3] != 0 || m[7] != 0 || m[11] != 0 || m[12] != 0 || m[13] != 0 || m[14] != 0 ||
            m[15] != 1)
            return std::nullopt;
        total = matrix_product({m[0], m[1], m[2], m[4], m[5], m[6], m[8], m[9], m[10]}, total);
    }
    return total;
}

ColourStep make_step(const OCIO::ConstProcessorRcPtr& processor, const std::string& from,
                     const std::string& to, bool unpremult)
{
    ColourStep step;
    step.cpu = processor->getDefaultCPUProcessor();
    step.matrix = matrix_of(processor);
    step.unpremult = unpremult;
    step.from = from;
    step.to = to;
    return step;
}

OCIO::ConstProcessorRcPtr processor_or_error(const std::function<OCIO::ConstProcessorRcPtr()>& make,
                                             const std::string& what)
{
    try {
        return make();
    } catch (const OCIO::Exception& e) {
        throw Error(ErrorCode::InvalidArgument, what + ": " + e.what());
    }
}

/// The config's context with `vars` set on a copy of it.
OCIO::ConstContextRcPtr context_of(const ColourConfig& config, const ContextVars& vars)
{
    if (vars.empty())
        return config.config->getCurrentContext();
    const OCIO::ContextRcPtr context = config.config->getCurrentContext()->createEditableCopy();
    for (const auto& [key, value] : vars)
        context->setStringVar(key.c_str(), value.c_str());
    return context;
}

/// Indices of R, G, B and of the alpha each one is premultiplied by.
struct Rgb {
    std::array<int, 3> colour;
    std::array<int, 3> alpha;
};

Rgb find_rgb(const std::vector<Channel>& channels, const std::string& label)
{
    Rgb rgb{};
    const char* names[3] = {"R", "G", "B"};
    for (int k = 0; k < 3; ++k) {
        rgb.colour[k] = find_channel(channels, names[k]);
        if (rgb.colour[k] < 0 || channels[size_t(rgb.colour[k])].type == PixelType::Uint)
            throw Error(ErrorCode::MissingChannel, label + " has no colour channel \"" + names[k] +
                                                       "\"; colour conversions need R, G and B");
        rgb.alpha[k] = channels[size_t(rgb.colour[k])].alpha;
    }
    return rgb;
}

/// Converts `count` items whose R, G, B and alphas are at `colour[k][i]`, `alpha[k][i]`
/// (alpha null: 1).
void convert(const ColourStep& step, bool unpremult, const std::array<float*, 3>& colour,
             const std::array<const float*, 3>& alpha, size_t count)
{
    tbb::parallel_for(tbb::blocked_range<size_t>(0, count, k_block), [&](const auto& range) {
        const size_t n = range.size();
        std::vector<float> rgb(n * 3);
        const auto alpha_of = [&](int k, size_t i) { return alpha[k] ? alpha[k][i] : 1.0f; };
        // A matrix runs on premultiplied colour as it is; anything else, when asked, on colour
        // divided by an alpha that is neither 0 nor 1.
        const bool divide = !step.linear() && unpremult;
        for (size_t j = 0; j < n; ++j)
            for (int k = 0; k < 3; ++k) {
                const size_t i = range.begin() + j;
                const float a = alpha_of(k, i);
                rgb[j * 3 + size_t(k)] =
                    divide && a > 0 && a != 1 ? colour[k][i] / a : colour[k][i];
            }
        OCIO::PackedImageDesc desc(rgb.data(), long(n), 1, 3);
        step.cpu->apply(desc);
        for (size_t j = 0; j < n; ++j)
            for (int k = 0; k < 3; ++k) {
                const size_t i = range.begin() + j;
                const float a = alpha_of(k, i);
                colour[k][i] =
                    divide && a > 0 && a != 1 ? rgb[j * 3 + size_t(k)] * a : rgb[j * 3 + size_t(k)];
            }
    });
}

/// The names in an OpenColorIO look list ("a, +b | -c"), without their signs, for messages
/// only: OpenColorIO itself decides what the list means.
std::vector<std::string> look_names(const std::string& looks)
{
    std::vector<std::string> names;
    std::string name;
    const auto flush = [&] {
        const size_t first = name.find_first_not_of(" \t+-");
        const size_t last = name.find_last_not_of(" \t");
        if (first != std::string::npos)
            names.push_back(name.substr(first, last - first + 1));
        name.clear();
    };
    for (char c : looks) {
        if (c == ',' || c == ':' || c == '|')
            flush();
        else
            name += c;
    }
    flush();
    return names;
}

OCIO::LookTransformRcPtr look_transform(const std::string& from, const std::string& to,
                                        const std::string& looks)
{
    OCIO::LookTransformRcPtr transform = OCIO::LookTransform::Create();
    transform->setSrc(from.c_str());
    transform->setDst(to.c_str());
    transform->setLooks(looks.c_str());
    return transform;
}

} // namespace

std::array<double, 9> matrix_product(const std::array<double, 9>& a, const std::array<double, 9>& b)
{
    std::array<double, 9> product{};
    for (size_t r = 0; r < 3; ++r)
        for (size_t c = 0; c < 3; ++c)
            for (size_t k = 0; k < 3; ++k)
                product[3 * r + c] += a[3 * r + k] * b[3 * k + c];
    return product;
}

ColourStep colour_conversion(const ColourConfig& config, const std::string& from,
                             const std::string& to, const ContextVars& context, bool unpremult)
{
    const auto processor = processor_or_error(
        [&] {
            return config.config->getProcessor(context_of(config, context), from.c_str(),
                                               to.c_str());
        },
        "--colorconvert \"" + from + "\" \"" + to + "\"");
    return make_step(processor, from, to, unpremult);
}

void check_display_view(const ColourConfig& config, const std::string& display,
                        const std::string& view)
{
    std::string displays;
    for (int i = 0; i < config.config->getNumDisplays(); ++i) {
        const std::string d = config.config->getDisplay(i);
        displays += (displays.empty() ? "\"" : ", \"") + d + "\"";
        if (d != display)
            continue;
        std::string views;
        for (int v = 0; v < config.config->getNumViews(d.c_str()); ++v) {
            const std::string name = config.config->getView(d.c_str(), v);
            if (name == view)
                return;
            views += (views.empty() ? "\"" : ", \"") + name + "\"";
        }
        throw Error(ErrorCode::InvalidArgument, "--ociodisplay: display \"" + display +
                                                    "\" has no view \"" + view +
                                                    "\"; its views: " + views);
    }
    throw Error(ErrorCode::InvalidArgument, "--ociodisplay: no display \"" + display +
                                                "\" in the OpenColorIO config (" + config.source +
                                                "); it has " + displays);
}

void check_looks(const ColourConfig& config, const std::string& looks, const ContextVars& context,
                 const std::string& what)
{
    const std::vector<std::string> names = look_names(looks);
    if (names.empty())
        throw Error(ErrorCode::InvalidArgument, what + ": no look named");
    try {
        // OpenColorIO resolves the list as its LookTransform does: "a|b" takes the first option
        // whose looks exist and whose files are found (a missing look ends the search).
        OCIO::LookTransform::GetLooksResultColorSpace(config.config, context_of(config, context),
                                                      looks.c_str());
        return;
    } catch (const OCIO::Exception& e) {
        std::vector<std::string> known;
        std::string all;
        for (int i = 0; i < config.config->getNumLooks(); ++i) {
            known.emplace_back(config.config->getLookNameByIndex(i));
            all += (all.empty() ? "\"" : ", \"") + known.back() + "\"";
        }
        for (const std::string& name : names) {
            if (config.config->getLook(name.c_str()))
                continue;
            const std::string best = nearest_name(name, known, 3);
            throw Error(ErrorCode::InvalidArgument,
                        what + ": no look \"" + name + "\" in the OpenColorIO config (" +
                            config.source + ")" +
                            (best.empty() ? "." : "; did you mean \"" + best + "\"?") +
                            (all.empty() ? " It has no looks" : " It has " + all));
        }
        throw Error(ErrorCode::InvalidArgument, what + " \"" + looks + "\": " + e.what());
    }
}

ColourStep look_conversion(const ColourConfig& config, const std::string& from,
                           const std::string& to, const std::string& looks, bool inverse,
                           const ContextVars& context, bool unpremult)
{
    check_looks(config, looks, context, "--ociolook");
    // As oiiotool: inverted, OpenColorIO's transform from `to` to `from` runs backwards, so
    // the pixels still go from `from` to `to`, through the inverse looks.
    const auto processor = processor_or_error(
        [&] {
            return inverse ? config.config->getProcessor(context_of(config, context),
                                                         look_transform(to, from, looks),
                                                         OCIO::TRANSFORM_DIR_INVERSE)
                           : config.config->getProcessor(context_of(config, context),
                                                         look_transform(from, to, looks),
                                                         OCIO::TRANSFORM_DIR_FORWARD);
        },
        "--ociolook \"" + looks + "\"");
    return make_step(processor, from, to, unpremult);
}

ColourStep display_conversion(const ColourConfig& config, const std::string& from,
                              const std::string& display, const std::string& view,
                              const std::string& looks, const ContextVars& context, bool unpremult)
{
    check_display_view(config, display, view);
    if (!looks.empty())
        check_looks(config, looks, context, "--ociodisplay:looks");
    const auto processor = processor_or_error(
        [&] {
            auto transform = OCIO::DisplayViewTransform::Create();
            transform->setSrc(from.c_str());
            transform->setDisplay(display.c_str());
            transform->setView(view.c_str());
            if (looks.empty())
                return config.config->getProcessor(context_of(config, context), transform,
                                                   OCIO::TRANSFORM_DIR_FORWARD);
            // The given looks replace the view's own, as OpenColorIO 1's setLooksOverride and
            // OpenImageIO's LegacyViewingPipeline do.
            transform->setLooksBypass(true);
            auto group = OCIO::GroupTransform::Create();
            group->appendTransform(look_transform(from, from, looks));
            group->appendTransform(transform);
            return config.config->getProcessor(context_of(config, context), group,
                                               OCIO::TRANSFORM_DIR_FORWARD);
        },
        "--ociodisplay \"" + display + "\" \"" + view + "\"");
    std::string to = config.config->getDisplayViewColorSpaceName(display.c_str(), view.c_str());
    return make_step(processor, from, to.empty() ? display : to, unpremult);
}

void apply_colour(FlatImage& image, const ColourStep& step, const std::string& label)
{
    const Rgb rgb = find_rgb(image.channels(), label);
    std::array<float*, 3> colour{};
    std::array<const float*, 3> alpha{};
    for (int k = 0; k < 3; ++k) {
        colour[size_t(k)] = image.floats(rgb.colour[size_t(k)]);
        alpha[size_t(k)] = rgb.alpha[size_t(k)] < 0 ? nullptr : image.floats(rgb.alpha[size_t(k)]);
    }
    convert(step, step.unpremult, colour, alpha, size_t(image.pixel_count()));
}

void apply_colour(DeepImage& image, const ColourStep& step, const std::string& label)
{
    const Rgb rgb = find_rgb(image.channels(), label);
    std::array<float*, 3> colour{};
    std::array<const float*, 3> alpha{};
    for (int k = 0; k < 3; ++k) {
        colour[size_t(k)] = image.floats(rgb.colour[size_t(k)]);
        alpha[size_t(k)] = rgb.alpha[size_t(k)] < 0 ? nullptr : image.floats(rgb.alpha[size_t(k)]);
    }
    convert(step, true, colour, alpha, size_t(image.sample_count()));
}

} // namespace oiio
FPC_NAMESPACE_END
