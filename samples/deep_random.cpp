/// fpc-deep-random: writes a synthetic deep EXR for benchmarks.
///
/// Usage:
///   fpc-deep-random [--width W] [--height H] [--mean-spp M] [--max-spp N] [--seed S]
///                   [--volumes FRACTION] [--unsorted FRACTION] -o OUT.exr
///
///   --width W, --height H  data and display window size (default 1920 x 1080)
///   --mean-spp M           mean samples per pixel over all pixels, empty ones included
///                          (default 20)
///   --max-spp N            the most samples any pixel gets (default 400)
///   --seed S               random seed; the same options and seed give the same file (default 1)
///   --volumes FRACTION     fraction of samples that are volume samples, ZBack > Z; they may
///                          overlap the samples behind them (default 0: point samples only)
///   --unsorted FRACTION    fraction of non-empty pixels whose samples are stored in random order
///                          (default 0: Z increases within every pixel)
///   -o OUT.exr             the output file (required)
///
/// Samples per pixel: about 5% of the pixels are empty, about 2% take a long tail (log-uniform
/// between the mean and the maximum), the rest spread log-normally around the mean (sigma 0.35),
/// so the overall mean is close to M. Channels are R, G, B, A (half) and Z (float), plus ZBack
/// (float) when --volumes is above 0. Colours are premultiplied: each is alpha times an albedo in
/// [0, 1]; alpha lies in (0, 1], mostly low, with about 0.5% of the samples opaque. Point depths
/// are distinct within a pixel. deepImageState is TIDY for point samples in order, SORTED with
/// volumes, MESSY with unsorted pixels. Compression is ZIPS.
///
/// Generation is parallel by rows (oneTBB); each row draws from its own generator, seeded from
/// the seed and the row, so the file does not depend on the thread count. The program prints the
/// sample count and the time spent generating and writing.

#include "options.h"
#include "rng.h"

#include <fpc/channel.h>
#include <fpc/deep_image.h>
#include <fpc/error.h>
#include <fpc/exr_writer.h>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <string>
#include <utility>
#include <vector>

namespace {

constexpr const char* kProgram = "fpc-deep-random";

/// Shape of the samples-per-pixel distribution.
constexpr double kEmptyFraction = 0.05; ///< pixels with no samples
constexpr double kTailFraction = 0.02;  ///< pixels drawn from the long tail
constexpr double kBodySigma = 0.35;     ///< log-normal sigma of the other pixels

/// Sample values.
constexpr float kMinAlpha = 1.0f / 512.0f; ///< stays above 0 once rounded to half
constexpr double kOpaqueFraction = 0.005;  ///< samples with alpha exactly 1
/// A pixel's first depth lies in [kFrontMin, kFrontMin + kFrontRange); each next one is deeper by
/// [kGapMin, kGapMin + kGapRange); volume lengths lie in [0.1, 1] times kVolumeMaxLength (up to
/// 4 mean gaps, so a volume overlaps a few of the samples behind it).
constexpr float kFrontMin = 1.0f;
constexpr float kFrontRange = 9.0f;
constexpr float kGapMin = 0.05f;
constexpr float kGapRange = 0.45f;
constexpr float kVolumeMaxLength = 1.1f;

struct Options {
    int width = 1920;
    int height = 1080;
    double mean_spp = 20.0;
    uint32_t max_spp = 400;
    uint64_t seed = 1;
    double volumes = 0.0;
    double unsorted = 0.0;
    std::string output;
};

using fpc_samples::Rng;

/// Independent streams per (seed, row, purpose): counts and samples are drawn in separate passes.
enum class Stream : uint64_t { Counts = 1, Samples = 2 };

Rng row_rng(uint64_t seed, int row, Stream stream)
{
    Rng mix(seed ^ (uint64_t(uint32_t(row)) << 8) ^ uint64_t(stream));
    mix.next();
    return Rng(mix.next());
}

/// Draws samples per pixel so that the mean over all pixels is close to `mean`.
class DepthDistribution {
public:
    DepthDistribution(double mean, uint32_t max) : m_max(max)
    {
        const double hi = double(max);
        // Log-uniform over [mean, max] has mean (max - mean) / ln(max / mean).
        m_tail = hi > 2.0 * mean && mean >= 1.0;
        const double tail_mean = m_tail ? (hi - mean) / std::log(hi / mean) : 0.0;
        const double tail_fraction = m_tail ? kTailFraction : 0.0;
        const double body_mean = std::max(1.0, (mean - tail_fraction * tail_mean) /
                                                   (1.0 - kEmptyFraction - tail_fraction));
        m_tail_lo = std::log(std::max(mean, 1.0));
        m_tail_span = std::log(hi) - m_tail_lo;
        m_body_mu = std::log(body_mean) - 0.5 * kBodySigma * kBodySigma;
    }

