// Sample statistics of deep images (what `fpctool --stats` prints).
#pragma once

#include <fpc/config.h>
#include <fpc/deep_image.h>

#include <cstdint>
#include <iosfwd>
#include <vector>

FPC_NAMESPACE_BEGIN

/// Statistics over one or more bands of an image. Accumulate bands with add(), in any order.
struct DeepStats {
    int64_t pixels = 0;
    int64_t empty_pixels = 0;
    uint64_t total_samples = 0;
    uint32_t max_samples = 0;
    int max_x = 0, max_y = 0; ///< a pixel holding max_samples (the first in row order)
    /// histogram[0] counts empty pixels; histogram[k] for k >= 1 counts pixels with
    /// [2^(k-1), 2^k) samples (1, 2-3, 4-7, ...).
    std::vector<int64_t> histogram;
    int64_t unsorted_pixels = 0;    ///< pixels whose samples are not in (Z, ZBack) order
    uint64_t volume_samples = 0;    ///< samples with ZBack > Z
    int64_t overlapping_pixels = 0; ///< pixels where a sample starts inside an earlier volume
    int64_t coincident_pixels = 0;  ///< pixels holding two samples with equal Z and ZBack
    bool has_z = false;

    void add(const DeepImage& band);
    double mean_samples() const { return pixels ? double(total_samples) / double(pixels) : 0.0; }
};

/// Writes the statistics as aligned "name: value" lines plus the histogram.
std::ostream& operator<<(std::ostream& os, const DeepStats& stats);

FPC_NAMESPACE_END
