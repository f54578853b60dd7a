/// fpc_gpu_bench: the GPU measurements of docs/PERFORMANCE.md, "GPU".
///
///   fpc_gpu_bench fig4 [--fragments 1M,64M] [--depths 1,2,4,...,4096] [--reps R] [--cpu]
///                      [--csv FILE]
///                      [--policy POLICY]
///                      [--opaque SHARE] [--order sorted|unsorted] [--auto-only] [--tail N]
///       The paper's Figure 4: a fixed number of fragments (R, G, B, A half and Z float, point
///       samples at distinct depths) scattered at random over a screen region whose size sets the
///       mean depth complexity. Fragments per second of the GPU schedules (device-resident: data
///       uploaded once, results left on the device; composite + box at the input resolution) and,
///       with --cpu, of fpc::flatten on the CPU (Backend::Cpu, every core), sorted and unsorted.
///       Each GPU result is also given as a fraction of the roofline: the bytes that must move
///       once (20 per fragment read, 4 + 20 per pixel for offsets and RGBA + Z written) over the
///       device-to-device copy bandwidth measured in the same run. --policy sets Auto's
///       GpuSchedulePolicy thresholds, to measure candidates side by side, as
///       MEAN,UNSORTED_MEAN,MAX_DEPTH[,MIN_PIXELS[,ONE_PASS_MEAN[,CLASSIFY_MEAN
///       [,UNSORTED_WALK_MIN[,UNSORTED_WALK_MAX[,WARP_PIXEL_MEAN[,WARP_PIXEL_MIN_PIXELS
///       [,WARP_PIXEL_MAX_PIXELS[,WARP_PIXEL_MAX_DEPTH_SHARE[,DEEP_ONE_PASS
///       [,DEEP_REST_MAX_PIXELS[,DEEP_SORT_MAX_MEAN[,DEEP_PASS_MIN_MEAN[,DEEP_BLOCK_MIN_MEAN
///       [,DEEP_BLOCK_MAX_DEPTH_SHARE[,UNSORTED_ONE_PASS_MEAN
///       [,THREAD_PIXEL_MAX_DEPTH_SHARE[,SMALL_ONE_PASS_MEAN[,SMALL_ONE_PASS_MAX_PIXELS]]]]]]]]]]]]]]]]]]]]
///       (flatten_cuda_pvt.h; DEEP_ONE_PASS 0 or 1);
///       --opaque makes that share of the samples opaque (alpha 1), where the schedules may stop
///       reading a pixel.
///       --order keeps one of the two inputs and --auto-only times Auto alone (PPC and FPC print
///       0), so that a profiler's kernel list is one schedule's runs: 2 warm-ups + R. --tail
///       gives the middle pixel N samples: what one long pixel costs a schedule.
///   fpc_gpu_bench sorts [--fragments 16M] [--depths ...]
///       Sort methods on the same unsorted data: the backend's binned sort, CUB's segmented sort
///       (64- and 32-bit keys) and a global radix sort on (pixel, Z).
///   fpc_gpu_bench filtered [--fragments 16M] [--depth 8] [--reps 7] [--cpu]
///       flatten_filtered's cost over the plain flatten, per filter (OpenImageIO's 17) and output
///       size (50%, 200%), on fig4's input at one depth. GPU, device-resident (data uploaded
///       once, nothing downloaded): plain = Flattener::run; filtered = what cuda::flatten_filtered
///       does between its upload and its download, in the form it takes (column "form"):
///       merged = run, then the merged gather from the Flattener's outputs (the whole input is
///       one chunk); gather = run, copy into the Resampler's input, filter. With --cpu, beside
///       it: fpc::flatten against fpc::flatten_filtered on the CPU (Backend::Cpu, every core,
///       host memory).
///   fpc_gpu_bench file IN.exr OUT_DIR
///       End to end: decode only, then flatten_exr_file + write_flat_exr with CUDA and with the
///       CPU (every core); prints how much of the GPU work hid behind decoding.
#include "cuda/flatten_cuda.h"
#include "cuda/flatten_cuda_pvt.h"
#include "cuda/resample_cuda_pvt.h"
#include "gpu_bench_pvt.h"
#include "resample_plan_pvt.h"

