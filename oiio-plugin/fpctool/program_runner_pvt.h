// Runs a parsed command line: once, or once per frame of a sequence, frames in parallel as far
// as memory allows, with the progress bar and per-frame error reports.
#pragma once

#include "command_line_pvt.h"

#include <fpc/config.h>

#include <string>

FPC_NAMESPACE_BEGIN
namespace oiio {

/// Exit statuses.
constexpr int k_exit_error = 1;
constexpr int k_exit_usage = 2;

/// Prints `fpctool: error: <message>` as one line on stderr.
void print_error(std::string message);

/// Runs `program` and returns the exit status. A single run throws its error (Error, UsageError)
/// to the caller; a sequence reports each failing frame on stderr, runs the other frames, and
/// returns k_exit_error when any failed.
int run_program(const Program& program);

} // namespace oiio
FPC_NAMESPACE_END
