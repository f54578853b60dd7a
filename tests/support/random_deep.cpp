#include "random_deep.h"

#include <algorithm>
#include <numeric>
#include <random>
#include <string>
#include <vector>

namespace fpc_test {
namespace {

std::vector<fpc::ChannelSpec> channel_specs(const RandomDeepOptions& o)
{
    using fpc::PixelType;
    std::vector<fpc::ChannelSpec> specs = {{"R", PixelType::Half},
                                           {"G", PixelType::Half},
                                           {"B", PixelType::Half},
                                           {"A", PixelType::Half}};
    switch (o.alphas) {
    case Alphas::Single: break;
    case Alphas::PerChannel:
        for (const char* n : {"AR", "AG", "AB"})
            specs.push_back({n, PixelType::Half});
        break;
    case Alphas::RenderMan:
        for (const char* n : {"RA", "GA", "BA"})
            specs.push_back({n, PixelType::Half});
        break;
    case Alphas::Layered:
        for (const char* n : {"diffuse.R", "diffuse.G", "diffuse.B", "diffuse.A"})
            specs.push_back({n, PixelType::Half});
        break;
    }
    specs.push_back({"Z", PixelType::Float});
    if (o.zback)
        specs.push_back({"ZBack", PixelType::Float});
    if (o.ids)
        specs.push_back({"id", PixelType::Uint});
    return specs;
}

uint32_t draw_count(std::mt19937_64& rng, const RandomDeepOptions& o)
{
    std::uniform_real_distribution<double> unit(0.0, 1.0);
    if (unit(rng) < o.empty_fraction)
        return 0;
    std::geometric_distribution<uint32_t> extra(1.0 / std::max(1.0, o.mean_samples));
    return std::min(o.max_samples, 1 + extra(rng));
}

struct Depth {
    float z;
    float zback;
};

/// Depths of one pixel, sorted by (Z, ZBack) unless the pixel is chosen to be shuffled.
std::vector<Depth> draw_depths(std::mt19937_64& rng, const RandomDeepOptions& o, uint32_t n)
{
    std::uniform_real_distribution<double> unit(0.0, 1.0);
    std::vector<Depth> d(n);
    for (uint32_t s = 0; s < n; ++s) {
        if (s > 0 && unit(rng) < o.coincident_fraction) {
            d[s] = d[s - 1];
            continue;
        }
        // Coarse depths make exact ties between different samples' boundaries likely too.
        const float z = float(std::floor(unit(rng) * 400.0) * 0.25 + 1.0);
        float zb = z;
        if (o.zback && unit(rng) < o.volume_fraction)
            zb = z + float(0.25 * (1 + std::floor(unit(rng) * 40.0)));
        else if (o.zback && unit(rng) < 0.05)
            zb = z - 0.5f; // ZBack < Z: a point sample by OpenEXR's rule
        d[s] = {z, zb};
    }
    std::stable_sort(d.begin(), d.end(), [](const Depth& a, const Depth& b) {
        const float ab = std::max(a.z, a.zback), bb = std::max(b.z, b.zback);
        return a.z < b.z || (a.z == b.z && ab < bb);
    });
    if (unit(rng) < o.unsorted_fraction)
        std::shuffle(d.begin(), d.end(), rng);
    return d;
}

float draw_alpha(std::mt19937_64& rng, const RandomDeepOptions& o)
{
    std::uniform_real_distribution<double> unit(0.0, 1.0);
    const double r = unit(rng);
    if (r < o.opaque_fraction)
        return 1.0f;
    if (r < o.opaque_fraction + o.zero_alpha_fraction)
        return 0.0f;
    return float(unit(rng) * 0.9 + 0.01);
}

} // namespace

fpc::DeepImage random_deep(const RandomDeepOptions& o)
{
    const fpc::Box2i window{o.xmin, o.ymin, o.xmin + o.width - 1, o.ymin + o.height - 1};
    fpc::DeepImage image(window, window, fpc::make_channel_table(channel_specs(o)));
    std::mt19937_64 rng(o.seed);
    std::uniform_real_distribution<double> unit(0.0, 1.0);

    std::vector<uint32_t> counts(size_t(image.pixel_count()));
    for (uint32_t& c : counts)
        c = draw_count(rng, o);
    if (o.big_pixel_samples > 0 && !counts.empty())
        counts[0] = o.big_pixel_samples;
    image.set_sample_counts(counts.data());

    const auto& channels = image.channels();
    const int z = image.find_channel("Z");
    const int zback = image.find_channel("ZBack");
    const int id = image.find_channel("id");
    for (int64_t p = 0; p < image.pixel_count(); ++p) {
        const uint64_t first = image.offsets()[p];
        const std::vector<Depth> depths = draw_depths(rng, o, counts[size_t(p)]);
        for (uint32_t s = 0; s < counts[size_t(p)]; ++s) {
            const uint64_t i = first + s;
            image.floats(z)[i] = depths[s].z;
            if (zback >= 0)
                image.floats(zback)[i] = depths[s].zback;
            if (id >= 0)
                image.uints(id)[i] = uint32_t(rng() % 7);
            for (size_t c = 0; c < channels.size(); ++c)
                if (channels[c].role == fpc::ChannelRole::Alpha)
                    image.floats(int(c))[i] = draw_alpha(rng, o);
            for (size_t c = 0; c < channels.size(); ++c) {
                if (channels[c].role != fpc::ChannelRole::Color || channels[c].alpha < 0)
                    continue;
                const float a = image.floats(channels[c].alpha)[i];
                // Premultiplied; a transparent sample sometimes still emits (additive light).
                const float colour = a > 0.0f ? a * float(unit(rng))
                                              : (unit(rng) < 0.5 ? float(0.2 * unit(rng)) : 0.0f);
                image.floats(int(c))[i] = colour * o.alpha_scale;
            }
            for (size_t c = 0; c < channels.size(); ++c)
                if (channels[c].role == fpc::ChannelRole::Alpha)
                    image.floats(int(c))[i] *= o.alpha_scale;
        }
    }
    return image;
}

} // namespace fpc_test
