// fpc_bench_filtered: the cost of flatten_filtered over the plain flatten, per filter, on the
// CPU and, when a CUDA device is usable, on the GPU in the same run. Prints one row per filter
// and output size: median wall times over the rounds of the filtered and the plain flatten of
// each backend, and their ratio. The input is a synthetic deep image (points and volumes at
// increasing depth).
//
//   fpc_bench_filtered [--size WxH] [--samples MEAN] [--rounds N] [--threads N]
#include <fpc/error.h>
#include <fpc/exec.h>
#include <fpc/flatten.h>
#include <fpc/resample.h>

#include <algorithm>
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

namespace {

struct Options {
    int width = 1024;
    int height = 1024;
    double samples = 4.0;
    int rounds = 5;
    int threads = 0;
};

[[noreturn]] void usage(const std::string& why)
{
    std::fprintf(stderr,
                 "fpc_bench_filtered: %s\nusage: fpc_bench_filtered [--size WxH] [--samples MEAN] "
                 "[--rounds N] [--threads N]\n",
                 why.c_str());
    std::exit(2);
}

Options parse(int argc, char** argv)
{
    Options o;
    for (int i = 1; i < argc; ++i) {
        const std::string arg = argv[i];
        if (i + 1 >= argc)
            usage("missing value after " + arg);
        const std::string value = argv[++i];
        if (arg == "--size") {
            if (std::sscanf(value.c_str(), "%dx%d", &o.width, &o.height) != 2 || o.width < 4 ||
                o.height < 4)
                usage("bad --size \"" + value + "\"");
        } else if (arg == "--samples") {
            o.samples = std::atof(value.c_str());
            if (!(o.samples >= 1.0 && o.samples <= 1000.0))
                usage("bad --samples \"" + value + "\"");
        } else if (arg == "--rounds") {
            o.rounds = std::atoi(value.c_str());
            if (o.rounds < 1)
                usage("bad --rounds \"" + value + "\"");
        } else if (arg == "--threads") {
            o.threads = std::atoi(value.c_str());
        } else {
            usage("unknown option " + arg);
        }
    }
    return o;
}

uint64_t splitmix64(uint64_t& state)
{
    uint64_t z = (state += 0x9e3779b97f4a7c15ull);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
    return z ^ (z >> 31);
}

/// Premultiplied RGBA with Z and ZBack: 1 to 2 * mean - 1 samples per pixel at increasing
/// depth, a quarter of them volumes.
fpc::DeepImage make_input(const Options& o)
{
    const fpc::Box2i window{0, 0, o.width - 1, o.height - 1};
    fpc::DeepImage image(window, window,
                         fpc::make_channel_table({{"R"}, {"G"}, {"B"}, {"A"}, {"Z"}, {"ZBack"}}));
    uint64_t state = 1;
    const auto unit = [&] { return float(splitmix64(state) >> 40) / float(1 << 24); };
    std::vector<uint32_t> counts(size_t(image.pixel_count()));
    const uint32_t spread = uint32_t(2.0 * o.samples - 1.0);
    for (uint32_t& c : counts)
        c = 1 + uint32_t(splitmix64(state) % spread);
    image.set_sample_counts(counts.data());
    for (int64_t p = 0; p < image.pixel_count(); ++p) {
        float z = unit();
        for (uint64_t i = image.offsets()[p]; i < image.offsets()[p + 1]; ++i) {
            const float a = 0.05f + 0.9f * unit();
            image.floats(0)[i] = a * unit();
            image.floats(1)[i] = a * unit();
            image.floats(2)[i] = a * unit();
            image.floats(3)[i] = a;
            image.floats(4)[i] = z;
            image.floats(5)[i] = unit() < 0.25f ? z + 0.5f : z;
            z += 1.0f + unit();
        }
    }
    return image;
}

template <class F> double median_ms(int rounds, F&& f)
{
    std::vector<double> ms;
    for (int r = 0; r < rounds; ++r) {
        const auto t0 = std::chrono::steady_clock::now();
        f();
        ms.push_back(
            std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0)
                .count());
    }
    std::sort(ms.begin(), ms.end());
    return ms[ms.size() / 2];
}

