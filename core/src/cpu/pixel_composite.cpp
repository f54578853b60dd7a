#include "cpu/pixel_composite_pvt.h"

#include <fpc/detail/sample_math.h>

#include <algorithm>
#include <cmath>
#include <limits>

FPC_NAMESPACE_BEGIN
namespace cpu {

using detail::emission_weight;
using detail::escape_ratio;
using detail::is_opaque;
using detail::merge_weight;
using detail::optical_depth;

bool is_simple_pixel(const BandAccess& band, int64_t p)
{
    const uint64_t first = band.offsets[p];
    const uint64_t last = band.offsets[p + 1];
    for (uint64_t i = first; i < last; ++i) {
        if (band.depth_back(i) > band.depth(i))
            return false;
        if (i > first && !(band.depth(i) > band.depth(i - 1)))
            return false;
    }
    return true;
}

void simple_sums(const BandAccess& band, int64_t p, PixelScratch& s)
{
    const uint64_t first = band.offsets[p];
    const uint64_t last = band.offsets[p + 1];
    s.sums.assign(band.colour.size(), 0.0);
    s.group_alpha.resize(size_t(band.groups()));
    for (int g = 0; g < band.groups(); ++g) {
        const float* alpha = band.alpha[g];
        const std::vector<int>& colours = band.group_colours[size_t(g)];
        double t = 1.0;
        for (uint64_t i = first; i < last && t > 0.0; ++i) {
            for (int c : colours)
                s.sums[size_t(c)] += t * band.colour[size_t(c)][i];
            const double a = alpha[i];
            t = is_opaque(a) ? 0.0 : t * (1.0 - a);
        }
        s.group_alpha[size_t(g)] = 1.0 - t;
    }
}

void flatten_simple_pixel(const BandAccess& band, int64_t p, PixelScratch& s)
{
    const int64_t d = band.dst_index(p);
    const int64_t front = front_sample(band, p, true);
    if (front < 0) {
        write_empty_pixel(band, p);
        return;
    }
    simple_sums(band, p, s);
    for (int g = 0; g < band.groups(); ++g)
        write_group_alpha(band, g, p, s.group_alpha[size_t(g)]);
    for (size_t c = 0; c < band.colour.size(); ++c)
        band.colour_out[c][d] = float(s.sums[c]);
    write_front_values(band, p, front);
}

namespace {

/// Sorted distinct depths of the pixel and each sample's first and last event index.
void build_events(const BandAccess& band, int64_t p, PixelScratch& s)
{
    const uint64_t first = band.offsets[p];
    const uint32_t n = band.samples(p);
    s.positions.clear();
    for (uint32_t k = 0; k < n; ++k) {
        s.positions.push_back(band.depth(first + k));
        if (band.depth_back(first + k) > band.depth(first + k))
            s.positions.push_back(band.depth_back(first + k));
    }
    std::sort(s.positions.begin(), s.positions.end());
    s.positions.erase(std::unique(s.positions.begin(), s.positions.end()), s.positions.end());
    s.start.resize(n);
    s.end.resize(n);
    const auto index_of = [&](double depth) {
        return uint32_t(std::lower_bound(s.positions.begin(), s.positions.end(), depth) -
                        s.positions.begin());
    };
    for (uint32_t k = 0; k < n; ++k) {
        s.start[k] = index_of(band.depth(first + k));
        s.end[k] = index_of(band.depth_back(first + k));
    }
}

/// One group's sweep over the events; fills that group's weights and alpha.
void sweep_group(const BandAccess& band, int64_t p, int g, PixelScratch& s)
{
    const uint64_t first = band.offsets[p];
    const uint32_t n = band.samples(p);
    const size_t m = s.positions.size();
    const float* alpha = band.alpha[g];

    s.point_depth.assign(m, 0.0);
    s.point_opaque.assign(m, 0);
    s.density_delta.assign(m + 1, 0.0);
    s.opaque_delta.assign(m + 1, 0);
    s.volume_delta.assign(m + 1, 0);
    for (uint32_t k = 0; k < n; ++k) {
        const double a = alpha[first + k];
        if (s.start[k] == s.end[k]) {
            if (is_opaque(a))
                ++s.point_opaque[s.start[k]];
            else
                s.point_depth[s.start[k]] += optical_depth(a);
            continue;
        }
        ++s.volume_delta[s.start[k]];
        --s.volume_delta[s.end[k]];
        if (is_opaque(a)) {
            ++s.opaque_delta[s.start[k]];
            --s.opaque_delta[s.end[k]];
        } else {
            const double density =
                optical_depth(a) / (band.depth_back(first + k) - double(band.depth(first + k)));
            s.density_delta[s.start[k]] += density;
            s.density_delta[s.end[k]] -= density;
        }
    }

    // T entering each point group and each interval; prefix sums of T * D * escape_ratio.
    s.point_t.resize(m);
    s.interval_t.resize(m);
    s.opaque_active.resize(m);
    s.prefix.resize(m + 1);
    s.prefix[0] = 0.0;
    // Filtered z mode: each tidy sample's midpoint times its alpha, composited.
    const bool filtered_depth = band.coverage_alpha && band.z_out && g == band.coverage_group;
    double midpoint_sum = 0.0;
    double t = 1.0, density = 0.0;
    int32_t opaque = 0, volumes = 0;
    for (size_t j = 0; j < m; ++j) {
        s.point_t[j] = t;
        if (filtered_depth)
            midpoint_sum +=
                t * s.positions[j] * (s.point_opaque[j] > 0 ? 1.0 : -std::expm1(-s.point_depth[j]));
        if (s.point_opaque[j] > 0)
            t = 0.0;
        else
            t *= std::exp(-s.point_depth[j]);
        density += s.density_delta[j];
        opaque += s.opaque_delta[j];
        volumes += s.volume_delta[j];
        if (volumes == 0 || density < 0.0)
            density = 0.0; // cancellation must not leave a phantom medium behind
        s.interval_t[j] = t;
        s.opaque_active[j] = opaque;
        double g_term = 0.0;
        if (j + 1 < m && volumes > 0) {
            const double length = s.positions[j + 1] - s.positions[j];
            const double middle = 0.5 * (s.positions[j] + s.positions[j + 1]);
            if (opaque > 0) {
                midpoint_sum += t * middle;
                t = 0.0;
            } else {
                const double x = density * length;
                g_term = t * length * escape_ratio(x);
                midpoint_sum += t * middle * -std::expm1(-x);
                t *= std::exp(-x);
            }
        }
        s.prefix[j + 1] = s.prefix[j] + g_term;
    }
    s.group_alpha[g] = 1.0 - t;
    if (filtered_depth)
        s.filtered_depth = midpoint_sum;

    double* w = s.weights.data() + size_t(g) * n;
    for (uint32_t k = 0; k < n; ++k) {
        const double a = alpha[first + k];
        const uint32_t j = s.start[k];
        if (j == s.end[k]) {
            if (s.point_opaque[j] > 0) {
                w[k] = is_opaque(a) ? s.point_t[j] / s.point_opaque[j] : 0.0;
            } else {
                const double depth_sum = s.point_depth[j];
                w[k] = s.point_t[j] * merge_weight(-std::expm1(-depth_sum), depth_sum) *
                       emission_weight(a);
            }
        } else if (is_opaque(a)) {
            w[k] = s.interval_t[j] / s.opaque_active[j];
        } else {
            const double length = band.depth_back(first + k) - double(band.depth(first + k));
            w[k] = emission_weight(a) / length * (s.prefix[s.end[k]] - s.prefix[j]);
        }
    }
}

} // namespace

void general_weights(const BandAccess& band, int64_t p, PixelScratch& s)
{
    const uint32_t n = band.samples(p);
    s.weights.resize(size_t(band.groups()) * n);
    s.group_alpha.resize(size_t(band.groups()));
    build_events(band, p, s);
    for (int g = 0; g < band.groups(); ++g)
        sweep_group(band, p, g, s);
}

bool is_visible(const BandAccess& band, uint64_t i)
{
    for (const float* alpha : band.alpha)
        if (alpha[i] > 0.0f)
            return true;
    return false;
}

void write_group_alpha(const BandAccess& band, int g, int64_t p, double alpha)
{
    if (band.alpha_out[size_t(g)])
        band.alpha_out[size_t(g)][band.dst_index(p)] = float(alpha);
    if (band.coverage_alpha && g == band.coverage_group)
        band.coverage_alpha[p] = float(alpha);
}

int64_t front_sample(const BandAccess& band, int64_t p, bool sorted)
{
    const uint64_t first = band.offsets[p];
    const uint32_t n = band.samples(p);
    int64_t best = -1;
    for (uint32_t k = 0; k < n; ++k) {
        const uint64_t i = first + k;
        if (!is_visible(band, i))
            continue;
        if (sorted)
            return k;
        if (best < 0)
            best = k;
        const uint64_t b = first + uint64_t(best);
        if (band.depth(i) < band.depth(b) ||
            (band.depth(i) == band.depth(b) && band.depth_back(i) < band.depth_back(b)))
            best = k;
    }
    return best;
}

namespace {

/// Visible sample values of one selected output, folded by its policy (front excluded).
template <class T, class Read>
T fold_visible(const BandAccess& band, int64_t p, bool max, Read read)
{
    return detail::fold_visible<T>(
        band.offsets[p], band.offsets[p + 1], max, [&](uint64_t i) { return is_visible(band, i); },
        read);
}

/// The depth where the coverage alpha first reaches 1: the least Z of the samples whose
/// coverage alpha is exactly opaque (an opaque volume is opaque from its front).
float opaque_depth(const BandAccess& band, int64_t p)
{
    const float* alpha = band.alpha[size_t(band.coverage_group)];
    float best = band.empty_depth;
    bool seen = false;
    for (uint64_t i = band.offsets[p]; i < band.offsets[p + 1]; ++i) {
        if (!is_opaque(alpha[i]))
            continue;
        if (!seen || band.depth(i) < best)
            best = band.depth(i);
        seen = true;
    }
    return best;
}

void write_selected(const BandAccess& band, int64_t p, uint64_t front)
{
    const int64_t d = band.dst_index(p);
    for (const SelectedAccess& s : band.selected) {
        const bool max = s.policy == ChannelPolicy::Max;
        const bool front_only = s.policy == ChannelPolicy::Front;
        if (s.out_u) {
            const auto read = [&](uint64_t i) { return s.in_u[i]; };
            s.out_u[d] = front_only ? read(front) : fold_visible<uint32_t>(band, p, max, read);
            continue;
        }
        const auto read = [&](uint64_t i) { return s.back ? band.depth_back(i) : s.in_f[i]; };
        const float v = front_only ? read(front) : fold_visible<float>(band, p, max, read);
        s.out_f[d] = s.depth ? band.depth_out(v) : v;
    }
}

} // namespace

void write_front_values(const BandAccess& band, int64_t p, int64_t front)
{
    const int64_t d = band.dst_index(p);
    const uint64_t i = band.offsets[p] + uint64_t(front);
    if (band.z_out && band.z_mode != ZMode::Filtered) {
        float z = band.depth(i);
        if (band.z_mode == ZMode::Opaque)
            z = opaque_depth(band, p);
        else if (band.z_mode == ZMode::Range)
            z = fold_visible<float>(band, p, false, [&](uint64_t k) { return band.depth(k); });
        band.z_out[d] = band.depth_out(z);
    }
    if (band.zback_out)
        band.zback_out[d] = band.depth_out(
            fold_visible<float>(band, p, true, [&](uint64_t k) { return band.depth_back(k); }));
    write_selected(band, p, i);
}

void write_empty_pixel(const BandAccess& band, int64_t p)
{
    const int64_t d = band.dst_index(p);
    for (float* out : band.alpha_out)
        if (out)
            out[d] = 0.0f;
    for (float* out : band.colour_out)
        out[d] = 0.0f;
    if (band.coverage_alpha)
        band.coverage_alpha[p] = 0.0f;
    const float fill = band.depth_out(band.empty_depth);
    if (band.z_out)
        band.z_out[d] = fill;
    if (band.zback_out)
        band.zback_out[d] = fill;
    for (const SelectedAccess& s : band.selected) {
        if (s.out_u)
            s.out_u[d] = 0u;
        else
            s.out_f[d] = s.depth ? fill : 0.0f;
    }
}

void finish_filtered_depth(const BandAccess& band, int64_t p)
{
    const int64_t d = band.dst_index(p);
    const float alpha = band.coverage_alpha[p];
    band.z_out[d] = band.depth_out(alpha > 0.0f ? band.z_out[d] / alpha : band.empty_depth);
}

double weighted_colour(const BandAccess& band, int64_t p, size_t c, const PixelScratch& scratch)
{
    const uint32_t n = band.samples(p);
    const double* w = scratch.weights.data() + size_t(band.colour_group[c]) * n;
    const float* colour = band.colour[c] + band.offsets[p];
    double sum = 0.0;
    for (uint32_t k = 0; k < n; ++k)
        if (w[k] != 0.0)
            sum += w[k] * double(colour[k]);
    return sum;
}

namespace {

/// Writes the outputs of a pixel whose weights general_weights computed.
void write_general_pixel(const BandAccess& band, int64_t p, const PixelScratch& s, int64_t front)
{
    const int64_t d = band.dst_index(p);
    for (int g = 0; g < band.groups(); ++g)
        write_group_alpha(band, g, p, s.group_alpha[size_t(g)]);
    for (size_t c = 0; c < band.colour.size(); ++c)
        band.colour_out[c][d] = float(weighted_colour(band, p, c, s));
    // Filtered z mode: the sweep's composite of the tidy midpoints replaces the extra colour,
    // which holds the unsplit samples' midpoints.
    if (band.coverage_alpha && band.z_out)
        band.z_out[d] = float(s.filtered_depth);
    write_front_values(band, p, front);
}

} // namespace

void flatten_general_pixel(const BandAccess& band, int64_t p, PixelScratch& s)
{
    const int64_t front = front_sample(band, p, false);
    if (front < 0) {
        write_empty_pixel(band, p); // all alphas 0: an empty pixel (SPEC.md section 4)
        return;
    }
    general_weights(band, p, s);
    write_general_pixel(band, p, s, front);
}

void flatten_pixel(const BandAccess& band, int64_t p, PixelScratch& s)
{
    if (band.samples(p) == 0) {
        write_empty_pixel(band, p);
        return;
    }
    if (is_simple_pixel(band, p))
        flatten_simple_pixel(band, p, s);
    else
        flatten_general_pixel(band, p, s);
}

} // namespace cpu
FPC_NAMESPACE_END
