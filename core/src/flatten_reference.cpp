// The reference flatten (flatten_reference.h): SPEC.md sections 2 to 4, literally, per pixel,
// serially, in double precision. Every fast path is tested against this file, so it favours
// being obviously right over being fast:
//   gather -> stable sort by (Z, ZBack) -> split volumes at every boundary -> sort the pieces
//   -> merge coincident pieces (opaque-exact) -> composite front to back per alpha group.
#include <fpc/detail/sample_math.h>
#include <fpc/error.h>
#include <fpc/flatten.h>
#include <fpc/flatten_reference.h>

#include <algorithm>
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

/// A source channel and where its result goes in dst.
struct Slot {
    int src = -1;
    int dst = -1;
};

/// What the flatten needs to know about the channels, worked out once per call.
struct Layout {
    int z = -1;                ///< source Z channel, -1 when absent (every sample is then at 0)
    int zback = -1;            ///< source ZBack channel, -1 when absent
    int dst_z = -1;            ///< Z in dst
    std::vector<Slot> alphas;  ///< alpha channels (each is its own alpha group)
    std::vector<Slot> colours; ///< colour channels; src.channels()[colour.src].alpha is its group
    std::vector<Slot> ids;     ///< UINT identifiers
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

Layout make_layout(const FlatImage& dst, const DeepImage& src)
{
    if (!dst.data_window().contains(src.data_window()))
        throw Error(ErrorCode::InvalidArgument,
                    "flatten_reference: the flat image's data window does not contain the deep "
                    "image's");
    Layout layout;
    const std::vector<Channel>& channels = src.channels();
    for (int c = 0; c < int(channels.size()); ++c) {
        const Channel& channel = channels[c];
        const bool depth = channel.role == ChannelRole::Z || channel.role == ChannelRole::ZBack;
        if (depth && channel.type == PixelType::Uint)
            throw Error(ErrorCode::InvalidArgument, "flatten_reference: depth channel \"" +
                                                        channel.name +
                                                        "\" is UINT (expected half or float)");
        switch (channel.role) {
        case ChannelRole::ZBack: layout.zback = c; break;
        case ChannelRole::Z:
            layout.z = c;
            layout.dst_z = dst_channel(dst, channel);
            break;
        case ChannelRole::Alpha: layout.alphas.push_back({c, dst_channel(dst, channel)}); break;
        case ChannelRole::Id: layout.ids.push_back({c, dst_channel(dst, channel)}); break;
        case ChannelRole::Color:
            if (channel.alpha < 0)
                throw Error(ErrorCode::MissingChannel,
                            "channel \"" + channel.name +
                                "\" has no alpha channel to composite it with (it looks for "
                                "AR/RA, AG/GA, AB/BA or A in its layer and the layers around it)");
            layout.colours.push_back({c, dst_channel(dst, channel)});
            break;
        }
    }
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
        s.value.assign(src.channels().size(), 0.0);
        for (const Slot& a : layout.alphas)
            s.value[a.src] = read_value(src, a.src, i);
        for (const Slot& c : layout.colours)
            s.value[c.src] = read_value(src, c.src, i);
        samples.push_back(std::move(s));
    }
    return samples;
}

/// Step 3a: splits every volume sample at every sample's Z and ZBack strictly inside it (its
/// own lie on its edges, so "every other sample's" is the same set). A piece covering the
/// fraction x of its sample gets alpha split_alpha(a, x) and colour c * split_colour_scale(a, x),
/// a being the colour's own associated alpha. Computing each piece from the whole sample equals
/// splitting the back part again and again (1-(1-a)^x composes: (1-a)^(x*y) = ((1-a)^x)^y).
std::vector<Sample> split_volumes(const std::vector<Sample>& samples, const DeepImage& src,
                                  const Layout& layout)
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
                const double alpha = s.value[src.channels()[c.src].alpha];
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
                        std::vector<Sample>::const_iterator last, const DeepImage& src,
                        const Layout& layout)
{
    Sample merged = *first;
    if (last - first == 1)
        return merged;
    for (const Slot& a : layout.alphas) {
        int opaque = 0;
        for (auto s = first; s != last; ++s)
            opaque += detail::is_opaque(s->value[a.src]) ? 1 : 0;

        // The alpha channel itself: a colour of its own group whose colour is its alpha.
        std::vector<int> channels = {a.src};
        for (const Slot& c : layout.colours)
            if (src.channels()[c.src].alpha == a.src)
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
std::vector<Sample> tidy(const std::vector<Sample>& sorted, const DeepImage& src,
                         const Layout& layout)
{
    std::vector<Sample> pieces = split_volumes(sorted, src, layout);
    std::stable_sort(pieces.begin(), pieces.end(), depth_less);
    std::vector<Sample> result;
    for (auto first = pieces.cbegin(); first != pieces.cend();) {
        auto last = first + 1;
        while (last != pieces.cend() && same_depth(*first, *last))
            ++last;
        result.push_back(merge_coincident(first, last, src, layout));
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

void flatten_pixel(FlatImage& dst, int64_t dst_pixel, const DeepImage& src, int64_t src_pixel,
                   const Layout& layout)
{
    // Steps 1 and 2: gather, stable sort.
    std::vector<Sample> sorted = gather(src, layout, src_pixel);
    std::stable_sort(sorted.begin(), sorted.end(), depth_less);

    // SPEC.md section 4: a pixel whose samples all have zero alpha flattens like an empty one
    // (colour and alpha 0, Z = +inf), however much colour its samples carry.
    const Sample* front = front_sample(sorted, layout);
    const std::vector<Sample> samples = front ? tidy(sorted, src, layout) : std::vector<Sample>();

    // Step 4: front to back, per alpha group; over() adds nothing once alpha reaches 1.
    // Each colour channel carries its own copy of its group's accumulated alpha.
    for (const Slot& a : layout.alphas) {
        double acc_alpha = 0.0;
        double unused = 0.0;
        for (const Sample& s : samples)
            detail::over(acc_alpha, unused, s.value[a.src], s.value[a.src]);
        dst.floats(a.dst)[dst_pixel] = float(acc_alpha);
    }
    for (const Slot& c : layout.colours) {
        const int alpha = src.channels()[c.src].alpha;
        double acc_alpha = 0.0;
        double acc_colour = 0.0;
        for (const Sample& s : samples)
            detail::over(acc_alpha, acc_colour, s.value[alpha], s.value[c.src]);
        dst.floats(c.dst)[dst_pixel] = float(acc_colour);
    }

    // Step 5: Z and ids from the first original sample with non-zero alpha.
    if (layout.dst_z >= 0) {
        const double z = front ? front->z : std::numeric_limits<double>::infinity();
        dst.floats(layout.dst_z)[dst_pixel] = float(z);
    }
    for (const Slot& id : layout.ids)
        dst.uints(id.dst)[dst_pixel] = front ? src.uints(id.src)[front->index] : 0u;
}

} // namespace

void flatten_reference(FlatImage& dst, const DeepImage& src)
{
    const Layout layout = make_layout(dst, src);
    const Box2i& window = src.data_window();
    for (int y = window.ymin; y <= window.ymax; ++y)
        for (int x = window.xmin; x <= window.xmax; ++x)
            flatten_pixel(dst, dst.pixel_index(x, y), src, src.pixel_index(x, y), layout);
}

FPC_NAMESPACE_END
