// Runs fpctool's commands once, on one image stack: the whole line for a single image, or one
// frame of a sequence (names already substituted).
#pragma once

#include "command_line_pvt.h"
#include "commands_pvt.h"

#include <fpc/config.h>

#include <iosfwd>
#include <vector>

FPC_NAMESPACE_BEGIN
namespace oiio {

/// Runs `commands` in order. --info and --stats (settings) print each input once, when a command
/// first needs it or at the end. Text goes to `out`; long commands report rows to `progress`.
/// Throws Error (or UsageError) at the first failure; outputs written before it stay.
void run_frame(const std::vector<Command>& commands, const Settings& settings, std::ostream& out,
               const RowProgress& progress);

} // namespace oiio
FPC_NAMESPACE_END
