// The reference flatten (flatten_reference.h): SPEC.md sections 2 to 4, literally, per pixel,
// serially, in double precision. Every fast path is tested against this file, so it favours
// being obviously right over being fast:
//   gather -> stable sort by (Z, ZBack) -> split volumes at every boundary -> sort the pieces
//   -> merge coincident pieces (opaque-exact) -> composite front to back per alpha group.
#include <fpc/detail/sample_math.h>
#include <fpc/error.h>
#include <fpc/flatten.h>
#include <fpc/flatten_reference.h>
#include <fpc/subpixel_mask.h>

#include <algorithm>
#include <array>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

FPC_NAMESPACE_BEGIN

namespace {

/// One sample of a pixel, in double. A point sample has zback == z.
struct Sample {
    double z = 0.0;
    double zback = 0.0;
    uint64_t index = 0;        ///< the source sample it comes from (ids are read from there)
    std::vector<double> value; ///< by source channel index; only alpha and colour are filled

    bool is_volume() const { return zback > z; }
};

/// Sorted order (SPEC.md section 2): Z ascending, then ZBack ascending; used with stable_sort.
bool depth_less(const Sample& a, const Sample& b)
{
    if (a.z != b.z)
        return a.z < b.z;
    return a.zback < b.zback;
}

bool same_depth(const Sample& a, const Sample& b)
{
    return a.z == b.z && a.zback == b.zback;
}

/// A source channel (a value index of Sample) and where its composite goes in dst (-1: its
/// output has another policy, or it has none).
struct Slot {
    int src = -1;
    int dst = -1;
    int alpha = -1; ///< the value index of its alpha group (colours)
};

/// A front, min or max output.
struct Selected {
    int src = -1;
    int dst = -1;
    ChannelPolicy policy = ChannelPolicy::Front;
    ChannelRole role = ChannelRole::Color;
};

/// What the flatten needs to know about the channels, worked out once per call.
struct Layout {
    int z = -1;         ///< source Z channel, -1 when absent (every sample is then at 0)
    int zback = -1;     ///< source ZBack channel, -1 when absent
    int dst_z = -1;     ///< Z in dst under the depth policy
    int dst_zback = -1; ///< ZBack in dst under the depth policy (range mode)
    ZMode z_mode = ZMode::Front;
    int coverage = -1; ///< the coverage alpha's channel
    float empty_depth = 0.0f;
    bool inverse_depth = false;
    std::vector<Slot> alphas;  ///< alpha channels (each is its own alpha group)
    std::vector<Slot> colours; ///< colour channels
    std::vector<Selected> selected;
    int values = 0; ///< size of Sample::value
    /// FlattenOptions::colour_matrix: applied to every sample's premultiplied colours as they
    /// are read, so the composite of converted samples is what the backends' finish must equal.
    std::array<int, 3> matrix_src = {-1, -1, -1};
    std::array<double, 9> matrix = {};
};

double read_value(const DeepImage& src, int channel, uint64_t sample)
{
    if (src.channels()[channel].type == PixelType::Uint)
        return double(src.uints(channel)[sample]);
    return double(src.floats(channel)[sample]);
}

int dst_channel(const FlatImage& dst, const Channel& channel)
{
    const int index = dst.find_channel(channel.name);
    if (index < 0)
        throw Error(ErrorCode::InvalidArgument,
                    "flatten_reference: the flat image has no channel \"" + channel.name +
                        "\" (make it with make_flat_image)");
    const bool dst_uint = dst.channels()[index].type == PixelType::Uint;
    const bool src_uint = channel.type == PixelType::Uint;
    if (dst_uint != src_uint)
        throw Error(ErrorCode::InvalidArgument, "flatten_reference: channel \"" + channel.name +
                                                    "\" is UINT in one image and not in the other");
    return index;
}

/// The coverage alpha (ZMode in channel_policy.h): base-layer "A", else the first alpha.
int coverage_channel(const std::vector<Channel>& channels)
{
    for (int c = 0; c < int(channels.size()); ++c)
        if (channels[c].name == "A" && channels[c].role == ChannelRole::Alpha)
            return c;
    for (int c = 0; c < int(channels.size()); ++c)
        if (channels[c].role == ChannelRole::Alpha)
            return c;
    return -1;
}

/// The matrix's channels: colours composited with one alpha (colour_matrix.h).
void set_matrix(Layout& layout, const std::vector<Channel>& channels, const FlattenOptions& options)
{
    for (size_t k = 0; k < 3; ++k) {
        const std::string& name = options.colour_matrix->channels[k];
        const int c = find_channel(channels, name);
        const Channel* channel = c >= 0 ? &channels[size_t(c)] : nullptr;
        const bool composited =
            channel && channel->role == ChannelRole::Color && channel->alpha >= 0 &&
            channel_policy(*channel, options.channel_rules) == ChannelPolicy::Composite;
        const bool same_alpha =
            k == 0 || (channel && channel->alpha == channels[size_t(layout.matrix_src[0])].alpha);
        if (!composited || !same_alpha)
            throw Error(ErrorCode::InvalidArgument,
                        "flatten_reference: colour matrix channel \"" + name +
                            "\" is not a composited colour of the first one's alpha");
        layout.matrix_src[k] = c;
    }
    layout.matrix = options.colour_matrix->m;
}

Layout make_layout(const FlatImage& dst, const DeepImage& src, const FlattenOptions& options)
{
    if (!dst.data_window().contains(src.data_window()))
        throw Error(ErrorCode::InvalidArgument,
                    "flatten_reference: the flat image's data window does not contain the deep "
                    "image's");
    Layout layout;
    layout.z_mode = options.z_mode;
    layout.empty_depth = options.empty_depth;
    layout.inverse_depth = options.inverse_depth;
    const std::vector<Channel>& channels = src.channels();
    layout.coverage = coverage_channel(channels);
    layout.values = int(channels.size());
    for (int c = 0; c < int(channels.size()); ++c) {
        const Channel& channel = channels[c];
        if (is_subpixel_mask_channel(channel.name))
            continue; // OpenDCX mask bits: no output (flatten.h)
        const bool depth = channel.role == ChannelRole::Z || channel.role == ChannelRole::ZBack;
        if (depth && channel.type == PixelType::Uint)
            throw Error(ErrorCode::InvalidArgument, "flatten_reference: depth channel \"" +
                                                        channel.name +
                                                        "\" is UINT (expected half or float)");
        const ChannelPolicy policy = channel_policy(channel, options.channel_rules);
        const bool composite = policy == ChannelPolicy::Composite;
        if (policy == ChannelPolicy::Front || policy == ChannelPolicy::Min ||
            policy == ChannelPolicy::Max)
            layout.selected.push_back({c, dst_channel(dst, channel), policy, channel.role});
        switch (channel.role) {
        case ChannelRole::ZBack: layout.zback = c; break;
        case ChannelRole::Z:
            layout.z = c;
            if (policy == ChannelPolicy::Depth)
                layout.dst_z = dst_channel(dst, channel);
            break;
        case ChannelRole::Alpha:
            layout.alphas.push_back({c, composite ? dst_channel(dst, channel) : -1, c});
            break;
        case ChannelRole::Id: break;
        case ChannelRole::Color:
            if (channel.alpha < 0)
                throw Error(ErrorCode::MissingChannel,
                            "channel \"" + channel.name +
                                "\" has no alpha channel to composite it with (it looks for "
                                "AR/RA, AG/GA, AB/BA or A in its layer and the layers around it)");
            layout.colours.push_back(
                {c, composite ? dst_channel(dst, channel) : -1, channel.alpha});
            break;
        }
    }
    if (options.z_mode == ZMode::Range) {
        const bool zback_depth = layout.zback >= 0
                                     ? channel_policy(channels[size_t(layout.zback)],
                                                      options.channel_rules) == ChannelPolicy::Depth
                                     : layout.z >= 0;
        if (zback_depth)
            layout.dst_zback = dst_channel(dst, Channel{"ZBack", PixelType::Float});
    }
    if (options.colour_matrix)
        set_matrix(layout, channels, options);
    return layout;
}

/// Step 1: the samples of source pixel p, with ZBack < Z read as a point sample at Z.
std::vector<Sample> gather(const DeepImage& src, const Layout& layout, int64_t p)
{
    std::vector<Sample> samples;
    for (uint64_t i = src.offsets()[p]; i < src.offsets()[p + 1]; ++i) {
        Sample s;
        s.index = i;
        s.z = layout.z >= 0 ? read_value(src, layout.z, i) : 0.0;
        s.zback = layout.zback >= 0 ? read_value(src, layout.zback, i) : s.z;
        if (s.zback < s.z)
            s.zback = s.z;
        s.value.assign(size_t(layout.values), 0.0);
        for (const Slot& a : layout.alphas)
            s.value[a.src] = read_value(src, a.src, i);
        for (const Slot& c : layout.colours)
            s.value[c.src] = read_value(src, c.src, i);
        if (layout.matrix_src[0] >= 0) {
            double rgb[3];
            for (size_t r = 0; r < 3; ++r)
                rgb[r] = layout.matrix[3 * r] * s.value[size_t(layout.matrix_src[0])] +
                         layout.matrix[3 * r + 1] * s.value[size_t(layout.matrix_src[1])] +
                         layout.matrix[3 * r + 2] * s.value[size_t(layout.matrix_src[2])];
            for (size_t r = 0; r < 3; ++r)
                s.value[size_t(layout.matrix_src[r])] = rgb[r];
        }
        samples.push_back(std::move(s));
    }
    return samples;
}

/// Step 3a: splits every volume sample at every sample's Z and ZBack strictly inside it (its
/// own lie on its edges, so "every other sample's" is the same set). A piece covering the
/// fraction x of its sample gets alpha split_alpha(a, x) and colour c * split_colour_scale(a, x),
/// a being the colour's own associated alpha. Computing each piece from the whole sample equals
/// splitting the back part again and again (1-(1-a)^x composes: (1-a)^(x*y) = ((1-a)^x)^y).
std::vector<Sample> split_volumes(const std::vector<Sample>& samples, const Layout& layout)
{
    std::vector<double> boundaries;
    for (const Sample& s : samples) {
        boundaries.push_back(s.z);
        boundaries.push_back(s.zback);
    }
    std::sort(boundaries.begin(), boundaries.end());
    boundaries.erase(std::unique(boundaries.begin(), boundaries.end()), boundaries.end());

    std::vector<Sample> pieces;
    for (const Sample& s : samples) {
        const auto first_cut = std::upper_bound(boundaries.begin(), boundaries.end(), s.z);
        const auto end_cut = std::lower_bound(boundaries.begin(), boundaries.end(), s.zback);
        if (!s.is_volume() || first_cut >= end_cut) {
            pieces.push_back(s); // a point, or a volume nothing cuts: unchanged
            continue;
        }
        std::vector<double> edges = {s.z};
        edges.insert(edges.end(), first_cut, end_cut);
        edges.push_back(s.zback);
        const double length = s.zback - s.z;
        for (size_t k = 0; k + 1 < edges.size(); ++k) {
            const double x = (edges[k + 1] - edges[k]) / length;
            Sample piece = s;
            piece.z = edges[k];
            piece.zback = edges[k + 1];
            for (const Slot& a : layout.alphas)
                piece.value[a.src] = detail::split_alpha(s.value[a.src], x);
            for (const Slot& c : layout.colours) {
                const double alpha = s.value[c.alpha];
                piece.value[c.src] = s.value[c.src] * detail::split_colour_scale(alpha, x);
            }
            pieces.push_back(std::move(piece));
        }
    }
    return pieces;
}

/// A pairwise merge in progress for one colour channel of one non-opaque alpha group. The
/// merged optical depth u is kept (not recomputed from alpha), so the fold is associative.
struct MergeState {
    double alpha = 0.0;
    double depth = 0.0; ///< u: the sum of the merged samples' optical depths
    double colour = 0.0;

