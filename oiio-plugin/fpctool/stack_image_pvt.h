// An image on fpctool's stack: a deep EXR part not read yet, a deep image in memory, or a flat
// image. An input stays a file reference until a command needs its samples, so that --flatten
// straight after an input streams the file band by band (bounded memory) and --info, --stats,
// --heatmap read only what they print.
#pragma once

#include "colour_pvt.h"

#include <fpc/colour_matrix.h>
#include <fpc/config.h>
#include <fpc/deep_image.h>
#include <fpc/error.h>
#include <fpc/exr_header.h>
#include <fpc/exr_reader.h>
#include <fpc/flat_image.h>
#include <fpc/flatten.h>
#include <fpc/validate.h>

#include <optional>
#include <string>
#include <vector>

FPC_NAMESPACE_BEGIN
namespace oiio {

class StackImage {
public:
    enum class Kind { DeepFile, Deep, Flat };

    /// An input: part 0 of `path` until select_part(); invalid samples are treated by `invalid`
    /// when they are read (validate.h).
    explicit StackImage(std::string path, InvalidPolicy invalid = InvalidPolicy::Error);
    /// A deep image made by a command (a merge): `label` names it in messages, `header` is
    /// carried to EXR outputs.
    static StackImage derived(std::string label, ExrHeader header, DeepImage image);

    Kind kind() const { return m_kind; }
    bool is_deep() const { return m_kind != Kind::Flat; }
    /// The input file this image came from (empty for a derived image).
    const std::string& path() const { return m_path; }
    /// "\"in.exr\"" or "\"in.exr\" part 1 (\"right\")", for messages.
    std::string label() const;
    /// Where the samples came from, as the reader and the invalid-input policy name it in their
    /// errors ("\"in.exr\" part 0", "\"in.exr\" part 1 (\"right\")") once the part has been
    /// opened; label() before that and for a derived image.
    std::string source() const;
    /// `error` with source() before its message, unless the message names the image already or
    /// is about the CUDA device.
    Error named(const Error& error) const;

    /// Chooses the part of an input that has not been read yet (an index or a name).
    void select_part(const std::string& index_or_name);
    bool part_given() const { return m_part_given; }
    int part() const { return m_part; }
    const std::string& part_name() const { return m_part_name; }

    /// A reader of the chosen part of the input file.
    DeepExrReader open_reader(int threads) const;
    const ExrPartInfo& part_info() const;

    /// The deep samples, read from the file (and validated) on first use, with the colour
    /// conversions given so far applied to them (colour_pvt.h).
    DeepImage& deep(int threads);
    /// The deep samples without the colour conversions still waiting for --flatten: for
    /// commands that colour commutes with (--flatten, --crop, sample counts).
    DeepImage& deep_samples(int threads);
    /// The deep image's channels, from the file's header while it has not been read.
    std::vector<Channel> deep_channels() const;
    const FlatImage& flat() const { return m_flat; }
    FlatImage& flat() { return m_flat; }
    /// The attributes of the input part, carried to EXR outputs; read on first use.
    const ExrHeader& header();

    /// Applies the waiting conversions that are matrices, up to the first that is not, to the
    /// deep samples now: a flatten whose channel policies pick values (front, min, max) does
    /// not commute with them as the composite does.
    void apply_matrices_to_samples(int threads);
    /// Takes the waiting conversions that are matrices, up to the first that is not, as one
    /// matrix on R, G, B for a flatten under `options` to run in its finish
    /// (FlattenOptions::colour_matrix): when there is one and the flatten accepts it
    /// (colour_matrix_applies: R, G, B composite with one alpha). Otherwise none, and they stay
    /// waiting.
    std::optional<ColourMatrix> take_waiting_matrix(FlattenOptions options);
    /// Replaces the samples (colour conversions still waiting stay waiting).
    void set_deep(DeepImage image);
    /// Makes the image flat; the colour conversions that were waiting run on it now.
    void set_flat(FlatImage image);
    /// set_flat for the result of resampling this image (--resize, --flatten:res=/:filter=):
    /// the header's pixelAspectRatio becomes the one that keeps the picture's shape from the
    /// image's display window to the result's (resampled_pixel_aspect).
    void set_resampled(FlatImage image);
    /// The display window of the image as it is now (the file's while it has not been read).
    Box2i display_window() const;
    /// Sets the header an input's part had, when a command read it another way.
    void set_header(ExrHeader header);

    /// The colour space the pixels are in: --iscolorspace, a conversion, or empty (unknown).
    const std::string& colorspace() const { return m_colorspace; }
    /// Whether a conversion changed the pixels' colour space (outputs then record it).
    bool colour_converted() const { return m_colour_converted; }
    void set_colorspace(std::string name) { m_colorspace = std::move(name); }
    /// Converts the colour: a flat image now, a deep one when it can be done exactly
    /// (colour_pvt.h). The colour space becomes step.to.
    void convert_colour(const ColourStep& step);

private:
    Kind m_kind = Kind::DeepFile;
    std::string m_path;
    std::string m_label; ///< a derived image's name
    /// The file's part as its reader first described it (read once: header, channels, windows,
    /// and the name errors give it).
    mutable std::optional<ExrPartInfo> m_info;
    InvalidPolicy m_invalid = InvalidPolicy::Error;
    int m_part = 0;
    std::string m_part_name;
    bool m_part_given = false;
    bool m_have_header = false;
    ExrHeader m_header;
    DeepImage m_deep;
    FlatImage m_flat;
    std::string m_colorspace;
    bool m_colour_converted = false;
    std::vector<ColourStep> m_waiting_colour; ///< conversions of a deep image, in order
};

} // namespace oiio
FPC_NAMESPACE_END
