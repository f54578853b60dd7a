// The tidy form of one pixel without materialising split samples (SPEC.md section 3): a sweep
// over the pixel's sorted boundaries cuts it into pieces, each listing the parts of the source
// samples it holds (sample, fraction of its depth range). Merging a piece's parts per alpha
// group gives its alpha and one coefficient per part, so that every colour channel of the group
// is sum(coefficient * colour). Shared by tidy and holdout.
#pragma once

#include <fpc/config.h>

#include <cstdint>
#include <vector>

FPC_NAMESPACE_BEGIN
namespace cpu {

/// The part of source sample `sample` (an index into the sweep's depth arrays) in a piece:
/// `fraction` of its depth range (1 for a point).
struct SweepPart {
    uint32_t sample;
    double fraction;
};

/// One sample of the tidy pixel: [z, zback) (zback == z for a point), and its parts
/// [first_part, last_part) of PixelSweep::parts, in sorted order of their samples.
struct SweepPiece {
    double z;
    double zback;
    uint32_t first_part;
    uint32_t last_part;
};

/// A pixel's sweep and the scratch memory one thread reuses from pixel to pixel.
struct PixelSweep {
    /// Inputs: each sample's front and back depth (back <= front: a point at front).
    std::vector<double> front;
    std::vector<double> back;
    /// Outputs, in sorted (tidy) order.
    std::vector<SweepPiece> pieces;
    std::vector<SweepPart> parts;
    /// Scratch.
    std::vector<uint32_t> order;
    std::vector<uint32_t> active;
    std::vector<double> positions;
};

/// Cuts the samples of sweep.front/back into tidy pieces: at each distinct depth, first the
/// point samples there (one piece, merged), then the interval to the next depth crossed by the
/// volume samples active over it (one piece, merged). Sample order ties keep input order.
void sweep_pixel(PixelSweep& sweep);

/// Merges the parts [first, last) for one alpha group. `alpha` is indexed by sample; writes one
/// coefficient per part to `coefficient` and returns the merged alpha:
/// - any opaque part: alpha exactly 1, coefficient 1/n_opaque for opaque parts, 0 others;
/// - a lone whole sample: its alpha, coefficient 1 (values pass through unchanged);
/// - else U = sum(fraction * u), alpha = -expm1(-U), coefficient w * fraction * v with
///   w = alpha / U (1 when U = 0): split then merged, by SPEC.md section 3.
double merge_parts(const SweepPart* first, const SweepPart* last, const double* alpha,
                   double* coefficient);

} // namespace cpu
FPC_NAMESPACE_END
