#include "flat_output_pvt.h"
#include "frame_runner_pvt.h"
#include "frame_sequence_pvt.h"
#include "program_runner_pvt.h"
#include "progress_pvt.h"
#include "stack_checks_pvt.h"

#include <fpc/error.h>
#include <fpc/exr_reader.h>

#include <tbb/global_control.h>

#include <algorithm>
#include <atomic>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <mutex>
#include <sstream>
#include <thread>
#include <vector>

FPC_NAMESPACE_BEGIN
namespace oiio {

namespace {

/// Deep samples in memory take about this many times their compressed size in the file
/// (RGBA + Z floats, zips): what a frame that reads its input whole may need.
constexpr double k_deep_expansion = 6.0;

/// The frames to run, and the commands with names that carry their own range rewritten.
struct Frames {
    bool sequence = false;
    std::vector<int> numbers;
    std::vector<Command> commands;
};

bool has_wildcard(const Command& command)
{
    return (reads_file(command) || writes_file(command)) && has_frame_wildcard(command.args[0]);
}

Frames resolve_frames(const Program& program)
{
    Frames frames;
    frames.commands = program.commands;
    for (Command& command : frames.commands) {
        if (!has_wildcard(command))
            continue;
        frames.sequence = true;
        NamedRange named = split_named_range(command.args[0]);
        if (!named.frames.empty() && frames.numbers.empty())
            frames.numbers = named.frames;
        command.args[0] = named.name;
    }
    if (!frames.sequence)
        return frames;
    if (!program.settings.frames.empty())
        frames.numbers = parse_frame_range(program.settings.frames);
    if (frames.numbers.empty())
        for (const Command& command : frames.commands)
            if (reads_file(command) && has_frame_wildcard(command.args[0])) {
                frames.numbers = frames_on_disk(command.args[0]);
                if (frames.numbers.empty())
                    throw Error(ErrorCode::Io, "no files match \"" + command.args[0] +
                                                   "\" (give --frames to name the frames)");
                break;
            }
    if (frames.numbers.empty())
        throw UsageError("the output names have a frame wildcard but no input does: give "
                         "--frames");
    return frames;
}

std::vector<Command> frame_commands(const std::vector<Command>& commands, int frame)
{
    std::vector<Command> result = commands;
    for (Command& command : result)
        if (has_wildcard(command))
            command.args[0] = substitute_frame(command.args[0], frame);
    return result;
}

/// Checks every output name (folder, format) before any work.
void check_outputs(const std::vector<Command>& commands)
{
    for (const Command& command : commands)
        if (writes_file(command))
            check_output_path(command.args[0]);
}

uint64_t available_memory()
{
    std::ifstream meminfo("/proc/meminfo");
    std::string key;
    uint64_t kib = 0;
    std::string unit;
    while (meminfo >> key >> kib >> unit)
        if (key == "MemAvailable:")
            return kib * 1024;
    return uint64_t(4) << 30;
}

/// Bytes one frame may need: its inputs read whole plus the flat images (a guess from the
/// first frame's files; frames of a sequence are alike).
double frame_bytes(const std::vector<Command>& commands)
{
    double bytes = 0;
    for (const Command& command : commands) {
        if (!reads_file(command))
            continue;
        std::error_code ec;
        const auto size = std::filesystem::file_size(command.args[0], ec);
        if (ec)
            continue;
        bytes += double(size) * k_deep_expansion;
        try {
            for (const ExrPartInfo& part : read_exr_parts(command.args[0]))
                bytes += double(part.data_window.area()) * double(part.channels.size()) * 4.0;
        } catch (const Error&) {
            // the frame itself will report the file
        }
    }
    return std::max(bytes, 1.0);
}

size_t frames_in_parallel(const std::vector<Command>& first_frame, size_t frames, int threads)
{
    const size_t cores =
        threads > 0 ? size_t(threads) : std::max<size_t>(1, std::thread::hardware_concurrency());
    const double budget = double(available_memory()) / 2;
    const size_t by_memory = size_t(std::max(1.0, budget / frame_bytes(first_frame)));
    return std::max<size_t>(1, std::min({cores, frames, by_memory}));
}

int run_single(const Program& program, const std::vector<Command>& commands)
{
    Progress progress(!program.settings.quiet && Progress::stderr_is_terminal(),
                      counts_commands(commands) ? "commands" : "rows", 1, 0.0);
    TextAboveProgress text(progress);
    run_frame(commands, program.settings, text,
              [&progress](double done, double all, const std::string& running) {
                  progress.update(0, done, all, running);
              });
    return 0;
}

/// Runs the frames of a sequence, `parallel` at a time; prints each frame's text and errors in
/// frame order as soon as the frames before it are done.
int run_sequence(const Program& program, const Frames& frames, size_t parallel)
{
    const size_t count = frames.numbers.size();
    Progress progress(!program.settings.quiet && Progress::stderr_is_terminal(), "frames", count,
                      1.0);
    std::vector<std::string> texts(count), errors(count);
    std::vector<bool> done(count, false);
    size_t next_to_print = 0;
    std::mutex print_mutex;
    const auto finish = [&](size_t i) {
        std::lock_guard<std::mutex> lock(print_mutex);
        done[i] = true;
        progress.print_above([&] {
            for (; next_to_print < count && done[next_to_print]; ++next_to_print) {
                std::cout << texts[next_to_print] << std::flush;
                if (!errors[next_to_print].empty())
                    print_error("frame " + std::to_string(frames.numbers[next_to_print]) + ": " +
                                errors[next_to_print]);
            }
        });
    };
    std::atomic<size_t> next{0};
    const auto worker = [&] {
        for (size_t i = next++; i < count; i = next++) {
            std::ostringstream text;
            try {
                run_frame(frame_commands(frames.commands, frames.numbers[i]), program.settings,
                          text, [&progress, i](double part, double all, const std::string&) {
                              progress.update(i, all > 0 ? part / all : 0.0, 1.0);
                          });
            } catch (const std::exception& e) {
                errors[i] = e.what();
            }
            progress.update(i, 1.0, 1.0);
            texts[i] = text.str();
            finish(i);
        }
    };
    std::vector<std::thread> workers;
    for (size_t w = 1; w < parallel; ++w)
        workers.emplace_back(worker);
    worker();
    for (std::thread& t : workers)
        t.join();
    const size_t failed =
        size_t(std::count_if(errors.begin(), errors.end(), [](auto& e) { return !e.empty(); }));
    if (failed == 0)
        return 0;
    progress.print_above([&] {
        print_error(std::to_string(failed) + " of " + std::to_string(count) + " frames failed");
    });
    return k_exit_error;
}

} // namespace

void print_error(std::string message)
{
    std::replace(message.begin(), message.end(), '\n', ' ');
    std::cout.flush();
    std::cerr << "fpctool: error: " << message << std::endl;
}

int run_program(const Program& program)
{
    std::unique_ptr<tbb::global_control> thread_limit;
    if (program.settings.threads > 0)
        thread_limit = std::make_unique<tbb::global_control>(
            tbb::global_control::max_allowed_parallelism, size_t(program.settings.threads));
    const Frames frames = resolve_frames(program);
    if (!frames.sequence) {
        check_outputs(frames.commands);
        return run_single(program, frames.commands);
    }
    const std::vector<Command> first = frame_commands(frames.commands, frames.numbers.front());
    check_outputs(first);
    const size_t parallel =
        frames_in_parallel(first, frames.numbers.size(), program.settings.threads);
    if (program.settings.verbose && !program.settings.quiet)
        std::cout << frames.numbers.size() << " frames, " << parallel << " at a time\n";
    return run_sequence(program, frames, parallel);
}

} // namespace oiio
FPC_NAMESPACE_END
