// fpctool's commands on stack images. Each one acts on the image it is given; the runner
// (program_runner.cpp) picks the images off the stack.
#pragma once

#include "command_line_pvt.h"
#include "output_types_pvt.h"
#include "stack_image_pvt.h"

#include <fpc/config.h>

#include <functional>
#include <iosfwd>
#include <string>
#include <vector>

FPC_NAMESPACE_BEGIN
namespace oiio {

/// --info: prints the header of every part of the file at `path`; `verbose` adds every
/// attribute.
void print_info(const std::string& path, bool verbose, std::ostream& out);

/// --stats: prints DeepStats of the image's part when one was chosen, else of every deep part
/// of its file. Reads band by band, so memory stays bounded. Values are not validated.
void print_stats(const StackImage& image, int threads, std::ostream& out);

/// Told (rows done, rows in all) as a long command goes; may be empty.
using RowProgress = std::function<void(int, int)>;

/// --flatten: makes `image` flat. Modifiers: policy=GLOB=POLICY,... and zmode=front|opaque|
/// filtered|range (channel_policy.h); filter=NAME|FILE, width=W, res=WxH|S% filter the composite
/// to a resolution (resample.h: flatten_filtered). An input not read yet and not filtered is
/// streamed band by band, reporting rows to `progress`. With settings.verbose, logs timings,
/// bands, backend, schedule.
void flatten_image(StackImage& image, const Command& command, const Settings& settings,
                   const RowProgress& progress, std::ostream& log);
/// Checks --flatten's modifiers (UsageError), for the command-line check.
void check_flatten_modifiers(const Command& command, const Settings& settings);

/// --resize GEOM[:filter=NAME:width=W]: resamples a flat image to GEOM ("640x480", "50%") as
/// oiiotool --resize does (resample.h), with the pixel aspect that keeps the picture's shape
/// (StackImage::set_resampled; oiiotool keeps the input's).
void resize_image(StackImage& image, const Command& command, int threads);
/// Checks --resize's geometry and modifiers (UsageError).
void check_resize(const Command& command);

/// --ch: keeps, reorders and renames channels (oiiotool's CHANLIST: names, indices, new=old).
/// Roles and associated alphas follow the new names (make_channel_table).
void select_channels(StackImage& image, const std::string& list, int threads);
/// Checks a CHANLIST's syntax (UsageError), for the command-line check.
void check_channel_list(const std::string& list);

/// --crop: sets the data window, cropping or padding with empty pixels (deep: no samples;
/// flat: colour and alpha 0, Z +inf, ids 0). GEOM is oiiotool's WxH+X+Y, WxH (origin kept) or
/// xmin,ymin,xmax,ymax (inclusive).
void crop_image(StackImage& image, const std::string& geometry, int threads);
/// Checks GEOM's syntax (UsageError), for the command-line check.
void check_geometry(const std::string& geometry);

/// --heatmap FILE[:max=N]: a picture of the samples per pixel (OiioOutputModule::write_heatmap).
void write_heatmap(StackImage& image, const Command& command, int threads);
/// --histogram FILE: a bar chart of the samples-per-pixel histogram on a log axis.
void write_histogram(StackImage& image, const Command& command, int threads);

/// --iscolorspace, --tocolorspace, --colorconvert, --ociodisplay, --ociolook (colour_pvt.h
/// says when a deep image's colour is converted). A --tocolorspace, --ociodisplay or
/// --ociolook without :from= starts
/// from the image's colour space: the last one set, else the file's oiio:ColorSpace, else the
/// space its chromaticities name, else the config's scene_linear.
void run_colour_command(StackImage& image, const Command& command, const Settings& settings);
/// Checks a colour command's names against the config and its modifiers (UsageError).
void check_colour_command(const Command& command, const Settings& settings);

/// --deepmerge[:n=N]: how many images it merges (2 by default); UsageError below 2.
int merge_count(const Command& command);
/// Merges deep images (deep_merge.h), the first one lowest on the stack; the result carries
/// the first one's header. Merge, holdout and tidy run on settings.backend as the core does
/// (auto: the CPU); --backend cuda without a usable device is Error(NoDevice).
StackImage merge_images(std::vector<StackImage>& inputs, const Settings& settings);
/// --deepholdout: `image` held out by `holdout` (holdout.h); the result keeps image's header.
StackImage hold_out(StackImage& image, StackImage& holdout, const Settings& settings);
/// --tidy[:transparent=1:occluded=1:threshold=T] (tidy.h).
void tidy_image(StackImage& image, const Command& command, const Settings& settings);
/// Checks --tidy's modifiers (UsageError).
void check_tidy(const Command& command);

/// -o: writes the image: a flat one to any format (flat_output_pvt.h), a deep one to a deep
/// EXR. Logs what it wrote with settings.verbose.
void write_image(StackImage& image, const std::string& path, const OutputTypes& types,
                 const Settings& settings, std::ostream& log);

} // namespace oiio
FPC_NAMESPACE_END
