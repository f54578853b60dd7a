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

std::vector<CheckedChannel> checked_channels(const DeepImage& image)
{
    std::vector<CheckedChannel> checked;
    for (int c = 0; c < image.channel_count(); ++c)
        if (image.channels()[size_t(c)].type != PixelType::Uint &&
            !is_subpixel_mask_channel(image.channels()[size_t(c)].name)) // bits, not values
            checked.push_back({c, bounds_of(rule_of(image.channels()[size_t(c)].role))});
    return checked;
}

} // namespace

void validate_samples(const DeepImage& image)
{
    const std::vector<CheckedChannel> checked = checked_channels(image);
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

const char* to_string(InvalidPolicy policy) noexcept
{
    switch (policy) {
    case InvalidPolicy::Error: return "error";
    case InvalidPolicy::Clamp: return "clamp";
    case InvalidPolicy::Drop: return "drop";
    }
    return "?";
}

InvalidPolicy parse_invalid_policy(std::string_view word)
{
    for (InvalidPolicy p : {InvalidPolicy::Error, InvalidPolicy::Clamp, InvalidPolicy::Drop})
        if (word == to_string(p))
            return p;
    throw Error(ErrorCode::InvalidArgument, "unknown invalid-input policy \"" + std::string(word) +
                                                "\" (expected error, clamp or drop)");
}

namespace {

/// Clamp's repair of one value (the table in validate.h); false when the sample must go.
bool clamp_value(float& v, Rule rule)
{
    if (std::isnan(v)) {
        v = 0.0f;
        return rule != Rule::Depth;
    }
    const Bounds b = bounds_of(rule);
    v = std::min(std::max(v, b.lo), b.hi);
    return true;
}

/// Rebuilds image without the samples whose `drop` flag is set, keeping the others' order.
void drop_samples(DeepImage& image, const std::vector<uint8_t>& drop)
{
    std::vector<uint32_t> counts(size_t(image.pixel_count()));
    tbb::parallel_for(int64_t(0), image.pixel_count(), [&](int64_t p) {
        uint32_t n = 0;
        for (uint64_t i = image.offsets()[p]; i < image.offsets()[p + 1]; ++i)
            n += drop[i] ? 0 : 1;
        counts[size_t(p)] = n;
    });
    DeepImage kept(image.data_window(), image.display_window(), image.channels());
    kept.set_sample_counts(counts.data());
    kept.set_state(image.state());
    tbb::parallel_for(int64_t(0), image.pixel_count(), [&](int64_t p) {
        uint64_t out = kept.offsets()[p];
        for (uint64_t i = image.offsets()[p]; i < image.offsets()[p + 1]; ++i) {
            if (drop[i])
                continue;
            for (int c = 0; c < image.channel_count(); ++c) {
                if (image.channels()[size_t(c)].type == PixelType::Uint)
                    kept.uints(c)[out] = image.uints(c)[i];
                else
                    kept.floats(c)[out] = image.floats(c)[i];
            }
            ++out;
        }
    });
    image = std::move(kept);
}

} // namespace

InvalidReport apply_invalid_policy(DeepImage& image, InvalidPolicy policy,
                                   const std::string& source)
{
    InvalidReport report;
    if (policy == InvalidPolicy::Error) {
        try {
            validate_samples(image);
        } catch (const Error& e) {
            throw Error(e.code(), source + ": " + e.what());
        }
        return report;
    }
    const std::vector<CheckedChannel> checked = checked_channels(image);
    const uint64_t total = image.sample_count();
    std::vector<uint8_t> drop(total, 0);
    std::atomic<uint64_t> clamped{0};
    tbb::parallel_for(tbb::blocked_range<uint64_t>(0, total, k_block_samples),
                      [&](const tbb::blocked_range<uint64_t>& r) {
                          uint64_t fixed = 0;
                          for (const CheckedChannel& ch : checked) {
                              float* data = image.floats(ch.index);
                              if (all_within(data + r.begin(), data + r.end(), ch.bounds))
                                  continue;
                              const Rule rule = rule_of(image.channels()[size_t(ch.index)].role);
                              for (uint64_t i = r.begin(); i != r.end(); ++i) {
                                  if (data[i] >= ch.bounds.lo && data[i] <= ch.bounds.hi)
                                      continue;
                                  if (policy == InvalidPolicy::Drop || !clamp_value(data[i], rule))
                                      drop[i] = 1;
                                  else
                                      ++fixed;
                              }
                          }
                          clamped += fixed;
                      });
    report.values_clamped = clamped;
    report.samples_dropped = uint64_t(std::count(drop.begin(), drop.end(), uint8_t(1)));
    if (report.samples_dropped > 0)
        drop_samples(image, drop);
    return report;
}

FPC_NAMESPACE_END
