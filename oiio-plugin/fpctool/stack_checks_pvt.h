// The command-line checks that need the whole line: the stack each command finds, output
// formats and types, outputs over inputs, something to do.
#pragma once

#include "command_line_pvt.h"

#include <fpc/config.h>

FPC_NAMESPACE_BEGIN
namespace oiio {

/// Throws UsageError when `program` cannot run (see parse_command_line).
void check_program(const Program& program);

/// Whether two paths name the same file (or would, once the second is created).
bool same_file(const std::string& a, const std::string& b);

/// The file names a command reads (-i) or writes (-o, --heatmap, ...), which frame wildcards
/// apply to.
bool reads_file(const Command& command);
bool writes_file(const Command& command);

} // namespace oiio
FPC_NAMESPACE_END
