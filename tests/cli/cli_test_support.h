// Helpers of the fpctool tests: running the built program (FPCTOOL_PATH) in a scratch folder
// (run_program.h runs the stock tools), and checking failed runs.
#pragma once

#include "run_program.h"
#include "test_support.h"

#include <fpc/deep_image.h>

#include <initializer_list>
#include <set>
#include <string>
#include <vector>

namespace fpc_cli_test {

using fpc_test::read_text;
using fpc_test::run_program;
using fpc_test::RunResult;
using fpc_test::shell_quote;
using fpc_test::test_dir;
using fpc_test::write_text;

/// Runs fpctool.
RunResult run_fpctool(const std::string& dir, const std::vector<std::string>& args);
/// Runs fpctool with stderr on a terminal (through `script`), so that it draws its progress
/// bar; what the terminal showed comes back in `out`.
RunResult run_fpctool_on_terminal(const std::string& dir, const std::vector<std::string>& args);

/// A file of tests/data/deep.
std::string deep(const std::string& name);

/// A 4 x 3 deep image with float R, G, B, A, Z: two samples a pixel, colour and alpha 0.25,
/// Z 1 then 2; tests plant bad values in it.
fpc::DeepImage small_deep_image();

/// The files in a folder, by name.
std::set<std::string> listing(const std::string& dir);

/// Whether a run failed only because the CUDA backend cannot run here: exit status 1 and
/// fpctool's one-line Error(NoDevice) message for --backend cuda (this build has no CUDA
/// backend, or no usable CUDA device), nothing else.
bool failed_for_no_cuda_device(const RunResult& run);

/// Checks a failed run: the expected status, one line "fpctool: error: ..." naming every
/// `mentions`, no crash and no hang.
void expect_failure(const RunResult& run, int status, std::initializer_list<std::string> mentions);

} // namespace fpc_cli_test
