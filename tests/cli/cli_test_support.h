// Helpers of the fpctool tests: running the built program (FPCTOOL_PATH) and stock tools
// (oiiotool, ocioconvert, ...) in a scratch folder, and checking failed runs.
#pragma once

#include <initializer_list>
#include <set>
#include <string>
#include <vector>

namespace fpc_cli_test {

/// What one run of a program did.
struct RunResult {
    int status = -1; ///< exit status; 128 + signal when killed
    std::string out;
    std::string err;
};

std::string read_text(const std::string& path);
void write_text(const std::string& path, const std::string& text);
std::string shell_quote(const std::string& arg);

/// A scratch folder named after the running test.
std::string test_dir();

/// Runs `program` with `args` under `timeout 60`; stdout and stderr go to files in `dir`.
RunResult run_program(const std::string& dir, const std::string& program,
                      const std::vector<std::string>& args);
/// Runs fpctool.
RunResult run_fpctool(const std::string& dir, const std::vector<std::string>& args);
/// Runs fpctool with stderr on a terminal (through `script`), so that it draws its progress
/// bar; what the terminal showed comes back in `out`.
RunResult run_fpctool_on_terminal(const std::string& dir, const std::vector<std::string>& args);

/// A file of tests/data/deep.
std::string deep(const std::string& name);

/// The files in a folder, by name.
std::set<std::string> listing(const std::string& dir);

/// Checks a failed run: the expected status, one line "fpctool: error: ..." naming every
/// `mentions`, no crash and no hang.
void expect_failure(const RunResult& run, int status, std::initializer_list<std::string> mentions);

} // namespace fpc_cli_test
