#include "cli_test_support.h"

#include "test_support.h"

#include <gtest/gtest.h>
#include <sys/wait.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>

namespace fpc_cli_test {

namespace fs = std::filesystem;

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

std::string test_dir()
{
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    std::string name = std::string(info->test_suite_name()) + "." + info->name();
    std::replace(name.begin(), name.end(), '/', '_');
    return fpc_test::scratch_dir(name);
}

namespace {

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
    fs::remove(out);
    fs::remove(err);
    return run;
}

std::string command_line(const std::string& program, const std::vector<std::string>& args)
{
    std::string command = shell_quote(program);
    for (const std::string& a : args)
        command += " " + shell_quote(a);
    return command;
}

} // namespace

RunResult run_program(const std::string& dir, const std::string& program,
                      const std::vector<std::string>& args)
{
    return run_shell(dir, "timeout 60 " + command_line(program, args));
}

RunResult run_fpctool(const std::string& dir, const std::vector<std::string>& args)
{
    return run_program(dir, FPCTOOL_PATH, args);
}

RunResult run_fpctool_on_terminal(const std::string& dir, const std::vector<std::string>& args)
{
    // script(1) runs the command on a new pseudo-terminal and copies what it showed to stdout.
    return run_shell(dir, "timeout 60 script -qec " +
                              shell_quote(command_line(FPCTOOL_PATH, args)) + " /dev/null");
}

std::string deep(const std::string& name)
{
    return fpc_test::data_path("deep/" + name);
}

std::set<std::string> listing(const std::string& dir)
{
    std::set<std::string> names;
    for (const auto& entry : fs::directory_iterator(dir))
        names.insert(entry.path().filename().string());
    return names;
}

void expect_failure(const RunResult& run, int status, std::initializer_list<std::string> mentions)
{
    EXPECT_EQ(run.status, status) << "stderr: " << run.err;
    EXPECT_LT(run.status, 124) << "crashed or hung; stderr: " << run.err;
    EXPECT_EQ(run.err.rfind("fpctool: error: ", 0), 0u) << run.err;
    ASSERT_FALSE(run.err.empty());
    EXPECT_EQ(std::count(run.err.begin(), run.err.end(), '\n'), 1) << run.err;
    EXPECT_EQ(run.err.back(), '\n');
    for (const std::string& m : mentions)
        EXPECT_NE(run.err.find(m), std::string::npos) << "\"" << m << "\" not in: " << run.err;
}

} // namespace fpc_cli_test
