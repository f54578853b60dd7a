#include "frame_runner_pvt.h"
#include "stack_checks_pvt.h"

#include <fpc/error.h>

#include <algorithm>
#include <ostream>

FPC_NAMESPACE_BEGIN
namespace oiio {

namespace {

/// Commands that read, compute or write whole images: one unit each when counting commands.
bool is_step(CommandId id)
{
    switch (id) {
    case CommandId::Flatten:
    case CommandId::DeepMerge:
    case CommandId::DeepHoldout:
    case CommandId::Tidy:
    case CommandId::Resize:
    case CommandId::Channels:
    case CommandId::Crop:
    case CommandId::Heatmap:
    case CommandId::Histogram:
    case CommandId::Output: return true;
    default: return false;
    }
}

/// Commands whose errors concern the samples or pixels of the image they work on: the core's
/// messages about them get the image's source (-o, --heatmap and --histogram name their file,
/// colour commands their conversion).
bool names_its_image(CommandId id)
{
    switch (id) {
    case CommandId::Flatten:
    case CommandId::Tidy:
    case CommandId::Resize:
    case CommandId::Channels:
    case CommandId::Crop: return true;
    default: return false;
    }
}

class FrameRunner {
public:
    FrameRunner(const Settings& settings, std::ostream& out, const LineProgress& progress,
                const std::vector<Command>& commands)
        : m_settings(settings), m_out(out), m_progress(progress),
          m_count_commands(counts_commands(commands))
    {
        for (const Command& command : commands)
            m_steps += is_step(command.id);
        m_rows = [this](int done, int all) {
            if (!m_progress)
                return;
            if (!m_count_commands)
                m_progress(done, all, "");
            else if (all > 0)
                m_progress(m_steps_done + double(done) / all, m_steps, m_running);
        };
    }

    /// Runs one command, reporting its start and end when it is a unit of the progress.
    void run(const Command& command)
    {
        const bool step = m_count_commands && m_progress && is_step(command.id);
        if (step) {
            m_running = command.name;
            m_progress(m_steps_done, m_steps, m_running);
        }
        run_command(command);
        if (step)
            m_progress(++m_steps_done, m_steps, "");
    }

    void run_command(const Command& command)
    {
        switch (command.id) {
        case CommandId::Input:
            m_stack.push_back({StackImage(command.args[0], m_settings.invalid), false});
            return;
        case CommandId::DataType: add_output_type(m_types, command.args[0]); return;
        case CommandId::Subimage: top().select_part(command.args[0]); return;
        default: break;
        }
        report_inputs();
        if (command.id == CommandId::DeepMerge) {
            merge(command);
            return;
        }
        if (command.id == CommandId::DeepHoldout) {
            hold_out_top();
            return;
        }
        StackImage& image = top();
        try {
            run_on(image, command);
        } catch (const Error& e) {
            if (!names_its_image(command.id))
                throw;
            throw image.named(e);
        }
    }

    /// Runs a command on the image on top of the stack.
    void run_on(StackImage& image, const Command& command)
    {
        const int threads = m_settings.threads;
        switch (command.id) {
        case CommandId::Flatten: flatten_image(image, command, m_settings, m_rows, m_out); break;
        case CommandId::Resize: resize_image(image, command, threads); break;
        case CommandId::Tidy: tidy_image(image, command, m_settings); break;
        case CommandId::Channels: select_channels(image, command.args[0], threads); break;
        case CommandId::Crop: crop_image(image, command.args[0], threads); break;
        case CommandId::Heatmap: write_heatmap(image, command, threads); break;
        case CommandId::Histogram: write_histogram(image, command, threads); break;
        case CommandId::IsColorSpace:
        case CommandId::ToColorSpace:
        case CommandId::ColorConvert:
        case CommandId::OcioDisplay:
        case CommandId::OcioLook: run_colour_command(image, command, m_settings); break;
        case CommandId::Output:
            write_image(image, command.args[0], types_for(command), m_settings, m_out);
            break;
        default: break;
        }
    }

    /// Prints --info and --stats of the inputs not printed yet.
    void report_inputs()
    {
        for (Entry& entry : m_stack) {
            if (entry.reported)
                continue;
            entry.reported = true;
            if (m_settings.info)
                print_info(entry.image.path(), m_settings.verbose, m_out);
            if (m_settings.stats)
                print_stats(entry.image, m_settings.threads, m_out);
        }
    }

private:
    struct Entry {
        StackImage image;
        bool reported; ///< --info and --stats printed
    };

    StackImage& top() { return m_stack.back().image; }

    /// --deepholdout: replaces the top two images with the lower one held out by the top one.
    void hold_out_top()
    {
        StackImage holdout = std::move(m_stack.back().image);
        m_stack.pop_back();
        StackImage image = std::move(m_stack.back().image);
        m_stack.back().image = hold_out(image, holdout, m_settings);
    }

    /// --deepmerge: replaces the top N images with their merge.
    void merge(const Command& command)
    {
        const size_t n = size_t(merge_count(command));
        std::vector<StackImage> inputs;
        for (size_t i = m_stack.size() - n; i < m_stack.size(); ++i)
            inputs.push_back(std::move(m_stack[i].image));
        m_stack.erase(m_stack.end() - std::ptrdiff_t(n), m_stack.end());
        m_stack.push_back({merge_images(inputs, m_settings), true});
    }

    OutputTypes types_for(const Command& output) const
    {
        OutputTypes types = m_types;
        if (const std::string type = output.modifier("datatype"); !type.empty())
            add_output_type(types, type);
        return types;
    }

    const Settings& m_settings;
    std::ostream& m_out;
    const LineProgress& m_progress;
    const bool m_count_commands;
    int m_steps = 0;
    int m_steps_done = 0;
    std::string m_running; ///< the command at work, when counting commands
    RowProgress m_rows;    ///< what a streamed flatten reports to
    std::vector<Entry> m_stack;
    OutputTypes m_types;
};

/// An output over an input, checked again on the names of this frame.
void check_outputs_are_not_inputs(const std::vector<Command>& commands)
{
    for (const Command& output : commands) {
        if (!writes_file(output))
            continue;
        for (const Command& input : commands)
            if (reads_file(input) && same_file(output.args[0], input.args[0]))
                throw Error(ErrorCode::InvalidArgument,
                            "output \"" + output.args[0] +
                                "\" is an input file; fpctool never writes over its input");
    }
}

} // namespace

bool counts_commands(const std::vector<Command>& commands)
{
    return std::any_of(commands.begin(), commands.end(), [](const Command& command) {
        return command.id == CommandId::DeepMerge || command.id == CommandId::DeepHoldout ||
               command.id == CommandId::Tidy || command.id == CommandId::Resize;
    });
}

void run_frame(const std::vector<Command>& commands, const Settings& settings, std::ostream& out,
               const LineProgress& progress)
{
    check_outputs_are_not_inputs(commands);
    FrameRunner runner(settings, out, progress, commands);
    for (const Command& command : commands)
        runner.run(command);
    runner.report_inputs();
}

} // namespace oiio
FPC_NAMESPACE_END
