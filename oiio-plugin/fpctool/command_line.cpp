#include "command_line_pvt.h"
#include "frame_sequence_pvt.h"
#include "nearest_name_pvt.h"
#include "output_types_pvt.h"
#include "stack_checks_pvt.h"

#include <fpc/error.h>

#include <OpenColorIO/OpenColorIO.h>
#include <OpenImageIO/oiioversion.h>

#include <algorithm>
#include <sstream>

FPC_NAMESPACE_BEGIN
namespace oiio {

namespace {

/// Where a command's --help line goes.
enum class Section { General, Input, Deep, Flat, Colour, Output };

/// One command: its spelling, arguments, modifiers and --help line.
struct CommandSpec {
    CommandId id;
    std::string_view name;
    std::string_view alias;     ///< a second spelling, or empty
    std::string_view args;      ///< names of its arguments, space separated ("SRC DST")
    std::string_view modifiers; ///< the modifier keys it takes, comma separated
    Section section;
    std::string_view help;
};

constexpr CommandSpec k_commands[] = {
    {CommandId::Help, "--help", "-h", "", "", Section::General, "print this help"},
    {CommandId::Version, "--version", "", "", "", Section::General,
     "print the versions of fpctool and its libraries"},
    {CommandId::Verbose, "-v", "", "", "", Section::General,
     "verbose: timings, bands, backend, schedule, channels written and dropped; with --info, "
     "every attribute"},
    {CommandId::Quiet, "-q", "", "", "", Section::General, "quiet: no progress bar, no -v report"},
    {CommandId::Info, "--info", "", "", "", Section::General,
     "print the header of every part of every input: resolution, data and display windows, "
     "channels with type, role and associated alpha (how each one flattens), compression, part "
     "names and types, tiles, deepImageState"},
    {CommandId::Stats, "--stats", "", "", "", Section::General,
     "print the sample statistics of every input (every deep part, or the part --subimage "
     "picks): samples, mean, max and where, empty pixels, histogram, sorted?, volume samples?, "
     "overlaps?, coincident samples?"},
    {CommandId::Threads, "--threads", "", "N", "", Section::General,
     "CPU threads (default 0: one per core)"},
    {CommandId::Backend, "--backend", "", "cpu|cuda|auto", "", Section::General,
     "where to compute (default auto: --flatten on CUDA when a GPU is usable, else on the CPU; "
     "--tidy and --deepholdout on the CPU, and under cuda on the GPU; --deepmerge on the host; "
     "cuda without a usable GPU is an error)"},
    {CommandId::Schedule, "--schedule", "", "auto|pixel|fragment", "", Section::General,
     "pixel-parallel or fragment-parallel composite (default auto: chosen per band)"},
    {CommandId::Invalid, "--invalid", "", "error|clamp|drop", "", Section::General,
     "invalid samples (NaN, Inf, alpha outside [0, 1], negative depth): error (the default: "
     "stop, naming file, part, pixel, sample and channel), clamp them into range, or drop the "
     "samples (also --invalid=MODE)"},
    {CommandId::Frames, "--frames", "", "RANGE", "", Section::General,
     "frames for the wildcards in file names (1001-1100, 1-10x2, 1,5,9); see Sequences below"},
    {CommandId::ColorConfig, "--colorconfig", "", "FILE", "", Section::Colour,
     "the OpenColorIO config (default: $OCIO, else fpctool's embedded config: ACES2065-1, "
     "ACEScg, ACEScct, Linear Rec.709 (sRGB), sRGB - Texture, the sRGB - Display display with "
     "ACES 1.0 - SDR Video, Un-tone-mapped and Raw views, Raw; the look ACES 1.3 Reference Gamut "
     "Compression)"},
    {CommandId::Input, "-i", "", "FILE", "", Section::Input,
     "read the deep EXR FILE and push it on the stack (a bare file name does the same)"},
    {CommandId::Subimage, "--subimage", "--part", "N|NAME", "", Section::Input,
     "use the part with index N or name NAME of the input on top of the stack (default: part "
     "0; --stats without it covers every deep part)"},
    {CommandId::Flatten, "--flatten", "", "", "policy,zmode,filter,width,res", Section::Deep,
     "composite the deep image into a flat one (sorted, split and merged as the OpenEXR deep "
     "spec says). :zmode=front|opaque|filtered|range (default front: Z of the first visible "
     "sample); :policy=GLOB=POLICY,... per channel (composite, front, min, max, depth; "
     "\"P.*=front,N.*=front\"); :filter=NAME|FILE :width=W :res=WxH|S% composite and filter "
     "to a resolution in one step (OpenImageIO's filter names and widths; a FILE is an "
     "fpc-filter table; the pixel aspect keeps the picture's shape, as for --resize). Images with "
     "OpenDCX subpixel masks (deepabuf.sp1/sp2) composite per "
     "subpixel, then filter (default: a box over each pixel's 64 subpixels, as OpenDCX)"},
    {CommandId::DeepMerge, "--deepmerge", "", "", "n", Section::Deep,
     "merge the top two deep images (:n=N the top N) into one holding every sample of each, "
     "the lowest on the stack first (deep_merge.h: union of windows and channels)"},
    {CommandId::DeepHoldout, "--deepholdout", "--holdout", "", "", Section::Deep,
     "hold out the deep image below the top one by the top one, volumetrically (holdout.h): "
     "the result flattens to what shows through the holdout, which never reaches the output"},
    {CommandId::Tidy, "--tidy", "", "", "transparent,occluded,threshold", Section::Deep,
     "make the deep image on top tidy: sorted, volumes split where they overlap, coincident "
     "samples merged (deepImageState tidy); :transparent=1 drops samples of zero alpha and "
     "colour, :occluded=1 those behind full opacity (:threshold=T: behind alpha T)"},
    {CommandId::Heatmap, "--heatmap", "", "FILE", "max", Section::Deep,
     "write a picture of the samples per pixel of the deep image on top: a colour map on a log "
     "scale with a legend (:max=N fixes the top of the scale)"},
    {CommandId::Histogram, "--histogram", "", "FILE", "", Section::Deep,
     "write a bar chart of how many pixels of the deep image on top hold each number of "
     "samples, on a log axis"},
    {CommandId::Resize, "--resize", "", "GEOM", "filter,width", Section::Flat,
     "resize the flat image on top to GEOM (640x480, 50%) as oiiotool --resize does (default "
     "filter blackman-harris when enlarging, else lanczos3); Z takes the front tap's depth. "
     "The output's pixelAspectRatio keeps the picture's shape: a uniform scale (50%, Wx0, "
     "0xH) keeps the input's, another grid gets the one that keeps the shape (a 2:1 "
     "1024x858 to 2048x858: 1); oiiotool keeps the input's and stretches"},
    {CommandId::Channels, "--ch", "", "CHANLIST", "", Section::Flat,
     "keep, reorder or rename channels of the top image, deep or flat: \"R,G,B,A\", "
     "\"A,Z\", \"red=R\" (names or indices); keep Z on a deep image, or its samples lose their "
     "depth"},
    {CommandId::Crop, "--crop", "", "GEOM", "", Section::Flat,
     "set the data window of the top image, deep or flat (WxH+X+Y or xmin,ymin,xmax,ymax), "
     "cropping or padding with empty pixels"},
    {CommandId::IsColorSpace, "--iscolorspace", "", "COLORSPACE", "", Section::Colour,
     "say which colour space the top image is in (no pixel changes)"},
    {CommandId::ToColorSpace, "--tocolorspace", "", "COLORSPACE", "key,value,unpremult",
     Section::Colour,
     "convert the top image from its colour space (the last one set, else the file's "
     "oiio:ColorSpace, else the one its chromaticities name (Rec.709, AP0, AP1), else "
     "scene_linear) to COLORSPACE"},
    {CommandId::ColorConvert, "--colorconvert", "", "SRC DST", "key,value,unpremult",
     Section::Colour,
     "convert the top image from colour space SRC to DST. Here and on --tocolorspace, --ociolook "
     "and --ociodisplay, :key=K1,K2:value=V1,V2 set OpenColorIO context variables for that "
     "conversion ($K1 in the config's file paths reads V1), as oiiotool's"},
    {CommandId::OcioDisplay, "--ociodisplay", "", "DISPLAY VIEW", "from,looks,key,value,unpremult",
     Section::Colour,
     "apply an OpenColorIO display and view to the top image (:from= its colour space; "
     ":looks= looks applied in that space before the view, in place of its own, OpenColorIO's "
     "syntax \"a,-b\")"},
    {CommandId::OcioLook, "--ociolook", "", "LOOKS", "from,to,inverse,key,value,unpremult",
     Section::Colour,
     "apply OpenColorIO looks (\"a\", \"a,-b\", \"a|b\": the first option that applies) to the "
     "top image, from its colour space (or :from=) to :to= (default the same); :inverse=1 "
     "undoes them"},
    {CommandId::DataType, "-d", "", "TYPE|CHAN=TYPE", "", Section::Output,
     "pixel type of later outputs, of every channel or of one (half, float; uint8, uint16, ... "
     "for other formats). EXR default: float (the composite is computed in double and half "
     "would round it by up to 2.4e-4); UINT ids stay UINT"},
    {CommandId::Output, "-o", "", "FILE", "datatype", Section::Output,
     "write the top image to FILE: a flat image to any format, a deep one to EXR"},
};

const CommandSpec* find_command(std::string_view name)
{
    for (const CommandSpec& c : k_commands) {
        if (name == c.name || (!c.alias.empty() && name == c.alias))
            return &c;
        // oiiotool accepts one dash for long commands ("-flatten") as well as two.
        if (c.name.size() > 2 && c.name.substr(0, 2) == "--" && name == c.name.substr(1))
            return &c;
    }
    return nullptr;
}

std::string suggestion(std::string_view word, const std::vector<std::string_view>& names)
{
    const std::string best =
        nearest_name(word, std::vector<std::string>(names.begin(), names.end()));
    return best.empty() ? "" : " (did you mean \"" + best + "\"?)";
}

std::vector<std::string_view> split(std::string_view text, char separator)
{
    std::vector<std::string_view> parts;
    if (text.empty())
        return parts;
    size_t start = 0;
    for (size_t i = 0; i <= text.size(); ++i)
        if (i == text.size() || text[i] == separator) {
            parts.push_back(text.substr(start, i - start));
            start = i + 1;
        }
    return parts;
}

UsageError unknown_command(std::string_view word)
{
    std::vector<std::string_view> names;
    for (const CommandSpec& c : k_commands) {
        names.push_back(c.name);
        if (!c.alias.empty())
            names.push_back(c.alias);
    }
    return UsageError("unknown command \"" + std::string(word) + "\"" + suggestion(word, names) +
                      "; see fpctool --help");
}

/// "--flatten:zmode=front:filter=box" -> the modifiers, checked against the command's keys.
std::map<std::string, std::string> parse_modifiers(const CommandSpec& spec,
                                                   std::string_view written, std::string_view text)
{
    std::map<std::string, std::string> modifiers;
    const std::vector<std::string_view> keys = split(spec.modifiers, ',');
    for (std::string_view item : split(text, ':')) {
        const size_t eq = item.find('=');
        const std::string_view key = item.substr(0, eq);
        if (eq == std::string_view::npos || key.empty())
            throw UsageError(std::string(written) + ": modifier \"" + std::string(item) +
                             "\" is not key=value");
        if (std::find(keys.begin(), keys.end(), key) == keys.end())
            throw UsageError(std::string(spec.name) + ": unknown modifier \"" + std::string(key) +
                             "\"" + suggestion(key, keys) +
                             (keys.empty() ? "; " + std::string(spec.name) + " takes none"
                                           : "; it takes " + std::string(spec.modifiers)));
        modifiers[std::string(key)] = std::string(item.substr(eq + 1));
    }
    return modifiers;
}

size_t argument_count(const CommandSpec& spec)
{
    return split(spec.args, ' ').size();
}

void apply_flag(Settings& settings, const Command& command)
{
    const auto to_usage = [](auto parse) {
        try {
            return parse();
        } catch (const Error& e) {
            throw UsageError(e.what());
        }
    };
    switch (command.id) {
    case CommandId::Help: settings.help = true; break;
    case CommandId::Version: settings.version = true; break;
    case CommandId::Verbose: settings.verbose = true; break;
    case CommandId::Quiet: settings.quiet = true; break;
    case CommandId::Info: settings.info = true; break;
    case CommandId::Stats: settings.stats = true; break;
    case CommandId::Threads:
        settings.threads = parse_count("--threads", command.args[0], 4096);
        break;
    case CommandId::Backend:
        settings.backend = to_usage([&] { return parse_backend(command.args[0]); });
        break;
    case CommandId::Schedule:
        settings.schedule = to_usage([&] { return parse_schedule(command.args[0]); });
        break;
    case CommandId::Frames:
        parse_frame_range(command.args[0]); // checked now, expanded by the sequence runner
        settings.frames = command.args[0];
        break;
    case CommandId::ColorConfig: settings.colorconfig = command.args[0]; break;
    case CommandId::Invalid:
        settings.invalid = to_usage([&] { return parse_invalid_policy(command.args[0]); });
        break;
    default: break;
    }
}

bool is_flag(CommandId id)
{
    return id < CommandId::Input;
}

/// Column of the command descriptions in --help.
constexpr size_t k_help_column = 34;

/// `text` broken into lines of at most `width` columns, continuation lines indented to `indent`.
std::string wrap(std::string_view text, size_t indent, size_t width)
{
    std::istringstream words{std::string(text)};
    std::string out;
    std::string word;
    size_t column = indent;
    while (words >> word) {
        if (column > indent && column + 1 + word.size() > width) {
            out += "\n" + std::string(indent, ' ');
            column = indent;
        } else if (column > indent) {
            out += ' ';
            ++column;
        }
        out += word;
        column += word.size();
    }
    return out;
}

void print_section(std::ostream& os, Section section, const char* title)
{
    os << title << ":\n";
    for (const CommandSpec& c : k_commands) {
        if (c.section != section)
            continue;
        std::string names(c.name);
        if (!c.alias.empty())
            names += ", " + std::string(c.alias);
        if (!c.modifiers.empty())
            names += "[:" + std::string(c.modifiers) + "=]";
        if (!c.args.empty())
            names += " " + std::string(c.args);
        os << "  " << names;
        if (names.size() + 3 > k_help_column)
            os << "\n" << std::string(k_help_column, ' ');
        else
            os << std::string(k_help_column - 2 - names.size(), ' ');
        os << wrap(c.help, k_help_column, 100) << "\n";
    }
    os << "\n";
}

} // namespace

std::string Command::modifier(const std::string& key, const std::string& fallback) const
{
    const auto it = modifiers.find(key);
    return it == modifiers.end() ? fallback : it->second;
}

bool Command::flag(const std::string& key) const
{
    const std::string value = modifier(key, "0");
    if (value != "0" && value != "1")
        throw UsageError(name + ":" + key + "=" + value + ": expected 0 or 1");
    return value == "1";
}

int parse_count(std::string_view what, const std::string& value, int max)
{
    const bool digits =
        !value.empty() && value.size() <= 9 &&
        std::all_of(value.begin(), value.end(), [](char c) { return c >= '0' && c <= '9'; });
    if (!digits || std::stoi(value) > max)
        throw UsageError(std::string(what) + " needs a whole number from 0 to " +
                         std::to_string(max) + ", not \"" + value + "\"");
    return std::stoi(value);
}

Program parse_command_line(const std::vector<std::string>& args)
{
    Program program;
    for (size_t i = 0; i < args.size(); ++i) {
        const std::string& arg = args[i];
        if (arg.size() < 2 || arg[0] != '-') {
            program.commands.push_back({CommandId::Input, "-i", {arg}, {}});
            continue;
        }
        const size_t colon = arg.find(':');
        std::string_view written = std::string_view(arg).substr(0, colon);
        // "--invalid=clamp" is "--invalid clamp" (for commands of one value).
        std::string inline_value;
        if (const size_t eq = written.find('='); eq != std::string_view::npos) {
            inline_value = std::string(written.substr(eq + 1));
            written = written.substr(0, eq);
        }
        const CommandSpec* spec = find_command(written);
        if (!spec)
            throw unknown_command(written);
        Command command{spec->id, std::string(spec->name), {}, {}};
        if (colon != std::string::npos)
            command.modifiers = parse_modifiers(*spec, written, arg.substr(colon + 1));
        size_t count = argument_count(*spec);
        if (arg.find('=') < colon) {
            if (count != 1)
                throw UsageError("\"" + arg + "\": only commands of one value take --name=value");
            command.args.push_back(inline_value);
            count = 0;
        }
        if (i + count >= args.size() && count > 0)
            throw UsageError(std::string(written) + " needs " +
                             (count == 1 ? "a value" : std::to_string(count) + " values") + ": " +
                             std::string(written) + " " + std::string(spec->args));
        for (size_t k = 0; k < count; ++k)
            command.args.push_back(args[++i]);
        if (is_flag(command.id))
            apply_flag(program.settings, command);
        else
            program.commands.push_back(std::move(command));
    }
    if (program.settings.quiet)
        program.settings.verbose = false; // oiiotool: -q turns verbose off
    if (program.settings.help || program.settings.version)
        return program;
    check_program(program);
    return program;
}

std::string help_text()
{
    std::ostringstream os;
    os << "fpctool " FPC_VERSION_STRING
          " -- flatten, merge and inspect OpenEXR deep images, with oiiotool's commands\n\n"
          "Usage: fpctool [FILE|COMMAND]...\n"
          "  Read left to right, as oiiotool does: a file name (or -i FILE) pushes the image on\n"
          "  a stack, commands act on the top image, -o writes it. Modifiers follow a command\n"
          "  after colons: -o:datatype=half out.exr.\n\n"
          "  fpctool IN.exr --flatten -o OUT.exr      flatten a deep image\n"
          "  fpctool IN.exr --flatten -o OUT.png      ... and convert it (see Output formats)\n"
          "  fpctool --info IN.exr                    describe every part\n"
          "  fpctool IN.exr --stats                   sample statistics\n"
          "  fpctool --frames 1001-1100 shot.#.exr --flatten -o flat.#.exr\n\n";
    print_section(os, Section::General, "General");
    print_section(os, Section::Input, "Inputs");
    print_section(os, Section::Deep, "Deep images");
    print_section(os, Section::Flat, "Images, deep or flat unless said");
    print_section(os, Section::Colour, "Colour (OpenColorIO 2.1)");
    print_section(os, Section::Output, "Outputs");
    os << "Output formats:\n"
          "  .exr  a flat image becomes a flat scanline EXR with every flattened channel (colour\n"
          "        and AOVs, alpha, Z as the front depth, ids of the front visible sample; no\n"
          "        ZBack) and the input part's metadata (display window, pixelAspectRatio,\n"
          "        chromaticities, ...); a deep image (no --flatten) a deep scanline EXR.\n"
          "  other extensions (.png, .tif, .jpg, ... any OpenImageIO writer): only R, G, B and A\n"
          "        (those present) of a flat image are written; Z, ids and other AOVs are dropped\n"
          "        (-v names them). Values stay premultiplied, as oiiotool writes them, in the\n"
          "        image's colour space; OpenImageIO converts to the format's pixel type\n"
          "        (clamping to [0, 1] for 8/16-bit files) and un-premultiplies for formats\n"
          "        that store unassociated alpha (PNG). Formats without display windows get the\n"
          "        display window (empty pixels are transparent black); formats without alpha\n"
          "        (JPEG) get R, G, B only. The pixel aspect goes in OpenImageIO's\n"
          "        PixelAspectRatio (TIFF resolutions, PNG pHYs, ...).\n"
          "  Every output is written to a temporary file in the same folder and renamed, so a\n"
          "  failed run leaves no file behind and an existing file unchanged. fpctool never\n"
          "  writes over one of its inputs.\n\n"
          "Sequences:\n"
          "  As in oiiotool, '#' in a file name stands for a frame number of 4 digits ('##' for\n"
          "  8), '@' for one digit each ('@@@' = 3), %0Nd for N digits; 'shot.1-10#.exr' gives\n"
          "  the range in the name. The whole command line runs once per frame, frames in\n"
          "  parallel as far as memory allows. Without --frames or a range, the frames are the\n"
          "  files on disk that match the first input. A failing frame is reported and the\n"
          "  others still run; the exit status is then 1.\n\n"
          "Colour: a 3x3-matrix conversion (between linear spaces) is exact on premultiplied\n"
          "  colour, so on a deep image it gives the same result before or after --flatten;\n"
          "  other conversions (curves, views) on a deep image wait for --flatten and run on the\n"
          "  flat result, or, for a deep output, run on each sample's unpremultiplied colour.\n"
          "  On flat images, as in oiiotool 2.4, :unpremult=1 divides colour by alpha first\n"
          "  (the default is 0). The colour space is recorded as oiio:ColorSpace in non-EXR\n"
          "  outputs.\n\n"
          "Progress: a bar with rate and time left on stderr when stderr is a terminal (not\n"
          "  with -q).\n\n"
          "Exit status: 0 success, 1 error (message on stderr), 2 bad command line.\n";
    return os.str();
}

std::string version_text()
{
    return "fpctool " FPC_VERSION_STRING " (fpc " FPC_VERSION_STRING ", OpenImageIO " +
           std::string(OIIO_VERSION_STRING) + ", OpenColorIO " +
           std::string(OCIO_NAMESPACE::GetVersion()) + ", CUDA " +
           (cuda_available() ? "available" : "not available") + ")\n";
}

} // namespace oiio
FPC_NAMESPACE_END