    uint32_t draw(Rng& rng) const
    {
        const double pick = rng.uniform();
        if (pick < kEmptyFraction)
            return 0;
        double n;
        if (m_tail && pick < kEmptyFraction + kTailFraction)
            n = std::exp(m_tail_lo + m_tail_span * rng.uniform());
        else
            n = std::exp(m_body_mu + kBodySigma * rng.normal());
        return uint32_t(std::clamp(std::floor(n + 0.5), 1.0, double(m_max)));
    }

private:
    uint32_t m_max;
    bool m_tail = false;
    double m_tail_lo = 0.0;
    double m_tail_span = 0.0;
    double m_body_mu = 0.0;
};

/// Reads the command line into `o` (the usage at the top of this file); false after printing
/// the help for --help.
bool parse_options(int argc, char** argv, Options& o)
{
    int max_spp = int(o.max_spp);
    fpc_samples::OptionParser parser(kProgram, "Writes a synthetic deep EXR for benchmarks "
                                               "(samples/deep_random.cpp tells how).");
    parser.add_int("--width", "W", &o.width, 1, 1 << 20, "data and display window width");
    parser.add_int("--height", "H", &o.height, 1, 1 << 20, "data and display window height");
    parser.add_double("--mean-spp", "M", &o.mean_spp, 0.0, 1e6,
                      "mean samples per pixel over all pixels, empty ones included");
    parser.add_int("--max-spp", "N", &max_spp, 1, 1 << 24, "the most samples any pixel gets");
    parser.add_uint64("--seed", "S", &o.seed, 0, UINT64_MAX,
                      "random seed; the same options and seed give the same file");
    parser.add_double("--volumes", "FRACTION", &o.volumes, 0.0, 1.0,
                      "fraction of samples that are volume samples, ZBack > Z");
    parser.add_double("--unsorted", "FRACTION", &o.unsorted, 0.0, 1.0,
                      "fraction of non-empty pixels whose samples are stored in random order");
    parser.add_string("-o", "OUT.exr", &o.output, "the output file (required)");
    if (!parser.parse(argc, argv)) {
        std::fputs(parser.help().c_str(), stdout);
        return false;
    }
    o.max_spp = uint32_t(max_spp);
    if (o.output.empty())
        throw fpc::Error(fpc::ErrorCode::InvalidArgument, "no output file (-o OUT.exr)");
    if (o.mean_spp > double(o.max_spp))
        throw fpc::Error(fpc::ErrorCode::InvalidArgument,
                         "--mean-spp " + fpc_samples::number_text(o.mean_spp) +
                             " exceeds --max-spp " + std::to_string(o.max_spp));
    return true;
}

/// Fills the samples of one pixel, [begin, end) of every channel array.
struct PixelWriter {
    float* r;
    float* g;
    float* b;
    float* a;
    float* z;
    float* zback; ///< nullptr without volumes
    double volumes;