#include <fpc/error.h>
#include <fpc/exec.h>
#include <fpc/exr_reader.h>
#include <fpc/exr_writer.h>
#include <fpc/flatten.h>
#include <fpc/flatten_file.h>
#include <fpc/resample.h>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iostream>
#include <limits>
#include <random>
#include <sstream>
#include <string>
#include <type_traits>
#include <vector>

using namespace fpc;

namespace {

using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point t0)
{
    return std::chrono::duration<double>(Clock::now() - t0).count();
}

uint64_t parse_count(const std::string& s)
{
    double v = std::atof(s.c_str());
    const char last = s.empty() ? ' ' : s.back();
    if (last == 'M' || last == 'm')
        v *= 1024.0 * 1024.0;
    else if (last == 'K' || last == 'k')
        v *= 1024.0;
    else if (last == 'G' || last == 'g')
        v *= 1024.0 * 1024.0 * 1024.0;
    return uint64_t(v);
}

std::vector<uint64_t> parse_list(const std::string& s)
{
    std::vector<uint64_t> out;
    std::stringstream ss(s);
    std::string item;
    while (std::getline(ss, item, ','))
        out.push_back(parse_count(item));
    return out;
}

/// `fragments` fragments over a region of about fragments/depth pixels: each pixel draws a
/// Poisson(depth) count (the law of uniform scattering), per-row generators (thread-independent).
/// Depths are distinct within a pixel and sorted; alpha in [0.01, 0.2], or 1 for a share
/// `opaque` of the samples (production surfaces, behind which nothing needs reading). With
/// `tail`, the middle pixel holds that many samples instead: one long pixel among shallow ones.
DeepImage scatter(uint64_t fragments, double depth, uint64_t seed, double opaque = 0.0,
                  uint32_t tail = 0)
{
    const double pixels = std::max(1.0, double(fragments) / depth);
    const int width = std::max(1, int(std::ceil(std::sqrt(pixels))));
    const int height = std::max(1, int(std::ceil(pixels / width)));
    const double mean = double(fragments) / (double(width) * height);
    const Box2i window{0, 0, width - 1, height - 1};
    DeepImage image(window, window,
                    make_channel_table({{"R", PixelType::Half},
                                        {"G", PixelType::Half},
                                        {"B", PixelType::Half},
                                        {"A", PixelType::Half},
                                        {"Z", PixelType::Float}}));
    std::vector<uint32_t> counts(size_t(width) * size_t(height));
    tbb::parallel_for(0, height, [&](int y) {
        std::mt19937_64 rng(seed * 1000003u + uint64_t(y));
        std::poisson_distribution<uint32_t> law(mean);
        for (int x = 0; x < width; ++x)
            counts[size_t(y) * width + x] = law(rng);
    });
    if (tail > 0)
        counts[counts.size() / 2] = tail;
    image.set_sample_counts(counts.data());
    tbb::parallel_for(0, height, [&](int y) {
        std::mt19937_64 rng(seed * 7919u + uint64_t(y) + 17);
        std::uniform_real_distribution<float> unit(0.0f, 1.0f);
        std::vector<float> z;
        for (int x = 0; x < width; ++x) {
            const int64_t p = int64_t(y) * width + x;
            const uint64_t first = image.offsets()[p];
            const uint32_t n = image.samples_in_pixel(p);
            z.resize(n);
            for (float& v : z)
                v = 1.0f + 999.0f * unit(rng);
            std::sort(z.begin(), z.end());
            for (uint32_t k = 1; k < n; ++k)
                if (z[k] <= z[k - 1])
                    z[k] = std::nextafter(z[k - 1], 2e3f);
            for (uint32_t k = 0; k < n; ++k) {
                const uint64_t i = first + k;
                const float a = unit(rng) < opaque ? 1.0f : 0.01f + 0.19f * unit(rng);
                image.floats(3)[i] = a;
                for (int c = 0; c < 3; ++c)
                    image.floats(c)[i] = a * unit(rng);
                image.floats(4)[i] = z[k];
            }
        }
    });
    image.set_state(DeepState::Tidy);
    return image;
}

/// Shuffles every pixel's samples (all channels alike).
void shuffle_pixels(DeepImage& image, uint64_t seed)
{
    const int64_t npix = image.pixel_count();
    tbb::parallel_for(
        tbb::blocked_range<int64_t>(0, npix, 4096), [&](const tbb::blocked_range<int64_t>& r) {
            std::mt19937_64 rng(seed + uint64_t(r.begin()));
            for (int64_t p = r.begin(); p < r.end(); ++p) {
                const uint64_t first = image.offsets()[p];
                const uint32_t n = image.samples_in_pixel(p);
                for (uint32_t k = n; k > 1; --k) {
                    const uint32_t j = uint32_t(rng() % k);
                    for (int c = 0; c < image.channel_count(); ++c)
                        std::swap(image.floats(c)[first + k - 1], image.floats(c)[first + j]);
                }
            }
        });
    image.set_state(DeepState::Messy);
}

