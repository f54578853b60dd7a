// fpctool's commands: each one runs one action of an Options value.
#pragma once

#include "command_line_pvt.h"

#include <fpc/config.h>

#include <iosfwd>

FPC_NAMESPACE_BEGIN
namespace oiio {

/// --info: prints the header of every part of options.input.
void print_info(const Options& options, std::ostream& out);

/// --stats: prints DeepStats of the selected part, or of every deep part without --part.
/// Reads band by band, so memory stays bounded. Values are not validated.
void print_stats(const Options& options, std::ostream& out);

/// --flatten: flattens the selected part and writes every output. With options.verbose, logs
/// timings, bands, backend, schedule and the channels each output keeps and drops.
void run_flatten(const Options& options, std::ostream& log);

} // namespace oiio
FPC_NAMESPACE_END
