// fpctool: flatten and inspect OpenEXR deep images from the command line (oiiotool syntax).
#include "command_line_pvt.h"
#include "commands_pvt.h"
#include "flat_output_pvt.h"

#include <fpc/error.h>

#include <tbb/global_control.h>

#include <algorithm>
#include <exception>
#include <filesystem>
#include <iostream>
#include <memory>
#include <string>
#include <system_error>
#include <vector>

namespace {

/// Exit statuses.
constexpr int k_exit_error = 1;
constexpr int k_exit_usage = 2;

/// Prints `fpctool: error: <message>` as one line on stderr.
int fail(std::string message, int status)
{
    std::replace(message.begin(), message.end(), '\n', ' ');
    std::cout.flush();
    std::cerr << "fpctool: error: " << message << std::endl;
    return status;
}

int run(const std::vector<std::string>& args)
{
    using namespace fpc::oiio;
    const Options options = parse_command_line(args);
    if (options.help) {
        std::cout << help_text();
        return 0;
    }
    if (options.version) {
        std::cout << version_text();
        return 0;
    }
    for (const std::string& output : options.outputs)
        check_output_path(output);
    std::error_code ec;
    if (!std::filesystem::exists(options.input, ec))
        throw fpc::Error(fpc::ErrorCode::Io, "cannot open \"" + options.input + "\": no such file");
    std::unique_ptr<tbb::global_control> thread_limit;
    if (options.threads > 0)
        thread_limit = std::make_unique<tbb::global_control>(
            tbb::global_control::max_allowed_parallelism, size_t(options.threads));
    if (options.info)
        print_info(options, std::cout);
    if (options.stats)
        print_stats(options, std::cout);
    if (options.flatten)
        run_flatten(options, std::cout);
    return 0;
}

} // namespace

int main(int argc, char** argv)
{
    try {
        return run(std::vector<std::string>(argv + 1, argv + argc));
    } catch (const fpc::oiio::UsageError& e) {
        return fail(e.what(), k_exit_usage);
    } catch (const fpc::Error& e) {
        return fail(e.what(), k_exit_error);
    } catch (const std::bad_alloc&) {
        return fail("out of memory", k_exit_error);
    } catch (const std::exception& e) {
        return fail(e.what(), k_exit_error);
    } catch (...) {
        return fail("unexpected failure", k_exit_error);
    }
}
