#include "commands_pvt.h"
#include "flat_output_pvt.h"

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

std::string join(const std::vector<std::string>& names)
{
    std::string text;
    for (const std::string& n : names)
        text += (text.empty() ? "" : ", ") + n;
    return text;
}

} // namespace

void run_flatten(const Options& options, std::ostream& log)
{
    FlattenFileOptions flatten_options;
    flatten_options.part = std::max(0, options.part);
    flatten_options.part_name = options.part_name;
    flatten_options.flatten.schedule = options.schedule;
    const Exec exec{options.backend, options.threads};

    const Clock::time_point start = Clock::now();
    const FlattenFileResult result = flatten_exr_file(options.input, flatten_options, exec);
    const double flatten_ms = milliseconds_since(start);
    if (options.verbose) {
        const Box2i& w = result.image.data_window();
        log << std::fixed << std::setprecision(1) << "flatten \"" << options.input << "\"";
        if (options.part_given())
            log << " part "
                << (options.part_name.empty() ? std::to_string(options.part)
                                              : "\"" + options.part_name + "\"");
        log << ": " << w.width() << " x " << w.height() << ", " << result.bands
            << (result.bands == 1 ? " band" : " bands") << ", backend " << to_string(result.backend)
            << ", schedule " << to_string(options.schedule) << " ("
            << flatten_options.flatten.policy << "), "
            << tbb::global_control::active_value(tbb::global_control::max_allowed_parallelism)
            << " threads: " << flatten_ms << " ms (read, validate, flatten)\n";
    }
    for (const std::string& output : options.outputs) {
        const Clock::time_point write_start = Clock::now();
        const OutputReport report =
            write_flat_output(output, result.image, result.header, options.exr_type);
        if (!options.verbose)
            continue;
        log << "write \"" << output << "\" (" << report.format << "): " << join(report.written);
        if (!report.dropped.empty())
            log << "; dropped " << join(report.dropped) << " (not stored by this format)";
        log << ": " << milliseconds_since(write_start) << " ms\n";
        if (!report.note.empty())
            log << "  " << report.note << "\n";
    }
}

} // namespace oiio
FPC_NAMESPACE_END
