#include "cpu/sample_sweep_pvt.h"

#include <fpc/detail/sample_math.h>

#include <algorithm>
#include <numeric>

FPC_NAMESPACE_BEGIN
namespace cpu {

namespace {

bool is_volume(const PixelSweep& s, uint32_t k)
{
    return s.back[k] > s.front[k];
}

} // namespace

void sweep_pixel(PixelSweep& s)
{
    const uint32_t n = uint32_t(s.front.size());
    s.pieces.clear();
    s.parts.clear();
    s.order.resize(n);
    std::iota(s.order.begin(), s.order.end(), 0u);
    const auto back_of = [&](uint32_t k) { return is_volume(s, k) ? s.back[k] : s.front[k]; };
    std::stable_sort(s.order.begin(), s.order.end(), [&](uint32_t a, uint32_t b) {
        if (s.front[a] != s.front[b])
            return s.front[a] < s.front[b];
        return back_of(a) < back_of(b);
    });
    s.positions.clear();
    for (uint32_t k = 0; k < n; ++k) {
        s.positions.push_back(s.front[k]);
        if (is_volume(s, k))
            s.positions.push_back(s.back[k]);
    }
    std::sort(s.positions.begin(), s.positions.end());
    s.positions.erase(std::unique(s.positions.begin(), s.positions.end()), s.positions.end());

    s.active.clear();
    size_t next = 0; // cursor into order: samples are met in sorted order of their front
    for (size_t j = 0; j < s.positions.size(); ++j) {
        const double here = s.positions[j];
        // Point samples at this depth: they sort before the volumes starting here.
        const uint32_t points_first = uint32_t(s.parts.size());
        while (next < n && s.front[s.order[next]] == here && !is_volume(s, s.order[next]))
            s.parts.push_back({s.order[next++], 1.0});
        if (s.parts.size() > points_first)
            s.pieces.push_back({here, here, points_first, uint32_t(s.parts.size())});
        // Volumes ending here leave; those starting here join (after the older ones: the
        // active list stays in sorted order).
        s.active.erase(std::remove_if(s.active.begin(), s.active.end(),
                                      [&](uint32_t k) { return s.back[k] <= here; }),
                       s.active.end());
        while (next < n && s.front[s.order[next]] == here)
            s.active.push_back(s.order[next++]);
        if (s.active.empty() || j + 1 == s.positions.size())
            continue;
        const double there = s.positions[j + 1];
        const uint32_t first = uint32_t(s.parts.size());
        for (uint32_t k : s.active) {
            const double length = s.back[k] - s.front[k];
            const bool whole = s.front[k] == here && s.back[k] == there;
            s.parts.push_back({k, whole ? 1.0 : (there - here) / length});
        }
        s.pieces.push_back({here, there, first, uint32_t(s.parts.size())});
    }
}

double merge_parts(const SweepPart* first, const SweepPart* last, const double* alpha,
                   double* coefficient)
{
    const size_t n = size_t(last - first);
    size_t opaque = 0;
    for (const SweepPart* p = first; p != last; ++p)
        opaque += detail::is_opaque(alpha[p->sample]) ? 1 : 0;
    if (opaque > 0) {
        for (size_t k = 0; k < n; ++k)
            coefficient[k] = detail::is_opaque(alpha[first[k].sample]) ? 1.0 / double(opaque) : 0.0;
        return 1.0;
    }
    if (n == 1 && first->fraction == 1.0) {
        coefficient[0] = 1.0;
        return alpha[first->sample];
    }
    double depth = 0.0;
    for (const SweepPart* p = first; p != last; ++p)
        depth += p->fraction * detail::optical_depth(alpha[p->sample]);
    const double merged = detail::alpha_of_depth(depth);
    const double w = detail::merge_weight(merged, depth);
    for (size_t k = 0; k < n; ++k)
        coefficient[k] = w * first[k].fraction * detail::emission_weight(alpha[first[k].sample]);
    return merged;
}

} // namespace cpu
FPC_NAMESPACE_END
