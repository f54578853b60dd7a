// Runs fpctool's commands once, on one image stack: the whole line for a single image, or one
// frame of a sequence (names already substituted).
#pragma once

#include "command_line_pvt.h"
#include "commands_pvt.h"

#include <fpc/config.h>

#include <functional>
#include <iosfwd>
#include <string>
#include <vector>

FPC_NAMESPACE_BEGIN
namespace oiio {

/// How far a line is: `done` of `total` units (rows of a streamed flatten, or commands when the
/// line holds images in memory, see counts_commands) and the command running ("--tidy"; empty
/// when rows are counted). May be empty.
using LineProgress = std::function<void(double done, double total, const std::string& running)>;

/// Whether a line's progress counts commands: it merges, holds out, tidies or resizes, work
/// on whole images in memory that reports nothing while it runs. Otherwise it counts the rows
/// of its streamed flattens (a line with none reports nothing).
bool counts_commands(const std::vector<Command>& commands);

/// Runs `commands` in order. --info and --stats (settings) print each input once, when a command
/// first needs it or at the end. Text goes to `out`; how far it is to `progress`: when counting
/// commands, each command that reads, computes or writes images is one unit, reported when it
/// starts (with its name) and ends, a streamed flatten's rows a fraction of its unit.
/// Throws Error (or UsageError) at the first failure; outputs written before it stay.
void run_frame(const std::vector<Command>& commands, const Settings& settings, std::ostream& out,
               const LineProgress& progress);

} // namespace oiio
FPC_NAMESPACE_END