double median(std::vector<double> v)
{
    std::sort(v.begin(), v.end());
    return v[v.size() / 2];
}

/// Median seconds of one device-resident GPU flatten (run + wait), after two warm-ups.
double time_gpu(cuda::Flattener& f, Schedule schedule, const cuda::GpuSchedulePolicy& policy,
                int reps, Schedule* picked)
{
    FlattenOptions options;
    options.schedule = schedule;
    for (int i = 0; i < 2; ++i) {
        f.run(options, policy);
        f.synchronize();
    }
    std::vector<double> t;
    for (int i = 0; i < reps; ++i) {
        const auto t0 = Clock::now();
        f.run(options, policy);
        f.synchronize();
        t.push_back(seconds_since(t0));
    }
    if (picked)
        *picked = f.stats().schedule;
    return median(t);
}

double time_cpu(const DeepImage& image, Schedule schedule, int reps, bool warm_up)
{
    FlatImage flat = make_flat_image(image);
    FlattenOptions options;
    options.schedule = schedule;
    Exec exec;
    exec.backend = Backend::Cpu;
    if (warm_up)
        flatten(flat, image, options, exec); // thread pool, page faults
    std::vector<double> t;
    for (int i = 0; i < reps; ++i) {
        const auto t0 = Clock::now();
        flatten(flat, image, options, exec);
        t.push_back(seconds_since(t0));
    }
    return median(t);
}

/// --policy's fields into policy's thresholds, in the order fig4's usage lists them; false
/// (policy unchanged) for anything else: fewer than 3 fields or more than there are, a field
/// with trailing characters, a negative one, a count that is not a whole number in its type's
/// range, a switch other than 0 or 1.
bool parse_policy(const char* text, cuda::GpuSchedulePolicy& policy)
{
    std::vector<double> v;
    std::stringstream ss(text);
    std::string field;
    while (std::getline(ss, field, ',')) {
        char* end = nullptr;
        v.push_back(std::strtod(field.c_str(), &end));
        if (field.empty() || *end != '\0' || !(v.back() >= 0.0))
            return false;
    }
    cuda::GpuSchedulePolicy p = policy;
    size_t next = 0;
    bool valid = v.size() >= 3;
    auto take = [&](auto& threshold) {
        using T = std::decay_t<decltype(threshold)>;
        if (next < v.size()) {
            const double x = v[next];
            if constexpr (std::is_integral_v<T>)
                valid = valid && x == std::floor(x) && x <= double(std::numeric_limits<T>::max());
            threshold = T(x);
        }
        ++next;
    };
    take(p.pixel_max_mean);
    take(p.unsorted_pixel_max_mean);
    take(p.pixel_max_depth);
    take(p.pixel_min_pixels);
    take(p.one_pass_max_mean);
    take(p.classify_max_mean);
    take(p.unsorted_walk_min_mean);
    take(p.unsorted_walk_max_mean);
    take(p.warp_pixel_min_mean);
    take(p.warp_pixel_min_pixels);
    take(p.warp_pixel_max_pixels);
    take(p.warp_pixel_max_depth_share);
    take(p.deep_one_pass);
    take(p.deep_rest_max_pixels);
    take(p.deep_sort_max_mean);
    take(p.deep_pass_min_mean);
    take(p.deep_block_min_mean);
    take(p.deep_block_max_depth_share);
    take(p.unsorted_one_pass_max_mean);
    take(p.thread_pixel_max_depth_share);
    take(p.small_one_pass_max_mean);
    take(p.small_one_pass_max_pixels);
    if (!valid || v.size() > next)
        return false;
    policy = p;
    return true;
}

