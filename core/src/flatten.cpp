#include "cpu/flatten_cpu_pvt.h"
#include "flatten_layout_pvt.h"

#include <fpc/error.h>
#include <fpc/flatten.h>
#include <fpc/subpixel_mask.h>

#include <tbb/task_arena.h>

#if FPC_HAVE_CUDA
#include "cuda/flatten_cuda.h"
#endif

#include <algorithm>
#include <ostream>
#include <string>

FPC_NAMESPACE_BEGIN

const char* to_string(Schedule schedule) noexcept
{
    switch (schedule) {
    case Schedule::Auto: return "auto";
    case Schedule::Pixel: return "pixel";
    case Schedule::Fragment: return "fragment";
    }
    return "?";
}

Schedule parse_schedule(std::string_view word)
{
    if (word == "auto")
        return Schedule::Auto;
    if (word == "pixel" || word == "ppc")
        return Schedule::Pixel;
    if (word == "fragment" || word == "fpc")
        return Schedule::Fragment;
    throw Error(ErrorCode::InvalidArgument, "unknown schedule \"" + std::string(word) +
                                                "\" (expected pixel, fragment or auto)");
}

std::ostream& operator<<(std::ostream& os, const SchedulePolicy& policy)
{
    return os << "SchedulePolicy{fragment_tail_ratio=" << policy.fragment_tail_ratio
              << ", fragment_min_depth=" << policy.fragment_min_depth << "}";
}

namespace {

/// Whether a deep channel has an output under `options` (flatten_channels' rule).
bool is_written(const Channel& channel, const FlattenOptions& options)
{
    if (is_subpixel_mask_channel(channel.name))
        return false; // bit patterns, not values (flatten_subpixel_masks reads them)
    const ChannelPolicy policy = channel_policy(channel, options.channel_rules);
    if (channel.role != ChannelRole::ZBack)
        return true;
    return policy != ChannelPolicy::Depth || options.z_mode == ZMode::Range;
}

} // namespace

Backend flatten_backend(const FlattenOptions& /*options*/, Backend requested)
{
    return resolve_backend(requested);
}

std::vector<Channel> flatten_channels(const std::vector<Channel>& channels,
                                      const FlattenOptions& options)
{
    std::vector<Channel> out;
    std::vector<int> new_index(channels.size(), -1);
    const bool add_zback = options.z_mode == ZMode::Range && find_channel(channels, "ZBack") < 0;
    for (size_t c = 0; c < channels.size(); ++c) {
        if (!is_written(channels[c], options))
            continue;
        new_index[c] = int(out.size());
        out.push_back(channels[c]);
        if (add_zback && channels[c].role == ChannelRole::Z)
            out.push_back({"ZBack", PixelType::Float, ChannelRole::ZBack, -1});
    }
    for (Channel& c : out)
        if (c.alpha >= 0)
            c.alpha = new_index[c.alpha];
    return out;
}

FlatImage make_flat_image(const Box2i& data_window, const Box2i& display_window,
                          const std::vector<Channel>& deep_channels, const FlattenOptions& options)
{
    return FlatImage(data_window, display_window, flatten_channels(deep_channels, options));
}

FlatImage make_flat_image(const DeepImage& src, const FlattenOptions& options)
{
    return make_flat_image(src.data_window(), src.display_window(), src.channels(), options);
}

Schedule choose_schedule(const DeepImage& src, const SchedulePolicy& policy)
{
    uint32_t deepest = 0;
    int64_t nonempty = 0;
    for (int64_t p = 0; p < src.pixel_count(); ++p) {
        const uint32_t n = src.samples_in_pixel(p);
        deepest = std::max(deepest, n);
        nonempty += n > 0;
    }
    if (nonempty == 0)
        return Schedule::Pixel;
    const double mean = double(src.sample_count()) / double(nonempty);
    const bool long_tail = deepest >= policy.fragment_min_depth &&
                           double(deepest) >= policy.fragment_tail_ratio * mean;
    return long_tail ? Schedule::Fragment : Schedule::Pixel;
}

void flatten(FlatImage& dst, const DeepImage& src, const FlattenOptions& options, const Exec& exec)
{
    const detail::FlattenLayout layout = detail::make_flatten_layout(src, dst, options);
    [[maybe_unused]] const Backend backend = flatten_backend(options, exec.backend);
#if FPC_HAVE_CUDA
    if (backend == Backend::Cuda) {
        cuda::flatten(dst, src, options);
        return;
    }
#endif
    const Schedule schedule = options.schedule == Schedule::Auto
                                  ? choose_schedule(src, options.policy)
                                  : options.schedule;
    const int threads = exec.threads > 0 ? exec.threads : tbb::task_arena::automatic;
    tbb::task_arena arena(threads);
    arena.execute([&] { cpu::flatten(dst, src, layout, schedule); });
}

FPC_NAMESPACE_END
