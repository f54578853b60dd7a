#include "colour_pvt.h"

#include <fpc/error.h>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <functional>
#include <vector>

FPC_NAMESPACE_BEGIN
namespace oiio {

namespace {

/// Samples or pixels converted per task.
constexpr size_t k_block = 4096;

/// Whether `processor` is a 3x3 matrix on colour with no offset and alpha left alone.
bool is_linear(const OCIO::ConstProcessorRcPtr& processor)
{
    const OCIO::ConstGroupTransformRcPtr group =
        processor->getOptimizedProcessor(OCIO::OPTIMIZATION_DEFAULT)->createGroupTransform();
    for (int i = 0; i < group->getNumTransforms(); ++i) {
        const auto matrix =
            OCIO::DynamicPtrCast<const OCIO::MatrixTransform>(group->getTransform(i));
        if (!matrix)
            return false;
        double m[16], offset[4];
        matrix->getMatrix(m);
        matrix->getOffset(offset);
        if (std::any_of(offset, offset + 4, [](double o) { return o != 0.0; }))
            return false;
        if (m[3] != 0 || m[7] != 0 || m[11] != 0 || m[12] != 0 || m[13] != 0 || m[14] != 0 ||
            m[15] != 1)
            return false;
    }
    return true;
}

ColourStep make_step(const OCIO::ConstProcessorRcPtr& processor, const std::string& from,
                     const std::string& to, bool unpremult)
{
    ColourStep step;
    step.cpu = processor->getDefaultCPUProcessor();
    step.linear = is_linear(processor);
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
        const bool divide = !step.linear && unpremult;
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

} // namespace

ColourStep colour_conversion(const ColourConfig& config, const std::string& from,
                             const std::string& to, bool unpremult)
{
    const auto processor =
        processor_or_error([&] { return config.config->getProcessor(from.c_str(), to.c_str()); },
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

ColourStep display_conversion(const ColourConfig& config, const std::string& from,
                              const std::string& display, const std::string& view, bool unpremult)
{
    check_display_view(config, display, view);
    const auto processor = processor_or_error(
        [&] {
            auto transform = OCIO::DisplayViewTransform::Create();
            transform->setSrc(from.c_str());
            transform->setDisplay(display.c_str());
            transform->setView(view.c_str());
            return config.config->getProcessor(transform);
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
