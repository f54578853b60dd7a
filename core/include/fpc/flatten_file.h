// Flattening a deep EXR file, streamed band by band with bounded memory.
#pragma once

#include <fpc/band_plan.h>
#include <fpc/config.h>
#include <fpc/exec.h>
#include <fpc/exr_header.h>
#include <fpc/flat_image.h>
#include <fpc/flatten.h>
#include <fpc/validate.h>

#include <cstdint>
#include <functional>
#include <string>

FPC_NAMESPACE_BEGIN

struct FlattenFileOptions {
    int part = 0;          ///< part index, used when part_name is empty
    std::string part_name; ///< part name attribute; wins over `part` when set
    FlattenOptions flatten;
    /// Bands hold about this many samples (at least one chunk of rows), so memory stays bounded
    /// by the band size, not by the file size.
    uint64_t band_samples = k_default_band_samples;
    /// Check every sample (validate.h) and treat invalid input by `invalid`.
    bool validate = true;
    InvalidPolicy invalid = InvalidPolicy::Error;
    /// Called after each band with (rows done, rows in all); may be empty.
    std::function<void(int, int)> progress;
};

/// The flattened image and the header of the part it came from (for the writer).
struct FlattenFileResult {
    FlatImage image;
    ExrHeader header;
    Backend backend = Backend::Cpu; ///< the backend that ran
    int bands = 0;
    InvalidReport invalid; ///< what the invalid-input policy repaired, over all bands
};

/// Reads part `options.part` of the deep EXR at `path` band by band, validates, flattens and
/// returns the flat image. Errors name the file and part (and pixel, sample, channel for bad
/// values). Throws Error(NotDeep) for a flat part, Error(MissingChannel) without alpha.
FlattenFileResult flatten_exr_file(const std::string& path, const FlattenFileOptions& options = {},
                                   const Exec& exec = {});

FPC_NAMESPACE_END
