// deep_merge(): channel union and per-input sources resolved once, then one parallel pass over
// the output rows copying each input's samples of the pixel after the previous inputs'.
#include <fpc/deep_merge.h>
#include <fpc/error.h>

#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <string>

FPC_NAMESPACE_BEGIN

namespace {

std::string input_name(const MergeOptions& options, size_t k)
{
    if (k < options.names.size() && !options.names[k].empty())
        return options.names[k];
    return "input " + std::to_string(k);
}

/// The union of the inputs' channels by name, in order of first appearance.
std::vector<ChannelSpec> union_channels(const std::vector<const DeepImage*>& inputs,
                                        const MergeOptions& options)
{
    std::vector<ChannelSpec> specs;
    for (size_t k = 0; k < inputs.size(); ++k) {
        for (const Channel& c : inputs[k]->channels()) {
            auto it = std::find_if(specs.begin(), specs.end(),
                                   [&](const ChannelSpec& s) { return s.name == c.name; });
            if (it == specs.end()) {
                specs.push_back({c.name, c.type});
                continue;
            }
            if ((it->type == PixelType::Uint) != (c.type == PixelType::Uint))
                throw Error(ErrorCode::InvalidArgument,
                            "deep_merge: channel \"" + c.name + "\" is UINT in one input and " +
                                "half or float in " + input_name(options, k));
            if (c.type == PixelType::Float)
                it->type = PixelType::Float;
        }
    }
    return specs;
}

/// Where an input's values of one output channel come from.
struct Source {
    int channel = -1;      ///< input channel to copy, or -1 for `constant`
    float constant = 0.0f; ///< value of every sample when channel < 0
};

bool has_alpha(const DeepImage& image)
{
    return std::any_of(image.channels().begin(), image.channels().end(),
                       [](const Channel& c) { return c.role == ChannelRole::Alpha; });
}

/// Sources of every output channel in input k.
std::vector<Source> resolve_sources(const DeepImage& input, size_t k,
                                    const std::vector<Channel>& out, const MergeOptions& options)
{
    if (!has_alpha(input) && !options.missing_alpha)
        throw Error(ErrorCode::MissingChannel,
                    "deep_merge: " + input_name(options, k) +
                        " has no alpha channel (supply one with the missing alpha option)");
    std::vector<Source> sources(out.size());
    for (size_t c = 0; c < out.size(); ++c) {
        sources[c].channel = input.find_channel(out[c].name);
        if (sources[c].channel >= 0)
            continue;
        if (out[c].role == ChannelRole::ZBack)
            sources[c].channel = input.find_channel("Z");
        if (out[c].role != ChannelRole::Alpha)
            continue;
        sources[c].channel = find_alpha_stand_in(input.channels(), out[c].name);
        if (sources[c].channel >= 0)
            continue;
        if (options.missing_alpha) {
            sources[c].constant = *options.missing_alpha;
            continue;
        }
        for (const Channel& colour : out)
            if (colour.role == ChannelRole::Color && colour.alpha == int(c) &&
                input.find_channel(colour.name) >= 0)
                throw Error(ErrorCode::MissingChannel,
                            "deep_merge: " + input_name(options, k) + " has channel \"" +
                                colour.name + "\" but no alpha for it (no \"" + out[c].name +
                                "\" or an alpha it falls back to)");
    }
    return sources;
}

Box2i union_box(const Box2i& a, const Box2i& b)
{
    if (a.empty())
        return b;
    if (b.empty())
        return a;
    return {std::min(a.xmin, b.xmin), std::min(a.ymin, b.ymin), std::max(a.xmax, b.xmax),
            std::max(a.ymax, b.ymax)};
}

} // namespace

DeepImage deep_merge(const std::vector<const DeepImage*>& inputs, const MergeOptions& options,
                     const Exec& exec)
{
    if (inputs.empty())
        throw Error(ErrorCode::InvalidArgument, "deep_merge: no inputs");
    for (size_t k = 0; k < inputs.size(); ++k)
        if (!inputs[k])
            throw Error(ErrorCode::InvalidArgument,
                        "deep_merge: " + input_name(options, k) + " is null");
    Box2i window;
    for (const DeepImage* in : inputs)
        window = union_box(window, in->data_window());
    DeepImage dst(window, inputs[0]->display_window(),
                  make_channel_table(union_channels(inputs, options)));
    std::vector<std::vector<Source>> sources;
    for (size_t k = 0; k < inputs.size(); ++k)
        sources.push_back(resolve_sources(*inputs[k], k, dst.channels(), options));

    const auto samples_of = [&](const DeepImage& in, int x, int y) -> uint32_t {
        return in.data_window().contains(x, y) ? in.samples_in_pixel(in.pixel_index(x, y)) : 0;
    };
    const int threads = exec.threads > 0 ? exec.threads : tbb::task_arena::automatic;
    tbb::task_arena arena(threads);
    arena.execute([&] {
        std::vector<uint32_t> counts(size_t(dst.pixel_count()));
        tbb::parallel_for(window.ymin, window.ymax + 1, [&](int y) {
            for (int x = window.xmin; x <= window.xmax; ++x) {
                uint32_t n = 0;
                for (const DeepImage* in : inputs)
                    n += samples_of(*in, x, y);
                counts[size_t(dst.pixel_index(x, y))] = n;
            }
        });
        dst.set_sample_counts(counts.data());
        tbb::parallel_for(window.ymin, window.ymax + 1, [&](int y) {
            for (int x = window.xmin; x <= window.xmax; ++x) {
                uint64_t out = dst.offsets()[dst.pixel_index(x, y)];
                for (size_t k = 0; k < inputs.size(); ++k) {
                    const DeepImage& in = *inputs[k];
                    const uint32_t n = samples_of(in, x, y);
                    if (n == 0)
                        continue;
                    const uint64_t first = in.offsets()[in.pixel_index(x, y)];
                    for (int c = 0; c < dst.channel_count(); ++c) {
                        const Source& s = sources[k][size_t(c)];
                        if (dst.channels()[c].type == PixelType::Uint) {
                            uint32_t* to = dst.uints(c) + out;
                            if (s.channel >= 0)
                                std::copy_n(in.uints(s.channel) + first, n, to);
                            else
                                std::fill_n(to, n, 0u);
                        } else {
                            float* to = dst.floats(c) + out;
                            if (s.channel >= 0)
                                std::copy_n(in.floats(s.channel) + first, n, to);
                            else
                                std::fill_n(to, n, s.constant);
                        }
                    }
                    out += n;
                }
            }
        });
    });
    return dst;
}

FPC_NAMESPACE_END