    /// v = u / a of the merged samples so far; 1 when transparent.
    double emission_weight() const { return detail::is_transparent(alpha) ? 1.0 : depth / alpha; }
};

MergeState merge_start(double alpha, double colour)
{
    return {alpha, detail::optical_depth(alpha), colour};
}

/// SPEC.md section 3, non-opaque merge of two coincident samples:
/// a = a1 + a2 - a1*a2, c = w * (c1*v1 + c2*v2), w = a / (u1 + u2) (1 when u1 + u2 == 0).
MergeState merge_pair(const MergeState& m, double alpha, double colour)
{
    MergeState out;
    out.alpha = m.alpha + alpha - m.alpha * alpha;
    out.depth = m.depth + detail::optical_depth(alpha);
    const double w = detail::merge_weight(out.alpha, out.depth);
    out.colour = w * (m.colour * m.emission_weight() + colour * detail::emission_weight(alpha));
    return out;
}

/// Step 3b: merges coincident samples [first, last) (same Z and ZBack) into one, per alpha group.
/// If any of them is opaque in a group, that group's merged alpha is exactly 1 and its colours
/// are the mean over the opaque samples; otherwise the pairwise fold above.
Sample merge_coincident(std::vector<Sample>::const_iterator first,
                        std::vector<Sample>::const_iterator last, const Layout& layout)
{
    Sample merged = *first;
    if (last - first == 1)
        return merged;
    // Ids (tidy_reference) come from the first coincident sample with non-zero alpha.
    for (auto s = first; s != last; ++s) {
        if (std::any_of(layout.alphas.begin(), layout.alphas.end(),
                        [&](const Slot& a) { return s->value[a.src] != 0.0; })) {
            merged.index = s->index;
            break;
        }
    }
    for (const Slot& a : layout.alphas) {
        int opaque = 0;
        for (auto s = first; s != last; ++s)
            opaque += detail::is_opaque(s->value[a.src]) ? 1 : 0;

        // The alpha channel itself: a colour of its own group whose colour is its alpha.
        std::vector<int> channels = {a.src};
        for (const Slot& c : layout.colours)
            if (c.alpha == a.src)
                channels.push_back(c.src);

        for (int ch : channels) {
            if (opaque > 0) {
                double sum = 0.0;
                for (auto s = first; s != last; ++s)
                    if (detail::is_opaque(s->value[a.src]))
                        sum += s->value[ch];
                merged.value[ch] = ch == a.src ? 1.0 : sum / opaque;
                continue;
            }
            MergeState m = merge_start(first->value[a.src], first->value[ch]);
            for (auto s = first + 1; s != last; ++s)
                m = merge_pair(m, s->value[a.src], s->value[ch]);
            merged.value[ch] = ch == a.src ? m.alpha : m.colour;
        }
    }
    return merged;
}

/// Step 3: the tidy form of sorted samples: split, sort the pieces, merge coincident pieces.
std::vector<Sample> tidy(const std::vector<Sample>& sorted, const Layout& layout)
{
    std::vector<Sample> pieces = split_volumes(sorted, layout);
    std::stable_sort(pieces.begin(), pieces.end(), depth_less);
    std::vector<Sample> result;
    for (auto first = pieces.cbegin(); first != pieces.cend();) {
        auto last = first + 1;
        while (last != pieces.cend() && same_depth(*first, *last))
            ++last;
        result.push_back(merge_coincident(first, last, layout));
        first = last;
    }
    return result; // sorted: the pieces were, and merging keeps each run's (Z, ZBack)
}

/// The first sample, in sorted order, with non-zero alpha in any alpha group; nullptr if none.
const Sample* front_sample(const std::vector<Sample>& sorted, const Layout& layout)
{
    for (const Sample& s : sorted)
        for (const Slot& a : layout.alphas)
            if (s.value[a.src] != 0.0)
                return &s;
    return nullptr;
}

/// Composites value `channel` of the tidy samples with alpha group `alpha` (SPEC.md section 4);
/// over() adds nothing once alpha reaches 1.
double composite(const std::vector<Sample>& samples, int alpha, int channel)
{
    double acc_alpha = 0.0;
    double acc_colour = 0.0;
    for (const Sample& s : samples)
        detail::over(acc_alpha, acc_colour, s.value[alpha], s.value[channel]);
    return acc_colour;
}

bool is_visible(const Sample& s, const Layout& layout)
{
    for (const Slot& a : layout.alphas)
        if (s.value[a.src] != 0.0)
            return true;
    return false;
}

/// The value a front, min or max output reads from an original sample.
double selected_value(const DeepImage& src, const Selected& sel, const Sample& s)
{
    if (sel.role == ChannelRole::Z)
        return s.z;
    if (sel.role == ChannelRole::ZBack)
        return s.zback;
    return read_value(src, sel.src, s.index);
}

/// Front: the front sample's value; min and max: over the visible original samples.
double select(const DeepImage& src, const Selected& sel, const std::vector<Sample>& sorted,
              const Sample& front, const Layout& layout)
{
    double best = selected_value(src, sel, front);
    if (sel.policy == ChannelPolicy::Front)
        return best;
    for (const Sample& s : sorted) {
        if (!is_visible(s, layout))
            continue;
        const double v = selected_value(src, sel, s);
        best = sel.policy == ChannelPolicy::Max ? std::max(best, v) : std::min(best, v);
    }
    return best;
}

/// Z under the depth policy (ZMode), or the fill value where it is undefined.
double flat_depth(const std::vector<Sample>& sorted, const std::vector<Sample>& tidy_samples,
                  const Sample& front, const Layout& layout)
{
    switch (layout.z_mode) {
    case ZMode::Front: return front.z;
    case ZMode::Opaque:
        // Walk the tidy samples: accumulated alpha first reaches 1 at an opaque one.
        for (const Sample& s : tidy_samples)
            if (detail::is_opaque(s.value[layout.coverage]))
                return s.z;
        return layout.empty_depth;
    case ZMode::Filtered: {
        // Each tidy sample's midpoint times its coverage alpha, composited like a colour.
        double acc_alpha = 0.0;
        double acc_depth = 0.0;
        for (const Sample& s : tidy_samples) {
            const double a = s.value[layout.coverage];
            detail::over(acc_alpha, acc_depth, a, 0.5 * (s.z + s.zback) * a);
        }
        if (!(float(acc_alpha) > 0.0f))
            return layout.empty_depth;
        return acc_depth / acc_alpha;
    }
    case ZMode::Range: break;
    }
    double z = front.z;
    for (const Sample& s : sorted)
        if (is_visible(s, layout))
            z = std::min(z, s.z);
    return z;
}

float depth_out(double z, const Layout& layout)
{
    const float value = float(z);
    return layout.inverse_depth ? float(1.0 / double(value)) : value;
}

void write_empty(FlatImage& dst, int64_t dst_pixel, const Layout& layout)
{
    for (const Slot& a : layout.alphas)
        if (a.dst >= 0)
            dst.floats(a.dst)[dst_pixel] = 0.0f;
    for (const Slot& c : layout.colours)
        if (c.dst >= 0)
            dst.floats(c.dst)[dst_pixel] = 0.0f;
    const float fill = depth_out(layout.empty_depth, layout);
    if (layout.dst_z >= 0)
        dst.floats(layout.dst_z)[dst_pixel] = fill;
    if (layout.dst_zback >= 0)
        dst.floats(layout.dst_zback)[dst_pixel] = fill;
    for (const Selected& sel : layout.selected) {
        if (dst.channels()[sel.dst].type == PixelType::Uint)
            dst.uints(sel.dst)[dst_pixel] = 0u;
        else
            dst.floats(sel.dst)[dst_pixel] =
                sel.role == ChannelRole::Z || sel.role == ChannelRole::ZBack ? fill : 0.0f;
    }
}

void flatten_pixel(FlatImage& dst, int64_t dst_pixel, const DeepImage& src, int64_t src_pixel,
                   const Layout& layout)
{
    // Steps 1 and 2: gather, stable sort.
    std::vector<Sample> sorted = gather(src, layout, src_pixel);
    std::stable_sort(sorted.begin(), sorted.end(), depth_less);

    // SPEC.md section 4: a pixel whose samples all have zero alpha flattens like an empty one
    // (colour and alpha 0, depth the fill), however much colour its samples carry.
    const Sample* front = front_sample(sorted, layout);
    if (!front) {
        write_empty(dst, dst_pixel, layout);
        return;
    }
    const std::vector<Sample> samples = tidy(sorted, layout);

    // Step 4: front to back, per alpha group. Each colour channel carries its own copy of its
    // group's accumulated alpha; an alpha channel is its own group's colour.
    for (const Slot& a : layout.alphas)
        if (a.dst >= 0)
            dst.floats(a.dst)[dst_pixel] = float(composite(samples, a.src, a.src));
    for (const Slot& c : layout.colours)
        if (c.dst >= 0)
            dst.floats(c.dst)[dst_pixel] = float(composite(samples, c.alpha, c.src));

    // Step 5: depths and the front, min and max outputs, from the original samples.
    if (layout.dst_z >= 0)
        dst.floats(layout.dst_z)[dst_pixel] =
            depth_out(flat_depth(sorted, samples, *front, layout), layout);
    if (layout.dst_zback >= 0) {
        double back = front->zback;
        for (const Sample& s : sorted)
            if (is_visible(s, layout))
                back = std::max(back, s.zback);
        dst.floats(layout.dst_zback)[dst_pixel] = depth_out(back, layout);
    }
    for (const Selected& sel : layout.selected) {
        const double v = select(src, sel, sorted, *front, layout);
        if (dst.channels()[sel.dst].type == PixelType::Uint)
            dst.uints(sel.dst)[dst_pixel] = uint32_t(v);
        else if (sel.role == ChannelRole::Z || sel.role == ChannelRole::ZBack)
            dst.floats(sel.dst)[dst_pixel] = depth_out(v, layout);
        else
            dst.floats(sel.dst)[dst_pixel] = float(v);
    }
}

/// The layout of tidy_reference: every alpha and colour channel, no outputs.
Layout make_tidy_layout(const DeepImage& src)
{
    Layout layout;
    const std::vector<Channel>& channels = src.channels();
    layout.values = int(channels.size());
    for (int c = 0; c < int(channels.size()); ++c) {
        const Channel& channel = channels[c];
        switch (channel.role) {
        case ChannelRole::Z: layout.z = c; break;
        case ChannelRole::ZBack: layout.zback = c; break;
        case ChannelRole::Alpha: layout.alphas.push_back({c, -1, c}); break;
        case ChannelRole::Color:
            if (channel.alpha < 0)
                throw Error(ErrorCode::MissingChannel,
                            "tidy_reference: channel \"" + channel.name + "\" has no alpha");
            layout.colours.push_back({c, -1, channel.alpha});
            break;
        case ChannelRole::Id: break;
        }
    }
    if (layout.alphas.empty())
        throw Error(ErrorCode::MissingChannel, "tidy_reference: the deep image has no alpha");
    return layout;
}

/// TidyOptions' pruning, literally: drop all-zero samples, then every sample behind the first
/// one after which each alpha group is opaque or past the threshold.
std::vector<Sample> prune(std::vector<Sample> samples, const Layout& layout,
                          const TidyOptions& options)
{
    if (options.prune_transparent) {
        const auto all_zero = [&](const Sample& s) {
            for (const Slot& a : layout.alphas)
                if (s.value[a.src] != 0.0)
                    return false;
            for (const Slot& c : layout.colours)
                if (s.value[c.src] != 0.0)
                    return false;
            return true;
        };
        samples.erase(std::remove_if(samples.begin(), samples.end(), all_zero), samples.end());
    }
    if (!options.prune_occluded)
        return samples;
    std::vector<double> accumulated(layout.alphas.size(), 0.0);
    std::vector<bool> done(layout.alphas.size(), false);
    for (size_t k = 0; k < samples.size(); ++k) {
        for (size_t g = 0; g < layout.alphas.size(); ++g) {
            const double a = samples[k].value[layout.alphas[g].src];
            double unused = 0.0;
            detail::over(accumulated[g], unused, a, a);
            done[g] = done[g] || a >= 1.0 ||
                      (options.occluded_threshold < 1.0f &&
                       accumulated[g] >= double(options.occluded_threshold));
        }
        if (std::all_of(done.begin(), done.end(), [](bool d) { return d; })) {
            samples.resize(k + 1);
            break;
        }
    }
    return samples;
}

} // namespace

