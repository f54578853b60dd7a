#include "commands_pvt.h"

#include <fpc/channel_policy.h>
#include <fpc/error.h>
#include <fpc/flatten_file.h>
#include <fpc/resample.h>
#include <fpc/subpixel_mask.h>

#include <tbb/global_control.h>

#include <chrono>
#include <filesystem>
#include <iomanip>
#include <optional>
#include <ostream>
#include <string>
#include <system_error>

FPC_NAMESPACE_BEGIN
namespace oiio {

namespace {

using Clock = std::chrono::steady_clock;

double milliseconds_since(Clock::time_point start)
{
    return std::chrono::duration<double, std::milli>(Clock::now() - start).count();
}

size_t active_threads()
{
    return tbb::global_control::active_value(tbb::global_control::max_allowed_parallelism);
}

/// A display window for checking :res= before any image is read.
constexpr Box2i k_any_display{0, 0, 99, 99};

FlattenOptions flatten_options(const Command& command, const Settings& settings)
{
    FlattenOptions options;
    options.schedule = settings.schedule;
    options.channel_rules = parse_policy_rules(command.modifier("policy"));
    options.z_mode = parse_z_mode(command.modifier("zmode", "front"));
    return options;
}

/// Whether --flatten filters to another resolution or with a kernel (flatten_filtered).
bool is_filtered(const Command& command)
{
    return !command.modifier("filter").empty() || !command.modifier("res").empty() ||
           !command.modifier("width").empty();
}

float parse_width(const Command& command)
{
    const std::string text = command.modifier("width");
    if (text.empty())
        return 0.0f;
    size_t used = 0;
    float width = 0;
    try {
        width = std::stof(text, &used);
    } catch (const std::exception&) {
        used = 0;
    }
    if (used != text.size() || !(width > 0))
        throw UsageError(command.name + ":width=" + text + ": expected a width > 0 in pixels");
    return width;
}

/// :filter=NAME (one of OpenImageIO's filters) or a filter table file, at :width=W.
std::optional<Filter> parse_filter(const Command& command)
{
    const std::string name = command.modifier("filter");
    const float width = parse_width(command);
    if (name.empty()) {
        if (width > 0)
            throw UsageError(command.name + ":width= needs :filter=NAME");
        return std::nullopt;
    }
    std::error_code ec;
    if (std::filesystem::is_regular_file(name, ec)) {
        const Filter table = load_filter_table(name);
        return width > 0 ? table.with_size(width, width) : table;
    }
    return make_filter(name, width);
}

ResampleOptions resample_options(const Command& command, const Box2i& display)
{
    ResampleOptions options;
    options.filter = parse_filter(command);
    const std::string res = command.modifier("res");
    options.display_window = res.empty() ? display : parse_resolution(res, display);
    return options;
}

} // namespace

void check_flatten_modifiers(const Command& command, const Settings& settings)
{
    try {
        flatten_options(command, settings);
        if (is_filtered(command))
            resample_options(command, k_any_display);
    } catch (const Error& e) {
        throw UsageError(command.name + ": " + e.what());
    }
}

void flatten_image(StackImage& image, const Command& command, const Settings& settings,
                   const RowProgress& progress, std::ostream& log)
{
    FlattenOptions options = flatten_options(command, settings);
    const Exec exec{settings.backend, settings.threads};
    const Clock::time_point start = Clock::now();
    const std::string label = image.label();
    Backend backend = Backend::Cpu;
    int bands = 1;
    // Waiting matrices run in the flatten's finish (on the GPU with the CUDA backend) where the
    // flatten accepts them (take_waiting_matrix). Otherwise they run on the samples: a rule
    // that picks R, G or B values, or R, G, B with alphas of their own (AR, AG, AB), does not
    // commute with a matrix.
    options.colour_matrix = image.take_waiting_matrix(options);
    if (!options.colour_matrix)
        image.apply_matrices_to_samples(settings.threads);
    const bool masks = has_subpixel_masks(image.deep_channels());
    if (masks) {
        // OpenDCX masks: composite per subpixel, then filter (box by default) to the output.
        const DeepImage& deep = image.deep_samples(settings.threads);
        backend = Backend::Cpu; // flatten_subpixel_masks runs on the CPU
        image.set_resampled(flatten_subpixel_masks(deep,
                                                   resample_options(command, deep.display_window()),
                                                   options, Exec{Backend::Cpu, settings.threads}));
    } else if (image.kind() == StackImage::Kind::DeepFile && !is_filtered(command)) {
        FlattenFileOptions file_options;
        file_options.part = image.part();
        file_options.part_name = image.part_name();
        file_options.flatten = options;
        file_options.progress = progress;
        file_options.invalid = settings.invalid;
        FlattenFileResult result = flatten_exr_file(image.path(), file_options, exec);
        backend = result.backend;
        bands = result.bands;
        image.set_header(result.header);
        image.set_flat(std::move(result.image));
    } else if (is_filtered(command)) {
        const DeepImage& deep = image.deep_samples(settings.threads);
        backend = flatten_backend(options, exec.backend); // the CPU's merged form or the GPU's
        image.set_resampled(flatten_filtered(deep, resample_options(command, deep.display_window()),
                                             options, Exec{backend, settings.threads}));
    } else {
        const DeepImage& deep = image.deep_samples(settings.threads);
        FlatImage flat = make_flat_image(deep, options);
        backend = flatten_backend(options, exec.backend);
        flatten(flat, deep, options, Exec{backend, settings.threads});
        image.set_flat(std::move(flat));
    }
    if (!settings.verbose)
        return;
    const Box2i& w = image.flat().data_window();
    log << std::fixed << std::setprecision(1) << "flatten " << label << ": " << w.width() << " x "
        << w.height() << ", " << bands << (bands == 1 ? " band" : " bands") << ", backend "
        << to_string(backend) << ", schedule " << to_string(settings.schedule) << " ("
        << options.policy << "), z mode " << to_string(options.z_mode)
        << (options.colour_matrix ? ", colour matrix in the finish" : "")
        << (masks ? ", per subpixel (OpenDCX masks)" : "") << ", " << active_threads()
        << " threads: " << milliseconds_since(start) << " ms (read, validate, flatten)\n";
}

void check_resize(const Command& command)
{
    try {
        resample_options(command, k_any_display);
        parse_resolution(command.args[0], k_any_display);
    } catch (const Error& e) {
        throw UsageError(command.name + ": " + e.what());
    }
}

void resize_image(StackImage& image, const Command& command, int threads)
{
    const FlatImage& flat = image.flat();
    ResampleOptions options = resample_options(command, flat.display_window());
    options.display_window = parse_resolution(command.args[0], flat.display_window());
    if (options.display_window == flat.display_window())
        return; // as oiiotool's --resize: the image's own size leaves it as it is, unfiltered
    image.set_resampled(resample(flat, options, Exec{Backend::Cpu, threads}));
}

} // namespace oiio
FPC_NAMESPACE_END
