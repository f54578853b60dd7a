#include "cli_test_support.h"

#include "test_support.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>

namespace fpc_cli_test {

namespace fs = std::filesystem;

RunResult run_fpctool(const std::string& dir, const std::vector<std::string>& args)
{
    return run_program(dir, FPCTOOL_PATH, args);
}

RunResult run_fpctool_on_terminal(const std::string& dir, const std::vector<std::string>& args)
{
    // script(1) runs the command on a new pseudo-terminal and copies what it showed to stdout.
    return fpc_test::run_shell(dir, "timeout 60 script -qec " +
                                        shell_quote(fpc_test::command_line(FPCTOOL_PATH, args)) +
                                        " /dev/null");
}

fpc::DeepImage small_deep_image()
{
    const fpc::Box2i window{0, 0, 3, 2};
    fpc::DeepImage image(window, window,
                         fpc::make_channel_table({{"R", fpc::PixelType::Float},
                                                  {"G", fpc::PixelType::Float},
                                                  {"B", fpc::PixelType::Float},
                                                  {"A", fpc::PixelType::Float},
                                                  {"Z", fpc::PixelType::Float}}));
    const std::vector<uint32_t> counts(12, 2);
    image.set_sample_counts(counts.data());
    for (uint64_t s = 0; s < image.sample_count(); ++s) {
        for (int c = 0; c < 4; ++c)
            image.floats(c)[s] = 0.25f;
        image.floats(4)[s] = 1.0f + float(s % 2);
    }
    return image;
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

bool failed_for_no_cuda_device(const RunResult& run)
{
    const std::string prefix = "fpctool: error: --backend cuda: ";
    const std::string no_backend = prefix + "this build of fpc has no CUDA backend\n";
    const std::string no_device = prefix + "no usable CUDA device (";
    const bool one_line = std::count(run.err.begin(), run.err.end(), '\n') == 1;
    return run.status == 1 && one_line &&
           (run.err == no_backend ||
            (run.err.rfind(no_device, 0) == 0 && run.err.size() > no_device.size() + 2 &&
             run.err.compare(run.err.size() - 2, 2, ")\n") == 0));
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
