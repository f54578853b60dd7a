#include "commands_pvt.h"
#include "flat_output_pvt.h"
#include "frame_sequence_pvt.h"
#include "output_types_pvt.h"
#include "stack_checks_pvt.h"

#include <filesystem>
#include <system_error>
#include <vector>

FPC_NAMESPACE_BEGIN
namespace oiio {

namespace {

/// What the static check knows of an image on the stack.
enum class Kind { Deep, Flat };

/// Checks the arguments of one command that parse on their own.
void check_arguments(const Command& command, OutputTypes& types)
{
    switch (command.id) {
    case CommandId::Channels: check_channel_list(command.args[0]); break;
    case CommandId::Crop: check_geometry(command.args[0]); break;
    case CommandId::DataType: add_output_type(types, command.args[0]); break;
    case CommandId::Resize: check_resize(command); break;
    case CommandId::Heatmap:
        parse_count("--heatmap:max", command.modifier("max", "0"), 1 << 30);
        break;
    case CommandId::Output:
        if (const std::string type = command.modifier("datatype"); !type.empty()) {
            OutputTypes one;
            add_output_type(one, type);
        }
        break;
    default: break;
    }
}

/// The -d types one output gets: the -d seen so far, or its own :datatype=.
OutputTypes output_types(const Command& output, const OutputTypes& types)
{
    OutputTypes result = types;
    if (const std::string type = output.modifier("datatype"); !type.empty())
        add_output_type(result, type);
    return result;
}

void check_output(const Command& output, Kind top, const OutputTypes& types)
{
    const std::string& path = output.args[0];
    if (top == Kind::Deep && !is_exr(path))
        throw UsageError(output.name + " \"" + path +
                         "\": the image is deep and only EXR stores deep images (add --flatten "
                         "before " +
                         output.name + ")");
    if (is_exr(path))
        check_exr_types(output_types(output, types), path);
}

bool is_colour_command(CommandId id)
{
    return id == CommandId::IsColorSpace || id == CommandId::ToColorSpace ||
           id == CommandId::ColorConvert || id == CommandId::OcioDisplay ||
           id == CommandId::OcioLook;
}

void check_stack(const Program& program)
{
    std::vector<Kind> stack;
    OutputTypes types;
    for (const Command& command : program.commands) {
        check_arguments(command, types);
        if (is_colour_command(command.id))
            check_colour_command(command, program.settings);
        if (command.id == CommandId::Input) {
            stack.push_back(Kind::Deep);
            continue;
        }
        if (command.id == CommandId::DataType)
            continue;
        if (command.id == CommandId::DeepMerge || command.id == CommandId::DeepHoldout) {
            const size_t n = command.id == CommandId::DeepMerge ? size_t(merge_count(command)) : 2;
            if (stack.size() < n)
                throw UsageError(command.name + " takes " + std::to_string(n) +
                                 " deep images; the stack holds " + std::to_string(stack.size()));
            for (size_t i = stack.size() - n; i < stack.size(); ++i)
                if (stack[i] == Kind::Flat)
                    throw UsageError(command.name + " takes deep images: put it before --flatten");
            stack.resize(stack.size() - n + 1, Kind::Deep);
            stack.back() = Kind::Deep;
            continue;
        }
        if (stack.empty())
            throw UsageError(command.name + " needs an image: give an input file before it");
        Kind& top = stack.back();
        switch (command.id) {
        case CommandId::Flatten:
            if (top == Kind::Flat)
                throw UsageError("--flatten: the top image is already flat");
            check_flatten_modifiers(command, program.settings);
            top = Kind::Flat;
            break;
        case CommandId::Resize:
            if (top == Kind::Deep)
                throw UsageError("--resize needs a flat image: put it after --flatten, or "
                                 "filter while flattening with --flatten:res=" +
                                 command.args[0]);
            break;
        case CommandId::Output: check_output(command, top, types); break;
        case CommandId::Tidy: check_tidy(command); [[fallthrough]];
        case CommandId::Heatmap:
        case CommandId::Histogram:
            if (top == Kind::Flat)
                throw UsageError(command.name + " needs a deep image: put it before --flatten");
            break;
        default: break;
        }
    }
}

void check_something_to_do(const Program& program)
{
    const Command* input = nullptr;
    bool writes = false;
    for (const Command& command : program.commands) {
        if (command.id == CommandId::Input && !input)
            input = &command;
        writes = writes || writes_file(command);
    }
    if (!input)
        throw UsageError("no input file (try: fpctool IN.exr --flatten -o OUT.exr; see --help)");
    if (!writes && !program.settings.info && !program.settings.stats)
        throw UsageError("nothing to do with \"" + input->args[0] +
                         "\": give --info, --stats or --flatten -o OUT");
}

void check_outputs_are_not_inputs(const Program& program)
{
    for (const Command& output : program.commands) {
        if (!writes_file(output))
            continue;
        for (const Command& input : program.commands)
            if (reads_file(input) &&
                (output.args[0] == input.args[0] || same_file(output.args[0], input.args[0])))
                throw UsageError("output \"" + output.args[0] +
                                 "\" is an input file; fpctool never writes over its input");
    }
}

void check_frames(const Program& program)
{
    bool sequence = !program.settings.frames.empty();
    bool wildcard = false;
    for (const Command& command : program.commands) {
        const bool file = reads_file(command) || writes_file(command);
        wildcard = wildcard || (file && has_frame_wildcard(command.args[0]));
        sequence = sequence || (reads_file(command) && has_frame_wildcard(command.args[0]));
    }
    if (!program.settings.frames.empty() && !wildcard)
        throw UsageError("--frames " + program.settings.frames +
                         ": no file name has a frame wildcard (#, @ or %0Nd)");
    if (!sequence)
        return;
    // Frames run in parallel: an output without a wildcard would be written by all of them.
    for (const Command& command : program.commands)
        if (writes_file(command) && !has_frame_wildcard(command.args[0]))
            throw UsageError("output \"" + command.args[0] +
                             "\" has no frame wildcard (#, @ or %0Nd): every frame would write it");
}

} // namespace

bool same_file(const std::string& a, const std::string& b)
{
    std::error_code ec;
    if (std::filesystem::exists(a, ec) && std::filesystem::exists(b, ec))
        return std::filesystem::equivalent(a, b, ec);
    return std::filesystem::weakly_canonical(a, ec) == std::filesystem::weakly_canonical(b, ec);
}

bool reads_file(const Command& command)
{
    return command.id == CommandId::Input;
}

bool writes_file(const Command& command)
{
    return command.id == CommandId::Output || command.id == CommandId::Heatmap ||
           command.id == CommandId::Histogram;
}

void check_program(const Program& program)
{
    check_something_to_do(program);
    check_stack(program);
    check_outputs_are_not_inputs(program);
    check_frames(program);
}

} // namespace oiio
FPC_NAMESPACE_END
