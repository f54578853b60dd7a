// Deep and flat EXR writing (OpenEXR). Files are written atomically: to a temporary name in
// the destination's folder, then renamed; on failure the temporary is removed and any existing
// file at the path is left untouched.
#pragma once

#include <fpc/config.h>
#include <fpc/deep_image.h>
#include <fpc/exr_header.h>
#include <fpc/flat_image.h>

#include <string>
#include <vector>

FPC_NAMESPACE_BEGIN

/// Compression methods. Deep parts accept None, Rle and Zips only.
enum class Compression { None, Rle, Zips, Zip, Piz, Pxr24, B44, B44a, Dwaa, Dwab };
const char* to_string(Compression c) noexcept;
/// Parses OpenEXR's names ("zips", "zip", "piz", ...); throws Error(InvalidArgument).
Compression parse_compression(const std::string& name);

struct DeepWriteOptions {
    Compression compression = Compression::Zips;
    bool tiled = false; ///< write a deep tiled part instead of deep scanlines
    int tile_width = 64;
    int tile_height = 64;
};

/// One part of a multipart deep file.
struct DeepPart {
    const DeepImage* image = nullptr;
    std::string name;                      ///< part name (required for multipart files)
    const ExrHeader* attributes = nullptr; ///< extra attributes to carry, or nullptr
};

/// Writes `image` as a deep EXR. Sets deepImageState from image.state() when it is not Messy.
/// Channels are written with their Channel::type (half channels are rounded to half), in
/// OpenEXR's order (sorted by name), which is the order a reader gives them back in.
/// `attributes` are carried as write_flat_exr carries them.
void write_deep_exr(const std::string& path, const DeepImage& image,
                    const DeepWriteOptions& options = {}, const ExrHeader* attributes = nullptr);
/// Writes several deep parts into one multipart file.
void write_deep_exr(const std::string& path, const std::vector<DeepPart>& parts,
                    const DeepWriteOptions& options = {});

struct FlatWriteOptions {
    Compression compression = Compression::Zip;
    /// Channel type override: Float forces float, Half forces half, Uint leaves each channel's
    /// Channel::type (UINT channels always stay UINT).
    PixelType force_type = PixelType::Uint;
};

/// Writes a flat scanline EXR. `attributes` (usually the deep input's header) is carried over:
/// windows come from `image`, channels from `image`, compression from `options`, and every other
/// attribute (chromaticities, pixelAspectRatio, screenWindow*, owner, comments, view, ...) is
/// kept, except deep-only ones (deepImageState, version, idManifest stays).
void write_flat_exr(const std::string& path, const FlatImage& image,
                    const ExrHeader* attributes = nullptr, const FlatWriteOptions& options = {});

/// Reads a flat EXR part (tests and tools use it to read references). Half channels become float.
FlatImage read_flat_exr(const std::string& path, int part = 0);

FPC_NAMESPACE_END
