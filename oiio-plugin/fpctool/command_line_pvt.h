// fpctool's command line: oiiotool-style options parsed into one Options value.
#pragma once

#include <fpc/config.h>
#include <fpc/exec.h>
#include <fpc/flatten.h>

#include <stdexcept>
#include <string>
#include <vector>

FPC_NAMESPACE_BEGIN
namespace oiio {

/// A command line that cannot run: fpctool prints the message and exits with status 2.
class UsageError : public std::runtime_error {
public:
    using std::runtime_error::runtime_error;
};

/// What one fpctool run does, in this order: print the header, print the statistics, flatten
/// and write every output.
struct Options {
    std::string input;
    bool info = false;
    bool stats = false;
    bool flatten = false;
    std::vector<std::string> outputs; ///< flat images to write (after --flatten)
    PixelType exr_type =
        PixelType::Float;  ///< -d: type of the colour, alpha and Z channels of EXR outputs
    int part = -1;         ///< --part N; -1 when not given
    std::string part_name; ///< --part NAME
    Backend backend = Backend::Auto;
    Schedule schedule = Schedule::Auto;
    int threads = 0; ///< 0 = one per core
    bool verbose = false;
    bool help = false;
    bool version = false;

    bool part_given() const { return part >= 0 || !part_name.empty(); }
};

/// Parses the arguments after the program name. Throws UsageError for unknown options (with a
/// suggestion), missing or bad values, and combinations that cannot run. A run with --help or
/// --version needs nothing else.
Options parse_command_line(const std::vector<std::string>& args);

/// The text of --help.
std::string help_text();
/// The text of --version.
std::string version_text();

} // namespace oiio
FPC_NAMESPACE_END
