/// fpc_table1: the paper's Table 1 rebuilt on fpc's flatten.
///
///   fpc_table1 [--size paper|small] [--reps R] [--threads T] [--sorted] [--rows LIST]
///
/// For each of the paper's four fragment sources (samples/: fpc-particles, fpc-volume,
/// fpc-reyes, fpc-polygon, at settings near the paper's sizes), renders the fragments in
/// memory, then times composite + box filter with the fragment-parallel (FPC) and the
/// pixel-parallel (PPC) schedule: fpc::flatten with Schedule::Fragment / Schedule::Pixel on the
/// CPU (Backend::Cpu, every core unless --threads), and on the GPU (Backend::Cuda) when fpc was
/// built with CUDA and a device is present; otherwise the GPU columns say "-" and the header
/// says why. The Reyes source is supersampled (4 x 4 subpixels): its filter step is
/// fpc::resample of the flattened subpixels with a box of one output pixel at a quarter of the
/// resolution (the mean of each pixel's 16 subpixels, the paper's filter; resample runs on the
/// CPU for either backend). fpc::flatten_filtered's merged form would do both in one pass, but
/// it has one schedule of its own, so it cannot show FPC against PPC. The other sources are
/// flattened at their own resolution, where the box filter is the identity. Samples are stored as
/// rendered (unsorted, as the paper treats them: the sort is part of the time) unless --sorted.
/// Each time is the median of --reps runs (default 5) after one warm-up; GPU times go through
/// fpc::flatten on host images, so they include the copies to and from the device (the paper's
/// were device-resident). Printed in the paper's layout, with the paper's numbers beside ours.
/// --size small renders every source at about a sixteenth of its size (a quick check).
/// Links only fpc::core (and the generators' fpc_samples): no OpenImageIO.
#include "options.h"
#include "particles.h"
#include "polygon.h"
#include "reyes.h"
#include "scene.h"
#include "volume.h"

#include <fpc/error.h>
#include <fpc/exec.h>
#include <fpc/filter.h>
#include <fpc/flatten.h>
#include <fpc/resample.h>

#include <algorithm>
#include <cctype>
#include <chrono>
#include <cstdio>
#include <exception>
#include <memory>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