int fig4(int argc, char** argv)
{
    std::vector<uint64_t> sizes = {uint64_t(1) << 20, uint64_t(64) << 20};
    std::vector<uint64_t> depths;
    for (uint64_t d = 1; d <= 4096; d *= 2)
        depths.push_back(d);
    int reps = 7;
    bool cpu = false;
    std::string csv_path;
    cuda::GpuSchedulePolicy policy;
    double opaque = 0.0;
    uint32_t tail = 0;
    bool orders[2] = {true, true}; // sorted, unsorted
    bool auto_only = false;
    for (int i = 2; i < argc; ++i) {
        const std::string a = argv[i];
        if (a == "--fragments" && i + 1 < argc)
            sizes = parse_list(argv[++i]);
        else if (a == "--order" && i + 1 < argc) {
            const std::string o = argv[++i];
            if (o != "sorted" && o != "unsorted") {
                std::cerr << "fig4: --order takes sorted or unsorted, not " << o << "\n";
                return 2;
            }
            orders[0] = o == "sorted";
            orders[1] = o == "unsorted";
        } else if (a == "--auto-only")
            auto_only = true;
        else if (a == "--opaque" && i + 1 < argc)
            opaque = std::atof(argv[++i]);
        else if (a == "--tail" && i + 1 < argc)
            tail = uint32_t(std::strtoul(argv[++i], nullptr, 10));
        else if (a == "--policy" && i + 1 < argc) {
            if (!parse_policy(argv[++i], policy)) {
                std::cerr << "fig4: --policy takes "
                             "MEAN,UNSORTED_MEAN,MAX_DEPTH[,...] (up to 22 fields, "
                             "fpc_gpu_bench.cpp's usage), not "
                          << argv[i] << "\n";
                return 2;
            }
        } else if (a == "--depths" && i + 1 < argc)
            depths = parse_list(argv[++i]);
        else if (a == "--reps" && i + 1 < argc)
            reps = std::atoi(argv[++i]);
        else if (a == "--cpu")
            cpu = true;
        else if (a == "--csv" && i + 1 < argc)
            csv_path = argv[++i];
        else {
            std::cerr << "fig4: unknown argument " << a << "\n";
            return 2;
        }
    }
    const double bw = fpc_bench::copy_bandwidth(size_t(1) << 30);
    std::printf("device: %s\n", fpc_bench::device_description().c_str());
    std::printf("device-to-device copy: %.3f TB/s (bytes read + written)\n", bw * 1e-12);
    std::printf("policy: %s\n",
                [&] {
                    std::ostringstream s;
                    s << policy;
                    return s.str();
                }()
                    .c_str());
    std::ofstream csv;
    if (!csv_path.empty()) {
        csv.open(csv_path);
        csv << "fragments,depth,order,pixels,max_depth,gpu_pixel_gfs,gpu_fragment_gfs,gpu_auto_gfs,"
               "auto_picked,"
               "roof_pixel,roof_fragment,roof_auto,cpu_pixel_gfs,cpu_fragment_gfs,cpu_auto_gfs,gpu_"
               "auto_ms\n";
    }
    std::printf("%10s %5s %8s %9s | %8s %8s %8s %-8s | %6s %6s %6s | %7s %7s %7s | %s\n",
                "fragments", "depth", "order", "pixels", "PPC", "FPC", "auto", "picked", "roofP",
                "roofF", "roofA", "cpuPPC", "cpuFPC", "cpuAuto", "auto ms");
    cuda::Flattener& f = cuda::thread_flattener();
    for (uint64_t size : sizes) {
        for (uint64_t depth : depths) {
            DeepImage image = scatter(size, double(depth), 1234 + depth, opaque, tail);
            for (int order = 0; order < 2; ++order) {
                if (!orders[order])
                    continue;
                if (order == 1)
                    shuffle_pixels(image, 99 + depth);
                const Box2i& w = image.data_window();
                f.upload(image, w.ymin, w.ymax);
                const double n = double(image.sample_count());
                const double npix = double(image.pixel_count());
                const double roof = (n * 20.0 + npix * 24.0) / bw;
                Schedule picked = Schedule::Auto;
                const double inf = std::numeric_limits<double>::infinity();
                const double tp =
                    auto_only ? inf : time_gpu(f, Schedule::Pixel, policy, reps, nullptr);
                const double tf =
                    auto_only ? inf : time_gpu(f, Schedule::Fragment, policy, reps, nullptr);
                const double ta = time_gpu(f, Schedule::Auto, policy, reps, &picked);
                const uint32_t maxd = f.stats().max_depth;
                double cp = 0, cf = 0, ca = 0;
                if (cpu) {
                    const int cpu_reps = n > 1e7 ? 1 : 5;
                    cp = n / time_cpu(image, Schedule::Pixel, cpu_reps, true) * 1e-9;
                    cf = n / time_cpu(image, Schedule::Fragment, cpu_reps, false) * 1e-9;
                    ca = n / time_cpu(image, Schedule::Auto, cpu_reps, false) * 1e-9;
                }
                const char* ord = order ? "unsorted" : "sorted";
                std::printf("%10.0f %5llu %8s %9.0f | %8.2f %8.2f %8.2f %-8s | %6.3f %6.3f %6.3f | "
                            "%7.3f %7.3f %7.3f | %.3f\n",
                            n, (unsigned long long)depth, ord, npix, n / tp * 1e-9, n / tf * 1e-9,
                            n / ta * 1e-9, to_string(picked), roof / tp, roof / tf, roof / ta, cp,
                            cf, ca, ta * 1e3);
                std::fflush(stdout);
                if (csv)
                    csv << n << "," << depth << "," << ord << "," << npix << "," << maxd << ","
                        << n / tp * 1e-9 << "," << n / tf * 1e-9 << "," << n / ta * 1e-9 << ","
                        << to_string(picked) << "," << roof / tp << "," << roof / tf << ","
                        << roof / ta << "," << cp << "," << cf << "," << ca << "," << ta * 1e3
                        << "\n";
            }
        }
    }
    std::printf("(G fragments/s; roof = roofline time / measured time)\n");
    return 0;
}

