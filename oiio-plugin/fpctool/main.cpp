// fpctool: flatten, merge and inspect OpenEXR deep images from the command line (oiiotool's
// command model; command_line_pvt.h).
#include "command_line_pvt.h"
#include "program_runner_pvt.h"

#include <fpc/error.h>

#include <exception>
#include <iostream>
#include <new>
#include <string>
#include <vector>

namespace {

int run(const std::vector<std::string>& args)
{
    using namespace fpc::oiio;
    const Program program = parse_command_line(args);
    if (program.settings.help) {
        std::cout << help_text();
        return 0;
    }
    if (program.settings.version) {
        std::cout << version_text();
        return 0;
    }
    return run_program(program);
}

} // namespace

int main(int argc, char** argv)
{
    using fpc::oiio::print_error;
    try {
        return run(std::vector<std::string>(argv + 1, argv + argc));
    } catch (const fpc::oiio::UsageError& e) {
        print_error(e.what());
        return fpc::oiio::k_exit_usage;
    } catch (const fpc::Error& e) {
        print_error(e.what());
    } catch (const std::bad_alloc&) {
        print_error("out of memory");
    } catch (const std::exception& e) {
        print_error(e.what());
    } catch (...) {
        print_error("unexpected failure");
    }
    return fpc::oiio::k_exit_error;
}
