// fpctool's command line, as oiiotool spells it: image names and commands, read left to right.
// Inputs push an image on a stack, most commands act on the top image, -o writes it; commands
// take modifiers appended with colons (--flatten:zmode=opaque). Flags that concern the whole run
// (-v, -q, --info, --stats, --threads, --frames, ...) may stand anywhere.
#pragma once

#include <fpc/config.h>
#include <fpc/exec.h>
#include <fpc/flatten.h>
#include <fpc/validate.h>

#include <map>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

FPC_NAMESPACE_BEGIN
namespace oiio {

/// A command line that cannot run: fpctool prints the message and exits with status 2.
class UsageError : public std::runtime_error {
public:
    using std::runtime_error::runtime_error;
};

enum class CommandId {
    // Flags of the whole run.
    Help,
    Version,
    Verbose,
    Quiet,
    Info,
    Stats,
    Threads,
    Backend,
    Schedule,
    Frames,
    ColorConfig,
    Invalid,
    // Commands on the image stack, in command-line order.
    Input,
    Subimage,
    Flatten,
    Channels,
    Crop,
    DataType,
    Output,
    Heatmap,
    Histogram,
    DeepMerge,
    DeepHoldout,
    Tidy,
    Resize,
    IsColorSpace,
    ToColorSpace,
    ColorConvert,
    OcioDisplay,
    OcioLook,
};

/// One command of the line, with its arguments and modifiers as written.
struct Command {
    CommandId id;
    std::string name; ///< canonical spelling ("--flatten"), for messages
    std::vector<std::string> args;
    std::map<std::string, std::string> modifiers;

    /// The modifier's value, or `fallback` when it was not given.
    std::string modifier(const std::string& key, const std::string& fallback = "") const;
    /// A 0 or 1 modifier, 0 when it was not given (oiiotool 2.4's default); UsageError
    /// otherwise.
    bool flag(const std::string& key) const;
};

/// Flags of the whole run.
struct Settings {
    bool info = false;
    bool stats = false;
    bool verbose = false;
    bool quiet = false;
    bool help = false;
    bool version = false;
    Backend backend = Backend::Auto;
    Schedule schedule = Schedule::Auto;
    int threads = 0;         ///< 0 = one per core
    std::string frames;      ///< --frames, as written ("1001-1100"); empty when not given
    std::string colorconfig; ///< --colorconfig FILE; empty when not given
    InvalidPolicy invalid = InvalidPolicy::Error; ///< --invalid: what to do with bad samples
};

/// A parsed and checked command line.
struct Program {
    Settings settings;
    std::vector<Command> commands; ///< stack commands, in order
};

/// Parses the arguments after the program name and checks that they can run: known commands
/// and modifiers, values that parse, an image on the stack for every command that needs one,
/// deep or flat as the command needs it, something to do, no output over an input. Throws
/// UsageError with a one-line message (unknown names get the nearest known one as a suggestion).
/// A run with --help or --version needs nothing else.
Program parse_command_line(const std::vector<std::string>& args);

/// Parses a whole number in [0, max] for `what` (a command or modifier name).
int parse_count(std::string_view what, const std::string& value, int max);

/// The text of --help.
std::string help_text();
/// The text of --version.
std::string version_text();

} // namespace oiio
FPC_NAMESPACE_END