int sorts(int argc, char** argv)
{
    std::vector<uint64_t> sizes = {uint64_t(16) << 20};
    std::vector<uint64_t> depths = {2, 8, 32, 128, 512, 1024, 2048, 4096};
    for (int i = 2; i < argc; ++i) {
        const std::string a = argv[i];
        if (a == "--fragments" && i + 1 < argc)
            sizes = parse_list(argv[++i]);
        else if (a == "--depths" && i + 1 < argc)
            depths = parse_list(argv[++i]);
        else {
            std::cerr << "sorts: unknown argument " << a << "\n";
            return 2;
        }
    }
    std::printf(
        "%10s %6s | %8s %8s %8s %8s  (G samples/s, sort of every pixel, keys built inside)\n",
        "fragments", "depth", "binned", "cubseg64", "cubseg32", "radix");
    for (uint64_t size : sizes) {
        for (uint64_t depth : depths) {
            DeepImage image = scatter(size, double(depth), 555 + depth);
            shuffle_pixels(image, 77 + depth);
            const fpc_bench::SortTimes t = fpc_bench::time_sorts(image, 5);
            const double n = double(image.sample_count());
            std::printf("%10.0f %6llu | %8.2f %8.2f %8.2f %8.2f %s\n", n, (unsigned long long)depth,
                        n / t.binned_ms * 1e-6, n / t.cub_segmented64_ms * 1e-6,
                        n / t.cub_segmented32_ms * 1e-6, n / t.global_radix_ms * 1e-6,
                        t.binned_ok ? "" : "BINNED SORT WRONG");
            std::fflush(stdout);
        }
    }
    // A long-tailed distribution: most pixels shallow, a few thousands deep.
    {
        DeepImage image = scatter(uint64_t(8) << 20, 6.0, 4242);
        shuffle_pixels(image, 4243);
        DeepImage tail = scatter(uint64_t(8) << 20, 3000.0, 4244);
        shuffle_pixels(tail, 4245);
        for (auto* img : {&image, &tail}) {
            const fpc_bench::SortTimes t = fpc_bench::time_sorts(*img, 5);
            const double n = double(img->sample_count());
            std::printf("%10.0f %6s | %8.2f %8.2f %8.2f %8.2f %s\n", n,
                        img == &image ? "6" : "3000", n / t.binned_ms * 1e-6,
                        n / t.cub_segmented64_ms * 1e-6, n / t.cub_segmented32_ms * 1e-6,
                        n / t.global_radix_ms * 1e-6, t.binned_ok ? "" : "BINNED SORT WRONG");
        }
    }
    return 0;
}

