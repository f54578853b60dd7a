#include "commands_pvt.h"

#include <fpc/deep_merge.h>
#include <fpc/error.h>
#include <fpc/exec.h>
#include <fpc/holdout.h>
#include <fpc/tidy.h>

#include <string>
#include <vector>

FPC_NAMESPACE_BEGIN
namespace oiio {

namespace {

TidyOptions tidy_options(const Command& command)
{
    TidyOptions options;
    options.prune_transparent = command.flag("transparent");
    options.prune_occluded = command.flag("occluded");
    const std::string threshold = command.modifier("threshold");
    if (!threshold.empty()) {
        size_t used = 0;
        float value = 0;
        try {
            value = std::stof(threshold, &used);
        } catch (const std::exception&) {
            used = 0;
        }
        if (used != threshold.size() || !(value > 0 && value <= 1))
            throw UsageError(command.name + ":threshold=" + threshold +
                             ": expected a number in (0, 1]");
        options.occluded_threshold = value;
        options.prune_occluded = true;
    }
    return options;
}

/// The core's deep operations take the user's --backend as --flatten does: auto stays on the
/// CPU (the core runs them there under Backend::Auto), cuda asks the core for the GPU. The
/// device is checked here, so that --backend cuda without one is Error(NoDevice) before the
/// images are read. Under Backend::Cuda the core runs tidy and holdout on the GPU; deep_merge
/// is a per-pixel concatenation on the host under every backend.
Exec deep_exec(const Settings& settings)
{
    if (settings.backend == Backend::Cuda)
        resolve_backend(Backend::Cuda);
    return Exec{settings.backend, settings.threads};
}

} // namespace

int merge_count(const Command& command)
{
    const int n = parse_count(command.name + ":n", command.modifier("n", "2"), 4096);
    if (n < 2)
        throw UsageError(command.name + ":n=" + std::to_string(n) + ": merging needs 2 or more");
    return n;
}

void check_tidy(const Command& command)
{
    tidy_options(command);
}

StackImage merge_images(std::vector<StackImage>& inputs, const Settings& settings)
{
    const Exec exec = deep_exec(settings);
    std::vector<const DeepImage*> images;
    MergeOptions options;
    std::string label = "deep merge of";
    for (StackImage& input : inputs) {
        images.push_back(&input.deep(settings.threads));
        options.names.push_back(input.source());
        label += (images.size() == 1 ? " " : ", ") + input.label();
    }
    DeepImage merged = deep_merge(images, options, exec);
    return StackImage::derived(label, inputs.front().header(), std::move(merged));
}

StackImage hold_out(StackImage& image, StackImage& holdout, const Settings& settings)
{
    const Exec exec = deep_exec(settings);
    const std::string label = image.label() + " held out by " + holdout.label();
    const DeepImage& samples = image.deep(settings.threads);
    const DeepImage& holdout_samples = holdout.deep(settings.threads);
    try {
        DeepImage result = deep_holdout(samples, holdout_samples, exec);
        return StackImage::derived(label, image.header(), std::move(result));
    } catch (const Error& e) {
        // The core says "the main image" and "the holdout image": name both.
        throw Error(e.code(),
                    image.source() + " held out by " + holdout.source() + ": " + e.what());
    }
}

void tidy_image(StackImage& image, const Command& command, const Settings& settings)
{
    const Exec exec = deep_exec(settings);
    image.set_deep(tidy(image.deep(settings.threads), tidy_options(command), exec));
}

} // namespace oiio
FPC_NAMESPACE_END
