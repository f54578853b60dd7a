#include <fpc/error.h>
#include <fpc/subpixel_mask.h>
#include <fpc/validate.h>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <atomic>
#include <cfloat>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

FPC_NAMESPACE_BEGIN

namespace {

/// What a float channel's values must satisfy.
enum class Rule : uint8_t {
    Finite, ///< colour and auxiliary data: no NaN or Inf
    Unit,   ///< alpha: in [0, 1]
    Depth,  ///< Z and ZBack: finite and >= 0
};

Rule rule_of(ChannelRole role)
{
    switch (role) {
    case ChannelRole::Alpha: return Rule::Unit;
    case ChannelRole::Z:
    case ChannelRole::ZBack: return Rule::Depth;
    default: return Rule::Finite;
    }
}

/// Inclusive bounds of a rule. Comparisons with NaN are false, so NaN fails every rule.
struct Bounds {
    float lo;
    float hi;
};

Bounds bounds_of(Rule rule)
{
    switch (rule) {
    case Rule::Unit: return {0.0f, 1.0f};
    case Rule::Depth: return {0.0f, FLT_MAX};
    case Rule::Finite: break;
    }
    return {-FLT_MAX, FLT_MAX};
}

/// Whether every value of [begin, end) lies in the bounds. Branch-free so that it vectorises:
/// this runs over every sample of every band.
bool all_within(const float* begin, const float* end, Bounds b)
{
    unsigned ok = 1;
    for (const float* v = begin; v != end; ++v)
        ok &= unsigned(*v >= b.lo) & unsigned(*v <= b.hi);
    return ok != 0;
}

/// Index of the first value of [begin, end) outside the bounds, or end - begin.
size_t first_outside(const float* begin, const float* end, Bounds b)
{
    const float* v = begin;
    while (v != end && *v >= b.lo && *v <= b.hi)
        ++v;
    return size_t(v - begin);
}

std::string format_value(float value)
{
    char text[32];
    const auto result = std::to_chars(text, text + sizeof(text), value);
    return std::string(text, result.ptr);
}

std::string describe(const Channel& channel, Rule rule, float value)
{
    if (std::isnan(value))
        return "value is NaN";
    if (std::isinf(value))
        return std::string(value > 0 ? "value inf" : "value -inf") + " is infinite";
    if (rule == Rule::Unit)
        return "alpha " + format_value(value) + " is outside [0, 1]";
    return std::string(channel.role == ChannelRole::Z ? "depth " : "back depth ") +
           format_value(value) + " is negative";
}

/// Samples per task: large enough to amortise scheduling, small enough to balance two cores
/// and to stop soon after an invalid value is found.
constexpr uint64_t k_block_samples = uint64_t(1) << 15;

struct CheckedChannel {
    int index;
    Bounds bounds;
};

/// Index of the first sample in [begin, end) that breaks a rule in any checked channel, or
/// UINT64_MAX.
uint64_t first_invalid(const DeepImage& image, const std::vector<CheckedChannel>& checked,
                       uint64_t begin, uint64_t end)
{
    uint64_t bad = std::numeric_limits<uint64_t>::max();
    for (const CheckedChannel& ch : checked) {
        const float* data = image.floats(ch.index);
        if (!all_within(data + begin, data + end, ch.bounds))
            bad = std::min(bad, begin + first_outside(data + begin, data + end, ch.bounds));
    }
    return bad;
}

} // namespace

void validate_samples(const DeepImage& image)
{
    std::vector<CheckedChannel> checked;
    for (int c = 0; c < image.channel_count(); ++c)
        if (image.channels()[c].type != PixelType::Uint &&
            !is_subpixel_mask_channel(image.channels()[c].name)) // bits, not values
            checked.push_back({c, bounds_of(rule_of(image.channels()[c].role))});
    const uint64_t total = image.sample_count();
    if (checked.empty() || total == 0)
        return;

    // The first invalid value in row-major order is in the sample with the smallest index
    // (offsets are row-major), in its first failing channel. Blocks are split by samples, not
    // rows, so one deep pixel cannot serialise the check. Blocks after a known invalid sample are
    // skipped; blocks before it still run, so the answer does not depend on timing.
    constexpr uint64_t k_none = std::numeric_limits<uint64_t>::max();
    std::atomic<uint64_t> first_bad{k_none};
    const uint64_t blocks = (total + k_block_samples - 1) / k_block_samples;
    tbb::parallel_for(tbb::blocked_range<uint64_t>(0, blocks), [&](const auto& range) {
        for (uint64_t block = range.begin(); block != range.end(); ++block) {
            const uint64_t begin = block * k_block_samples;
            if (begin >= first_bad.load(std::memory_order_relaxed))
                return;
            const uint64_t bad =
                first_invalid(image, checked, begin, std::min(total, begin + k_block_samples));
            if (bad == k_none)
                continue;
            uint64_t seen = first_bad.load(std::memory_order_relaxed);
            while (bad < seen && !first_bad.compare_exchange_weak(seen, bad)) {
            }
            return;
        }
    });
    const uint64_t sample = first_bad.load();
    if (sample == k_none)
        return;

    const CheckedChannel* culprit = &checked.front();
    for (const CheckedChannel& ch : checked) {
        const float v = image.floats(ch.index)[sample];
        if (!(v >= ch.bounds.lo && v <= ch.bounds.hi)) {
            culprit = &ch;
            break;
        }
    }
    const uint64_t* offsets = image.offsets();
    const int64_t pixel =
        int64_t(std::upper_bound(offsets, offsets + image.pixel_count() + 1, sample) - offsets) - 1;
    const Box2i& window = image.data_window();
    const int width = window.width();
    const int x = window.xmin + int(pixel % width);
    const int y = window.ymin + int(pixel / width);
    const Channel& channel = image.channels()[culprit->index];
    const float value = image.floats(culprit->index)[sample];
    throw Error(ErrorCode::InvalidInput,
                "pixel (" + std::to_string(x) + ", " + std::to_string(y) + ") sample " +
                    std::to_string(sample - offsets[pixel]) + " channel \"" + channel.name +
                    "\": " + describe(channel, rule_of(channel.role), value));
}

FPC_NAMESPACE_END
