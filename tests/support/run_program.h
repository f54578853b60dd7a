// Running programs from a test as a user runs them: the built tools and stock ones (exrheader,
// oiiotool, ocioconvert, ...), with their stdout and stderr kept apart.
#pragma once

#include <string>
#include <vector>

namespace fpc_test {

/// What one run of a program did.
struct RunResult {
    int status = -1; ///< exit status; 128 + signal when killed
    std::string out;
    std::string err;
};

std::string read_text(const std::string& path);
void write_text(const std::string& path, const std::string& text);
std::string shell_quote(const std::string& arg);
/// `program` and `args`, each quoted for the shell.
std::string command_line(const std::string& program, const std::vector<std::string>& args);

/// Runs a shell command line; stdout and stderr go through files in `dir`, stdin is empty.
RunResult run_shell(const std::string& dir, const std::string& command_line);
/// Runs `program` with `args` under `timeout 60`.
RunResult run_program(const std::string& dir, const std::string& program,
                      const std::vector<std::string>& args);

} // namespace fpc_test