DeepImage tidy_reference(const DeepImage& src, const TidyOptions& options)
{
    const Layout layout = make_tidy_layout(src);
    std::vector<std::vector<Sample>> pixels(size_t(src.pixel_count()));
    std::vector<uint32_t> counts(pixels.size());
    for (int64_t p = 0; p < src.pixel_count(); ++p) {
        std::vector<Sample> sorted = gather(src, layout, p);
        std::stable_sort(sorted.begin(), sorted.end(), depth_less);
        pixels[size_t(p)] = prune(tidy(sorted, layout), layout, options);
        counts[size_t(p)] = uint32_t(pixels[size_t(p)].size());
    }
    DeepImage dst(src.data_window(), src.display_window(), src.channels());
    dst.set_sample_counts(counts.data());
    uint64_t out = 0;
    for (const std::vector<Sample>& pixel : pixels) {
        for (const Sample& s : pixel) {
            for (int c = 0; c < src.channel_count(); ++c) {
                const Channel& channel = src.channels()[c];
                if (channel.role == ChannelRole::Z)
                    dst.floats(c)[out] = float(s.z);
                else if (channel.role == ChannelRole::ZBack)
                    dst.floats(c)[out] = float(s.zback);
                else if (channel.role == ChannelRole::Id)
                    dst.uints(c)[out] = src.uints(c)[s.index];
                else
                    dst.floats(c)[out] = float(s.value[size_t(c)]);
            }
            ++out;
        }
    }
    dst.set_state(DeepState::Tidy);
    return dst;
}

void flatten_reference(FlatImage& dst, const DeepImage& src, const FlattenOptions& options)
{
    const Layout layout = make_layout(dst, src, options);
    const Box2i& window = src.data_window();
    for (int y = window.ymin; y <= window.ymax; ++y)
        for (int x = window.xmin; x <= window.xmax; ++x)
            flatten_pixel(dst, dst.pixel_index(x, y), src, src.pixel_index(x, y), layout);
}

FPC_NAMESPACE_END
