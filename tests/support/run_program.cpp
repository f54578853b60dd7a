#include "run_program.h"

#include <sys/wait.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>

namespace fpc_test {

std::string read_text(const std::string& path)
{
    std::ifstream in(path, std::ios::binary);
    return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

void write_text(const std::string& path, const std::string& text)
{
    std::ofstream(path, std::ios::binary) << text;
}

std::string shell_quote(const std::string& arg)
{
    std::string quoted = "'";
    for (char c : arg)
        quoted += c == '\'' ? std::string("'\\''") : std::string(1, c);
    return quoted + "'";
}

std::string command_line(const std::string& program, const std::vector<std::string>& args)
{
    std::string command = shell_quote(program);
    for (const std::string& a : args)
        command += " " + shell_quote(a);
    return command;
}

RunResult run_shell(const std::string& dir, const std::string& command_line)
{
    const std::string out = dir + "/.stdout";
    const std::string err = dir + "/.stderr";
    const std::string command =
        command_line + " >" + shell_quote(out) + " 2>" + shell_quote(err) + " </dev/null";
    const int raw = std::system(command.c_str());
    RunResult run;
    run.status = WIFEXITED(raw) ? WEXITSTATUS(raw) : 128 + WTERMSIG(raw);
    run.out = read_text(out);
    run.err = read_text(err);
    std::filesystem::remove(out);
    std::filesystem::remove(err);
    return run;
}

RunResult run_program(const std::string& dir, const std::string& program,
                      const std::vector<std::string>& args)
{
    return run_shell(dir, "timeout 60 " + command_line(program, args));
}

} // namespace fpc_test
