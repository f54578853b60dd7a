// Per-pixel flatten math on the CPU: weights from depth and alpha, then one weighted sum per
// colour channel (docs/ARCHITECTURE.md, "Flatten"). Shared by both CPU schedules.
#pragma once

#include "cpu/band_access_pvt.h"

#include <cstdint>
#include <vector>

FPC_NAMESPACE_BEGIN
namespace cpu {

/// Scratch memory one thread reuses from pixel to pixel.
struct PixelScratch {
    std::vector<double> weights;     ///< groups * n, in stored sample order
    std::vector<double> sums;        ///< per colour channel (simple_sums)
    std::vector<double> group_alpha; ///< per group
    double filtered_depth = 0.0;     ///< filtered z mode: composited tidy midpoints
    std::vector<double> positions;
    std::vector<uint32_t> start, end;
    std::vector<double> point_depth, density_delta, point_t, interval_t, prefix;
    std::vector<int32_t> point_opaque, opaque_delta, opaque_active, volume_delta;
};

/// True when the pixel's samples are sorted, all point samples, at strictly increasing depth:
/// then transmittance alone gives the weights.
bool is_simple_pixel(const BandAccess& band, int64_t p);

/// Composites a simple pixel in one pass per alpha group: colour += T_k * c_k, T_k the
/// exclusive product of (1 - a), stopping once T reaches 0; leaves the colour sums in
/// scratch.sums and each group's alpha in scratch.group_alpha.
void simple_sums(const BandAccess& band, int64_t p, PixelScratch& scratch);

/// simple_sums, then every output of the pixel written.
void flatten_simple_pixel(const BandAccess& band, int64_t p, PixelScratch& scratch);

/// Weights of any pixel by the continuous formulation (events at distinct depths).
void general_weights(const BandAccess& band, int64_t p, PixelScratch& scratch);

/// Stored index (within the pixel) of the first sample in sorted order with non-zero alpha in
/// any group, or -1. `sorted` says the samples are known to be in order.
int64_t front_sample(const BandAccess& band, int64_t p, bool sorted);

/// Colour channel c of pixel p composited with the weights general_weights left in `scratch`:
/// the sum over the pixel's samples of weight * colour (samples of weight 0 are skipped, so a
/// colour they carry, even Inf or NaN, does not reach the sum).
double weighted_colour(const BandAccess& band, int64_t p, size_t c, const PixelScratch& scratch);

/// Flattens any non-empty pixel by the continuous formulation (general_weights), writing every
/// output of the pixel.
void flatten_general_pixel(const BandAccess& band, int64_t p, PixelScratch& scratch);

/// Whether sample i has non-zero alpha in any group.
bool is_visible(const BandAccess& band, uint64_t i);

/// Writes group g's flattened alpha of pixel p (to dst when composited; to the coverage alpha
/// in filtered mode).
void write_group_alpha(const BandAccess& band, int g, int64_t p, double alpha);

/// Writes the outputs of a non-empty pixel p that come from its samples rather than from the
/// composite: Z by mode (all but filtered), ZBack in range mode, and the front/min/max outputs
/// (ids included). `front` is the stored index of its front sample (>= 0).
void write_front_values(const BandAccess& band, int64_t p, int64_t front);

/// Writes an empty pixel: colour, alpha and ids 0, depths the fill value.
void write_empty_pixel(const BandAccess& band, int64_t p);

/// Filtered mode, after the composite: Z = composited midpoints / coverage alpha, or the fill.
void finish_filtered_depth(const BandAccess& band, int64_t p);

/// The whole flatten of one pixel (the pixel-parallel schedule's body).
void flatten_pixel(const BandAccess& band, int64_t p, PixelScratch& scratch);

} // namespace cpu
FPC_NAMESPACE_END