/// Median times of one backend: the plain flatten and flatten_filtered, after one warm-up call
/// of each (the GPU's first call allocates its buffers).
struct Timing {
    double plain = 0.0;
    double filtered = 0.0;
};

Timing time_backend(const fpc::DeepImage& deep, const fpc::ResampleOptions& options,
                    const fpc::Exec& exec, int rounds)
{
    const auto plain = [&] {
        fpc::FlatImage flat = fpc::make_flat_image(deep);
        fpc::flatten(flat, deep, {}, exec);
    };
    const auto filtered = [&] { fpc::flatten_filtered(deep, options, {}, exec); };
    plain();
    filtered();
    return {median_ms(rounds, plain), median_ms(rounds, filtered)};
}

} // namespace

int main(int argc, char** argv)
{
    try {
        const Options o = parse(argc, argv);
        const fpc::Exec cpu{fpc::Backend::Cpu, o.threads};
        const fpc::Exec cuda{fpc::Backend::Cuda, o.threads};
        const bool gpu = fpc::cuda_available();
        const fpc::DeepImage deep = make_input(o);
        std::printf("input %dx%d, %.2f samples per pixel, %llu samples; %d rounds (median); "
                    "CPU%s\n",
                    o.width, o.height, double(deep.sample_count()) / double(deep.pixel_count()),
                    static_cast<unsigned long long>(deep.sample_count()), o.rounds,
                    gpu ? " and CUDA (host to host: upload, composite, filter, download)"
                        : " only (no CUDA device)");
        std::printf(
            "ratio = flatten_filtered / plain flatten, both measured beside each other\n\n");
        std::printf("%-16s %-6s %-7s %9s %9s %7s", "filter", "size", "CPU form", "CPU ms",
                    "plain ms", "ratio");
        if (gpu)
            std::printf(" %9s %9s %7s", "GPU ms", "plain ms", "ratio");
        std::printf("\n");
        for (const std::string& name : fpc::filter_names())
            for (const char* size : {"50%", "200%"}) {
                fpc::ResampleOptions options;
                options.filter = fpc::make_filter(name);
                options.display_window = fpc::parse_resolution(size, deep.display_window());
                const bool merged = fpc::flatten_filtered_is_merged(
                    deep.data_window(), deep.display_window(), options, {}, cpu);
                const Timing c = time_backend(deep, options, cpu, o.rounds);
                std::printf("%-16s %-6s %-7s %9.1f %9.1f %7.2f", name.c_str(), size,
                            merged ? "merged" : "gather", c.filtered, c.plain,
                            c.filtered / c.plain);
                if (gpu) {
                    const Timing g = time_backend(deep, options, cuda, o.rounds);
                    std::printf(" %9.2f %9.2f %7.2f", g.filtered, g.plain, g.filtered / g.plain);
                }
                std::printf("\n");
                std::fflush(stdout);
            }
        // The merged form against composite-then-gather for the same box (the gather forced
        // by clamp, which changes nothing for a box: its output is a mean of its taps).
        fpc::ResampleOptions box;
        box.filter = fpc::make_filter("box");
        box.display_window = fpc::parse_resolution("50%", deep.display_window());
        fpc::ResampleOptions box_gather = box;
        box_gather.clamp = true;
        const double merged =
            median_ms(o.rounds, [&] { fpc::flatten_filtered(deep, box, {}, cpu); });
        const double gather =
            median_ms(o.rounds, [&] { fpc::flatten_filtered(deep, box_gather, {}, cpu); });
        std::printf("\nCPU box 50%%: merged %.1f ms, composite then gather %.1f ms\n", merged,
                    gather);
    } catch (const fpc::Error& e) {
        std::fprintf(stderr, "fpc_bench_filtered: %s\n", e.what());
        return 1;
    }
    return 0;
}