/// Median seconds of one device-resident composite (plan null) or composite then filter by
/// `plan`, merged when `merged` (the whole image one chunk), after two warm-ups; the image is
/// uploaded to f already.
double time_gpu_filtered(cuda::Flattener& f, cuda::Resampler& r, const DeepImage& image,
                         const fpc::detail::ResamplePlan* plan, bool merged, int reps)
{
    const std::vector<Channel> channels = flatten_channels(image.channels());
    if (!merged)
        r.reserve_input(channels, image.data_window());
    const auto once = [&] {
        f.run({});
        if (!plan) {
            f.synchronize();
            return;
        }
        if (merged) {
            f.synchronize();
            r.begin_merged(*plan, channels, image.data_window(), false);
            const cuda::Flattener::OutputPlanes planes = f.output_planes();
            r.merge_rows(planes.base, planes.plane_stride, 0, 0, plan->data_window.height() - 1);
        } else {
            for (size_t c = 0; c < channels.size(); ++c)
                f.copy_output(int(c), r.input_plane(int(c)));
            f.synchronize();
            r.filter(*plan, false);
        }
        r.synchronize();
    };
    once();
    once();
    std::vector<double> t;
    for (int i = 0; i < reps; ++i) {
        const auto t0 = Clock::now();
        once();
        t.push_back(seconds_since(t0));
    }
    return median(t);
}

template <class F> double median_seconds(int reps, F&& f)
{
    std::vector<double> t;
    for (int i = 0; i < reps; ++i) {
        const auto t0 = Clock::now();
        f();
        t.push_back(seconds_since(t0));
    }
    return median(t);
}

int filtered(int argc, char** argv)
{
    uint64_t fragments = uint64_t(16) << 20;
    double depth = 8.0;
    int reps = 7;
    bool cpu = false;
    for (int i = 2; i < argc; ++i) {
        const std::string a = argv[i];
        if (a == "--fragments" && i + 1 < argc)
            fragments = parse_count(argv[++i]);
        else if (a == "--depth" && i + 1 < argc)
            depth = std::atof(argv[++i]);
        else if (a == "--reps" && i + 1 < argc)
            reps = std::atoi(argv[++i]);
        else if (a == "--cpu")
            cpu = true;
        else {
            std::cerr << "filtered: unknown argument " << a << "\n";
            return 2;
        }
    }
    const DeepImage image = scatter(fragments, depth, 4321);
    const Box2i& w = image.data_window();
    std::printf("device: %s\n", fpc_bench::device_description().c_str());
    std::printf("input %dx%d, %llu fragments (mean depth %.1f, RGBA half + Z, sorted points)\n",
                w.width(), w.height(), (unsigned long long)image.sample_count(), depth);
    std::printf("GPU: device-resident ms (median of %d); CPU: host ms, Backend::Cpu, %s\n", reps,
                cpu ? "every core" : "not run (--cpu)");
    cuda::Flattener& f = cuda::thread_flattener();
    cuda::Resampler& r = cuda::thread_resampler();
    f.upload(image, w.ymin, w.ymax);
    const double gpu_plain = time_gpu_filtered(f, r, image, nullptr, false, reps);
    const Exec on_cpu{Backend::Cpu, 0};
    const int cpu_reps = std::max(1, std::min(reps, 3));
    double cpu_plain = 0.0;
    if (cpu) {
        FlatImage flat = make_flat_image(image);
        flatten(flat, image, {}, on_cpu); // thread pool, page faults
        cpu_plain = median_seconds(cpu_reps, [&] { flatten(flat, image, {}, on_cpu); });
    }
    std::printf("plain flatten: GPU %.3f ms, CPU %.1f ms\n\n", gpu_plain * 1e3, cpu_plain * 1e3);
    std::printf("%-16s %-5s %-6s | %9s %7s | %9s %7s\n", "filter", "size", "form", "GPU ms",
                "ratio", "CPU ms", "ratio");
    for (const std::string& name : filter_names())
        for (const char* size : {"50%", "200%"}) {
            ResampleOptions options;
            options.filter = make_filter(name);
            options.display_window = parse_resolution(size, image.display_window());
            const fpc::detail::ResamplePlan plan =
                fpc::detail::make_resample_plan(w, image.display_window(), options);
            const bool merged = fpc::detail::merges_by_rows(plan, w);
            const double g = time_gpu_filtered(f, r, image, &plan, merged, reps);
            double c = 0.0;
            if (cpu) {
                flatten_filtered(image, options, {}, on_cpu);
                c = median_seconds(cpu_reps, [&] { flatten_filtered(image, options, {}, on_cpu); });
            }
            std::printf("%-16s %-5s %-6s | %9.3f %7.2f | %9.1f %7.2f\n", name.c_str(), size,
                        merged ? "merged" : "gather", g * 1e3, g / gpu_plain, c * 1e3,
                        cpu ? c / cpu_plain : 0.0);
            std::fflush(stdout);
        }
    std::printf("(ratio = filtered / plain flatten of the same backend)\n");
    return 0;
}