namespace {

/// One row of the paper's Table 1 and how to rebuild it.
struct Row {
    const char* application;
    const char* paper_fragments;
    const char* paper_depth;
    double paper_fpc_ms;
    double paper_ppc_ms;
    const char* program;    ///< the generator that writes the same input as a file
    const char* paper_args; ///< its options at the paper's size
    const char* small_args; ///< and at about a sixteenth of it
};

const Row kRows[] = {
    {"Particles", "2.9M", "400", 58.0, 440.0, "fpc-particles", "--view front",
     "--view front --width 128 --height 128"},
    {"Volume", "2.8M", "256", 60.0, 143.0, "fpc-volume", "",
     "--width 128 --height 128 --voxels 64"},
    {"Reyes (grass)", "0.88M", "~40", 18.0, 15.0, "fpc-reyes", "", "--width 64 --height 48"},
    {"Polygon", "1.1M", "34", 22.0, 21.0, "fpc-polygon", "", "--width 256 --height 192"},
};

std::unique_ptr<fpc_samples::Scene> make_scene(const std::string& program)
{
    if (program == "fpc-particles")
        return std::make_unique<fpc_samples::ParticlesScene>();
    if (program == "fpc-volume")
        return std::make_unique<fpc_samples::VolumeScene>();
    if (program == "fpc-reyes")
        return std::make_unique<fpc_samples::ReyesScene>();
    return std::make_unique<fpc_samples::PolygonScene>();
}

struct Settings {
    bool small = false;
    int reps = 5;
    int threads = 0;
    bool sorted = false;
    std::vector<std::string> rows; ///< application names to run; empty: all
};

[[noreturn]] void bad_argument(const std::string& message)
{
    throw fpc::Error(fpc::ErrorCode::InvalidArgument, message);
}

/// Reads the command line into `s`; false after printing the help for --help.
bool parse_settings(int argc, char** argv, Settings& s)
{
    std::string size = "paper", rows;
    fpc_samples::OptionParser parser(
        "fpc_table1", "The paper's Table 1: composite times of its four fragment sources "
                      "(bench/table1.cpp tells how).");
    parser.add_choice("--size", &size, {"paper", "small"},
                      "the paper's sizes, or about a sixteenth of them (a quick check)");
    parser.add_int("--reps", "N", &s.reps, 1, 1000, "timed runs per cell; the median is printed");
    parser.add_int("--threads", "N", &s.threads, 0, 4096, "CPU threads (0: every core)");
    parser.add_flag("--sorted", &s.sorted, "tidy inputs (the sort is not timed)");
    parser.add_string("--rows", "A,B,...", &rows,
                      "the applications to run, by first word (default: all)");
    if (!parser.parse(argc, argv)) {
        std::fputs(parser.help().c_str(), stdout);
        return false;
    }
    s.small = size == "small";
    std::stringstream list(rows);
    for (std::string name; std::getline(list, name, ',');)
        s.rows.push_back(name);
    return true;
}

std::vector<std::string> split_words(const std::string& text)
{
    std::vector<std::string> words;
    std::stringstream in(text);
    std::string word;
    while (in >> word)
        words.push_back(word);
    return words;
}

/// Lower-case first word of an application name ("reyes" for "Reyes (grass)").
std::string row_key(const Row& row)
{
    std::string key = split_words(row.application)[0];
    std::transform(key.begin(), key.end(), key.begin(),
                   [](unsigned char c) { return char(std::tolower(c)); });
    return key;
}

/// One input of the table: the deep image and what is needed to flatten it.
struct Input {
    fpc::DeepImage deep;
    uint64_t fragments = 0;
    uint32_t max_depth = 0;
    int supersampling = 1;
    fpc::Box2i frame; ///< the output display window
};

Input render(const Row& row, const Settings& settings)
{
    const std::unique_ptr<fpc_samples::Scene> scene = make_scene(row.program);
    fpc_samples::GeneratorSettings generator;
    if (!fpc_samples::parse_generator_options(
            *scene, split_words(settings.small ? row.small_args : row.paper_args), generator))
        bad_argument("the settings of a row asked for --help");
    const fpc_samples::Fragments fragments(scene->render(generator.frame));
    Input input;
    input.fragments = fragments.size();
    input.max_depth = fragments.max_depth();
    input.supersampling = scene->supersampling();
    input.frame = {0, 0, generator.frame.width - 1, generator.frame.height - 1};
    input.deep = fpc_samples::to_deep_image(fragments, settings.sorted
                                                           ? fpc_samples::SampleOrder::FrontToBack
                                                           : fpc_samples::SampleOrder::AsRendered);
    return input;
}

/// Milliseconds of one composite + box filter of `input`: the median of `reps` after a warm-up.
double time_ms(const Input& input, fpc::Schedule schedule, const fpc::Exec& exec, int reps)
{
    fpc::FlattenOptions options;
    options.schedule = schedule;
    fpc::FlatImage flat = fpc::make_flat_image(input.deep);
    fpc::ResampleOptions box; // the Reyes filter step: subpixels to the frame
    box.filter = fpc::make_filter("box", 1.0f);
    box.display_window = input.frame;
    const auto once = [&] {
        fpc::flatten(flat, input.deep, options, exec);
        if (input.supersampling > 1)
            fpc::resample(flat, box, exec);
    };
    once();
    std::vector<double> ms;
    for (int r = 0; r < reps; ++r) {
        const auto start = std::chrono::steady_clock::now();
        once();
        ms.push_back(
            std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start)
                .count());
    }
    std::sort(ms.begin(), ms.end());
    return ms[ms.size() / 2];
}

std::string millions(uint64_t n)
{
    char text[32];
    std::snprintf(text, sizeof text, n >= 100000 ? "%.2fM" : "%.3fM", double(n) / 1e6);
    return text;
}