    void fill(Rng& rng, uint64_t begin, uint64_t end, bool shuffle) const
    {
        float depth = kFrontMin + kFrontRange * rng.uniform_float();
        for (uint64_t s = begin; s < end; ++s) {
            const float u = rng.uniform_float();
            const float alpha =
                rng.uniform() < kOpaqueFraction ? 1.0f : kMinAlpha + (1.0f - kMinAlpha) * u * u * u;
            a[s] = alpha;
            r[s] = alpha * rng.uniform_float();
            g[s] = alpha * rng.uniform_float();
            b[s] = alpha * rng.uniform_float();
            z[s] = depth;
            if (zback) {
                const bool volume = rng.uniform() < volumes;
                zback[s] =
                    volume ? depth + kVolumeMaxLength * (0.1f + 0.9f * rng.uniform_float()) : depth;
            }
            depth += kGapMin + kGapRange * rng.uniform_float();
        }
        if (!shuffle)
            return;
        // Colours and alphas are independent of depth, so permuting the depths alone gives a
        // pixel whose samples are in random order.
        for (uint64_t s = end - 1; s > begin; --s) {
            const uint64_t t = begin + rng.below(uint32_t(s - begin + 1));
            std::swap(z[s], z[t]);
            if (zback)
                std::swap(zback[s], zback[t]);
        }
    }
};

double seconds_since(std::chrono::steady_clock::time_point start)
{
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

void run(const Options& o)
{
    const auto start = std::chrono::steady_clock::now();
    std::vector<fpc::ChannelSpec> specs = {{"R", fpc::PixelType::Half},
                                           {"G", fpc::PixelType::Half},
                                           {"B", fpc::PixelType::Half},
                                           {"A", fpc::PixelType::Half},
                                           {"Z", fpc::PixelType::Float}};
    if (o.volumes > 0.0)
        specs.push_back({"ZBack", fpc::PixelType::Float});
    const fpc::Box2i window{0, 0, o.width - 1, o.height - 1};
    fpc::DeepImage image(window, window, fpc::make_channel_table(specs));

    const size_t width = size_t(o.width);
    std::vector<uint32_t> counts(width * size_t(o.height));
    const DepthDistribution depth(o.mean_spp, o.max_spp);
    const auto draw_counts = [&](const tbb::blocked_range<int>& rows) {
        for (int y = rows.begin(); y < rows.end(); ++y) {
            Rng rng = row_rng(o.seed, y, Stream::Counts);
            uint32_t* row = counts.data() + size_t(y) * width;
            for (size_t x = 0; x < width; ++x)
                row[x] = depth.draw(rng);
        }
    };
    tbb::parallel_for(tbb::blocked_range<int>(0, o.height), draw_counts);
    image.set_sample_counts(counts.data());

    const PixelWriter writer{image.floats(image.find_channel("R")),
                             image.floats(image.find_channel("G")),
                             image.floats(image.find_channel("B")),
                             image.floats(image.find_channel("A")),
                             image.floats(image.find_channel("Z")),
                             o.volumes > 0.0 ? image.floats(image.find_channel("ZBack")) : nullptr,
                             o.volumes};
    const uint64_t* offsets = image.offsets();
    const auto draw_samples = [&](const tbb::blocked_range<int>& rows) {
        for (int y = rows.begin(); y < rows.end(); ++y) {
            Rng rng = row_rng(o.seed, y, Stream::Samples);
            for (size_t p = size_t(y) * width, e = p + width; p < e; ++p) {
                const uint64_t begin = offsets[p];
                const uint64_t end = offsets[p + 1];
                if (begin == end)
                    continue;
                const bool shuffle = o.unsorted > 0.0 && rng.uniform() < o.unsorted;
                writer.fill(rng, begin, end, shuffle);
            }
        }
    };
    tbb::parallel_for(tbb::blocked_range<int>(0, o.height), draw_samples);
    image.set_state(o.unsorted > 0.0  ? fpc::DeepState::Messy
                    : o.volumes > 0.0 ? fpc::DeepState::Sorted
                                      : fpc::DeepState::Tidy);
    const double generate_s = seconds_since(start);

    const auto write_start = std::chrono::steady_clock::now();
    fpc::write_deep_exr(o.output, image);
    const double write_s = seconds_since(write_start);

    std::printf("%s: %dx%d, %llu samples (%.2f per pixel, max %u), %s: generated in %.2f s, "
                "written in %.2f s\n",
                o.output.c_str(), o.width, o.height,
                static_cast<unsigned long long>(image.sample_count()),
                double(image.sample_count()) / double(image.pixel_count()),
                *std::max_element(counts.begin(), counts.end()), fpc::to_string(image.state()),
                generate_s, write_s);
}

} // namespace

int main(int argc, char** argv)
{
    try {
        Options options;
        if (parse_options(argc, argv, options))
            run(options);
        return 0;
    } catch (const std::exception& e) {
        std::fprintf(stderr, "%s: %s\n", kProgram, e.what());
    }
    return 1;
}
