// Band planning: how a deep part is cut into bands of rows for streaming with bounded memory.
#pragma once

#include <fpc/config.h>
#include <fpc/exr_reader.h>

#include <cstdint>
#include <vector>

FPC_NAMESPACE_BEGIN

/// Samples a band holds by default: about 40 MiB for RGBA + Z.
constexpr uint64_t k_default_band_samples = uint64_t(1) << 21;

/// Inclusive rows of one band.
struct RowBand {
    int y0;
    int y1;
};

/// Cuts the reader's part into bands of whole chunks (scanline blocks or tile rows) holding
/// about `budget` samples each; a band holds at least one chunk, so a chunk deeper than the
/// budget makes a band of its own. Reads the sample counts, not the samples.
std::vector<RowBand> plan_bands(DeepExrReader& reader, uint64_t budget = k_default_band_samples);

FPC_NAMESPACE_END
