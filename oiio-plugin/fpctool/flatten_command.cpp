#include "commands_pvt.h"

#include <fpc/flatten_file.h>

#include <tbb/global_control.h>

#include <chrono>
#include <iomanip>
#include <ostream>
#include <string>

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

} // namespace

void flatten_image(StackImage& image, const Settings& settings, const RowProgress& progress,
                   std::ostream& log)
{
    FlattenOptions options;
    options.schedule = settings.schedule;
    const Exec exec{settings.backend, settings.threads};
    const Clock::time_point start = Clock::now();
    const std::string label = image.label();
    Backend backend = Backend::Cpu;
    int bands = 1;
    if (image.kind() == StackImage::Kind::DeepFile) {
        FlattenFileOptions file_options;
        file_options.part = image.part();
        file_options.part_name = image.part_name();
        file_options.flatten = options;
        file_options.progress = progress;
        FlattenFileResult result = flatten_exr_file(image.path(), file_options, exec);
        backend = result.backend;
        bands = result.bands;
        image.set_header(result.header);
        image.set_flat(std::move(result.image));
    } else {
        const DeepImage& deep = image.deep(settings.threads);
        FlatImage flat = make_flat_image(deep);
        backend = resolve_backend(exec.backend);
        flatten(flat, deep, options, Exec{backend, settings.threads});
        image.set_flat(std::move(flat));
    }
    if (!settings.verbose)
        return;
    const Box2i& w = image.flat().data_window();
    log << std::fixed << std::setprecision(1) << "flatten " << label << ": " << w.width() << " x "
        << w.height() << ", " << bands << (bands == 1 ? " band" : " bands") << ", backend "
        << to_string(backend) << ", schedule " << to_string(settings.schedule) << " ("
        << options.policy << "), " << active_threads() << " threads: " << milliseconds_since(start)
        << " ms (read, validate, flatten)\n";
}

} // namespace oiio
FPC_NAMESPACE_END