int file(int argc, char** argv)
{
    if (argc < 4) {
        std::cerr << "file: IN.exr OUT_DIR\n";
        return 2;
    }
    const std::string in = argv[2], out_dir = argv[3];
    // Decode only, in the bands flatten_exr_file uses (about 2M samples each).
    double decode = 0.0;
    uint64_t samples = 0;
    {
        const auto t0 = Clock::now();
        DeepExrReader reader(in);
        const Box2i& w = reader.info().data_window;
        const int step = std::max(1, reader.info().rows_per_chunk);
        std::vector<uint32_t> counts;
        int y = w.ymin;
        while (y <= w.ymax) {
            int y1 = y;
            uint64_t in_band = 0;
            while (y1 <= w.ymax) {
                const int e = std::min(w.ymax, y1 + step - 1);
                counts.resize(size_t(w.width()) * size_t(e - y1 + 1));
                reader.read_sample_counts(y1, e, counts.data());
                uint64_t c = 0;
                for (uint32_t v : counts)
                    c += v;
                if (in_band > 0 && in_band + c > (uint64_t(1) << 21))
                    break;
                in_band += c;
                y1 = e + 1;
            }
            const DeepImage band = reader.read_rows(y, y1 - 1);
            samples += band.sample_count();
            y = y1;
        }
        decode = seconds_since(t0);
    }
    std::printf("file: %s, %llu samples\n", in.c_str(), (unsigned long long)samples);
    std::printf("decode only (bands of ~2M samples): %.3f s\n", decode);
    double cuda_total = 0.0;
    for (Backend backend : {Backend::Cuda, Backend::Cpu}) {
        Exec exec;
        exec.backend = backend;
        const auto t0 = Clock::now();
        FlattenFileResult result = flatten_exr_file(in, {}, exec);
        const double flat_s = seconds_since(t0);
        const auto t1 = Clock::now();
        write_flat_exr(out_dir + "/flat_" + to_string(backend) + ".exr", result.image,
                       &result.header);
        const double write_s = seconds_since(t1);
        std::printf("%-4s: flatten_exr_file %.3f s (%d bands, %.1f M samples/s), write_flat_exr "
                    "%.3f s, total %.3f s\n",
                    to_string(backend), flat_s, result.bands, double(samples) / flat_s * 1e-6,
                    write_s, flat_s + write_s);
        if (backend == Backend::Cuda)
            cuda_total = flat_s;
    }
    // The GPU's share on its own: the same bands from memory (upload + flatten + download).
    {
        DeepExrReader reader(in);
        const DeepImage all = reader.read_all();
        FlatImage flat = make_flat_image(all);
        const auto t0 = Clock::now();
        cuda::flatten(flat, all, {});
        const double gpu = seconds_since(t0);
        std::printf(
            "CUDA flatten of the whole image from memory (upload, flatten, download): %.3f s\n",
            gpu);
        const double hidden = std::max(0.0, decode + gpu - cuda_total);
        std::printf("GPU work hidden behind decoding: %.3f s of %.3f s (%.0f%%)\n",
                    std::min(hidden, gpu), gpu,
                    gpu > 0 ? 100.0 * std::min(hidden, gpu) / gpu : 0.0);
    }
    return 0;
}

} // namespace

int main(int argc, char** argv)
{
    try {
        if (!cuda_available()) {
            std::printf("no CUDA device: skipped\n");
            return 0;
        }
        const std::string cmd = argc > 1 ? argv[1] : "";
        if (cmd == "fig4")
            return fig4(argc, argv);
        if (cmd == "sorts")
            return sorts(argc, argv);
        if (cmd == "file")
            return file(argc, argv);
        if (cmd == "filtered")
            return filtered(argc, argv);
        std::cerr << "usage: fpc_gpu_bench fig4|sorts|filtered|file ... (see the top of "
                     "fpc_gpu_bench.cpp)\n";
        return 2;
    } catch (const std::exception& e) {
        std::cerr << "fpc_gpu_bench: " << e.what() << "\n";
        return 1;
    }
}