std::string ms_text(double ms)
{
    if (ms < 0.0)
        return "-";
    char text[32];
    std::snprintf(text, sizeof text, ms < 10.0 ? "%.2f ms" : "%.0f ms", ms);
    return text;
}

void run(const Settings& settings)
{
    const bool gpu = fpc::cuda_available();
    const fpc::Exec cpu{fpc::Backend::Cpu, settings.threads};
    const fpc::Exec cuda{fpc::Backend::Cuda, settings.threads};
    const unsigned cores = std::thread::hardware_concurrency();
    for (const std::string& name : settings.rows)
        if (std::none_of(std::begin(kRows), std::end(kRows),
                         [&](const Row& row) { return row_key(row) == name; }))
            bad_argument("option \"--rows\": \"" + name +
                         "\" is not one of particles, volume, reyes, polygon");
    std::printf("Table 1 rebuilt (fpc_table1%s%s): composite + box filter, median of %d runs "
                "after a warm-up.\n",
                settings.small ? " --size small" : "", settings.sorted ? " --sorted" : "",
                settings.reps);
    std::printf("Input: %s. CPU: fpc::flatten, Backend::Cpu, %s threads (%u cores seen).\n",
                settings.sorted ? "sorted (tidy)" : "as rendered (unsorted: the sort is timed)",
                settings.threads ? std::to_string(settings.threads).c_str() : "all", cores);
    std::printf("GPU: %s\n",
                gpu ? "fpc::flatten, Backend::Cuda, host images (copies to and from the device "
                      "included)"
                    : "none (fpc built without CUDA or no CUDA device): GPU columns skipped");
    std::printf("Paper: NVIDIA GTX 280, CUDA + CUDPP, fragments resident on the device.\n\n");
    std::printf("%-14s %-17s %-13s %-31s %-31s\n", "Application", "Fragments", "Max depth",
                "FPC time", "PPC time");
    std::printf("%-14s %-8s %-8s %-6s %-6s %-10s %-10s %-9s %-10s %-10s %-9s\n", "", "here",
                "paper", "here", "paper", "CPU", "GPU", "paper", "CPU", "GPU", "paper");
    std::fflush(stdout);
    for (const Row& row : kRows) {
        if (!settings.rows.empty() && std::find(settings.rows.begin(), settings.rows.end(),
                                                row_key(row)) == settings.rows.end())
            continue;
        const Input input = render(row, settings);
        const double fpc_cpu = time_ms(input, fpc::Schedule::Fragment, cpu, settings.reps);
        const double ppc_cpu = time_ms(input, fpc::Schedule::Pixel, cpu, settings.reps);
        const double fpc_gpu =
            gpu ? time_ms(input, fpc::Schedule::Fragment, cuda, settings.reps) : -1.0;
        const double ppc_gpu =
            gpu ? time_ms(input, fpc::Schedule::Pixel, cuda, settings.reps) : -1.0;
        std::printf("%-14s %-8s %-8s %-6u %-6s %-10s %-10s %-9s %-10s %-10s %-9s\n",
                    row.application, millions(input.fragments).c_str(), row.paper_fragments,
                    input.max_depth, row.paper_depth, ms_text(fpc_cpu).c_str(),
                    ms_text(fpc_gpu).c_str(), ms_text(row.paper_fpc_ms).c_str(),
                    ms_text(ppc_cpu).c_str(), ms_text(ppc_gpu).c_str(),
                    ms_text(row.paper_ppc_ms).c_str());
        std::fflush(stdout);
    }
    std::printf("\nThe same inputs as files (add --as-rendered to store them unsorted):\n");
    for (const Row& row : kRows)
        std::printf(
            "  %s %s%s-o %s.exr\n", row.program, settings.small ? row.small_args : row.paper_args,
            *(settings.small ? row.small_args : row.paper_args) ? " " : "", row_key(row).c_str());
}

} // namespace

int main(int argc, char** argv)
{
    try {
        Settings settings;
        if (parse_settings(argc, argv, settings))
            run(settings);
        return 0;
    } catch (const std::exception& e) {
        std::fprintf(stderr, "fpc_table1: %s\n", e.what());
    }
    return 1;
}
