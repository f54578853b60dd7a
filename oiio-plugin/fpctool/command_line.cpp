#include "command_line_pvt.h"

#include <fpc/error.h>

#include <OpenImageIO/oiioversion.h>

#include <algorithm>
#include <filesystem>
#include <sstream>
#include <string_view>
#include <system_error>

FPC_NAMESPACE_BEGIN
namespace oiio {

namespace {

enum class OptionId {
    Input,
    Info,
    Stats,
    Flatten,
    Output,
    DataType,
    Part,
    Backend,
    Schedule,
    Threads,
    Verbose,
    Help,
    Version,
};

/// One option: its names, the name of its value (empty for flags) and its --help line.
struct OptionSpec {
    OptionId id;
    std::string_view name;
    std::string_view alias;
    std::string_view value;
    std::string_view help;
};

constexpr OptionSpec k_options[] = {
    {OptionId::Input, "-i", "", "FILE", "read the deep EXR FILE (a bare file name does the same)"},
    {OptionId::Info, "--info", "", "",
     "print the header of every part: resolution, data and display windows, channels with "
     "type, role and associated alpha (how each one flattens), compression, part names and "
     "types, tiles, deepImageState"},
    {OptionId::Stats, "--stats", "", "",
     "print sample statistics over all bands: samples, mean, max and where, empty pixels, "
     "histogram, sorted?, volume samples?, overlaps?, coincident samples?"},
    {OptionId::Flatten, "--flatten", "", "",
     "composite the deep image into a flat one (sorted, split and merged as the OpenEXR deep "
     "spec says; Z = front depth)"},
    {OptionId::Output, "-o", "", "FILE", "write the flattened image to FILE (after --flatten)"},
    {OptionId::DataType, "-d", "", "float|half",
     "pixel type of EXR outputs (default float: the composite is computed in double and half "
     "would round it by up to 2.4e-4; UINT ids stay UINT)"},
    {OptionId::Part, "--part", "", "N|NAME",
     "use the part with index N or name NAME (default: 0; --stats without --part covers every "
     "deep part)"},
    {OptionId::Backend, "--backend", "", "cpu|cuda|auto",
     "where to flatten (default auto: CUDA when a GPU is usable, else CPU)"},
    {OptionId::Schedule, "--schedule", "", "auto|pixel|fragment",
     "pixel-parallel or fragment-parallel composite (default auto: chosen per band)"},
    {OptionId::Threads, "--threads", "", "N", "CPU threads (default 0: one per core)"},
    {OptionId::Verbose, "-v", "", "",
     "verbose: timings, bands, backend, schedule, channels written and dropped"},
    {OptionId::Help, "--help", "-h", "", "print this help"},
    {OptionId::Version, "--version", "", "", "print the versions of fpctool and its libraries"},
};

/// Looks an argument up by name or alias; oiiotool's single-dash spelling of long options
/// ("-flatten") is accepted too.
const OptionSpec* find_option(std::string_view arg)
{
    for (const OptionSpec& o : k_options) {
        if (arg == o.name || (!o.alias.empty() && arg == o.alias))
            return &o;
        if (o.name.size() > 2 && o.name.substr(0, 2) == "--" && arg == o.name.substr(1))
            return &o;
    }
    return nullptr;
}

size_t edit_distance(std::string_view a, std::string_view b)
{
    std::vector<size_t> row(b.size() + 1);
    for (size_t j = 0; j <= b.size(); ++j)
        row[j] = j;
    for (size_t i = 1; i <= a.size(); ++i) {
        size_t diagonal = row[0];
        row[0] = i;
        for (size_t j = 1; j <= b.size(); ++j) {
            const size_t above = row[j];
            row[j] = std::min({row[j] + 1, row[j - 1] + 1, diagonal + (a[i - 1] != b[j - 1])});
            diagonal = above;
        }
    }
    return row[b.size()];
}

std::string unknown_option_message(std::string_view arg)
{
    std::string_view best;
    size_t best_distance = 3; // suggest only names at most two edits away, or extensions
    for (const OptionSpec& o : k_options) {
        const bool prefix = arg.size() >= 3 && o.name.substr(0, arg.size()) == arg;
        const size_t d = prefix ? 0 : edit_distance(arg, o.name);
        if (d < best_distance) {
            best_distance = d;
            best = o.name;
        }
    }
    std::string message = "unknown option \"" + std::string(arg) + "\"";
    if (!best.empty())
        message += " (did you mean \"" + std::string(best) + "\"?)";
    return message + "; see fpctool --help";
}

bool all_digits(std::string_view s)
{
    return !s.empty() &&
           std::all_of(s.begin(), s.end(), [](char c) { return c >= '0' && c <= '9'; });
}

int parse_count(std::string_view option, const std::string& value, int max)
{
    if (!all_digits(value) || value.size() > 9 || std::stoi(value) > max)
        throw UsageError(std::string(option) + " needs a whole number from 0 to " +
                         std::to_string(max) + ", not \"" + value + "\"");
    return std::stoi(value);
}

/// Whether two paths name the same file (or would, once the second is created).
bool same_file(const std::string& a, const std::string& b)
{
    std::error_code ec;
    if (std::filesystem::exists(a, ec) && std::filesystem::exists(b, ec))
        return std::filesystem::equivalent(a, b, ec);
    return std::filesystem::weakly_canonical(a, ec) == std::filesystem::weakly_canonical(b, ec);
}

void set_input(Options& options, const std::string& path)
{
    if (!options.input.empty())
        throw UsageError("one input file per run: got \"" + options.input + "\" and \"" + path +
                         "\"");
    options.input = path;
}

void check_complete(const Options& options)
{
    if (options.help || options.version)
        return;
    if (options.input.empty())
        throw UsageError("no input file (try: fpctool IN.exr --flatten -o OUT.exr; see --help)");
    if (!options.info && !options.stats && !options.flatten)
        throw UsageError("nothing to do with \"" + options.input +
                         "\": give --info, --stats or --flatten -o OUT");
    for (const std::string& output : options.outputs)
        if (same_file(output, options.input))
            throw UsageError("output \"" + output +
                             "\" is the input file; fpctool never "
                             "writes over its input");
}

/// Column of the option descriptions in --help.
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

} // namespace

Options parse_command_line(const std::vector<std::string>& args)
{
    Options options;
    for (size_t i = 0; i < args.size(); ++i) {
        const std::string& arg = args[i];
        if (arg.size() < 2 || arg[0] != '-') {
            set_input(options, arg);
            continue;
        }
        const OptionSpec* option = find_option(arg);
        if (!option)
            throw UsageError(unknown_option_message(arg));
        std::string value;
        if (!option->value.empty()) {
            if (i + 1 >= args.size())
                throw UsageError(std::string(option->name) + " needs a value: " +
                                 std::string(option->name) + " " + std::string(option->value));
            value = args[++i];
        }
        switch (option->id) {
        case OptionId::Input: set_input(options, value); break;
        case OptionId::Info: options.info = true; break;
        case OptionId::Stats: options.stats = true; break;
        case OptionId::Flatten: options.flatten = true; break;
        case OptionId::Output:
            if (!options.flatten)
                throw UsageError("-o \"" + value +
                                 "\" comes before --flatten: fpctool writes "
                                 "flat images only (IN.exr --flatten -o OUT)");
            options.outputs.push_back(value);
            break;
        case OptionId::DataType:
            if (value == "float")
                options.exr_type = PixelType::Float;
            else if (value == "half")
                options.exr_type = PixelType::Half;
            else
                throw UsageError("-d \"" + value + "\": expected float or half");
            break;
        case OptionId::Part:
            options.part = -1;
            options.part_name.clear();
            if (all_digits(value))
                options.part = parse_count("--part", value, 1 << 20);
            else
                options.part_name = value;
            break;
        case OptionId::Backend: try { options.backend = parse_backend(value);
            } catch (const Error& e) {
                throw UsageError(e.what());
            }
            break;
        case OptionId::Schedule: try { options.schedule = parse_schedule(value);
            } catch (const Error& e) {
                throw UsageError(e.what());
            }
            break;
        case OptionId::Threads: options.threads = parse_count("--threads", value, 4096); break;
        case OptionId::Verbose: options.verbose = true; break;
        case OptionId::Help: options.help = true; break;
        case OptionId::Version: options.version = true; break;
        }
    }
    check_complete(options);
    return options;
}

std::string help_text()
{
    std::ostringstream os;
    os << "fpctool " FPC_VERSION_STRING
          " -- flatten and inspect OpenEXR deep images (oiiotool-style commands)\n\n"
          "Usage:\n"
          "  fpctool IN.exr --flatten -o OUT.exr      flatten a deep image\n"
          "  fpctool IN.exr --flatten -o OUT.png      ... and convert it (see below)\n"
          "  fpctool --info IN.exr                    describe every part\n"
          "  fpctool IN.exr --stats                   sample statistics\n\n"
          "Options:\n";
    for (const OptionSpec& o : k_options) {
        std::string names(o.name);
        if (!o.alias.empty())
            names += ", " + std::string(o.alias);
        if (!o.value.empty())
            names += " " + std::string(o.value);
        os << "  " << names << std::string(k_help_column - 2 - names.size(), ' ')
           << wrap(o.help, k_help_column, 100) << "\n";
    }
    os << "\nOutputs:\n"
          "  .exr  a flat scanline EXR with every flattened channel (colour and AOVs, alpha, Z\n"
          "        as the front depth, ids of the front visible sample; no ZBack) and the input\n"
          "        part's metadata (display window, pixelAspectRatio, chromaticities, ...).\n"
          "  other extensions (.png, .tif, .jpg, ... any OpenImageIO writer): only R, G, B and A\n"
          "        (those present) are written; Z, ids and other AOVs are dropped (-v names\n"
          "        them). Values stay linear and premultiplied, as oiiotool writes them: no\n"
          "        colour transform; OpenImageIO converts to the format's pixel type (clamping\n"
          "        to [0, 1] for 8/16-bit files) and un-premultiplies for formats that store\n"
          "        unassociated alpha (PNG). Formats without display windows get the display\n"
          "        window (empty pixels are transparent black); formats without alpha (JPEG)\n"
          "        get R, G, B only.\n"
          "  Every output is written to a temporary file in the same folder and renamed, so a\n"
          "  failed run leaves no file behind and an existing file unchanged.\n\n"
          "Exit status: 0 success, 1 error (message on stderr), 2 bad command line.\n";
    return os.str();
}

std::string version_text()
{
    return "fpctool " FPC_VERSION_STRING " (fpc " FPC_VERSION_STRING ", OpenImageIO " +
           std::string(OIIO_VERSION_STRING) + ", CUDA " +
           (cuda_available() ? "available" : "not available") + ")\n";
}

} // namespace oiio
FPC_NAMESPACE_END
