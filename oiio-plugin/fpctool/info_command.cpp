#include "commands_pvt.h"

#include <fpc/exr_reader.h>
#include <fpc/subpixel_mask.h>

#include <algorithm>
#include <iomanip>
#include <ostream>
#include <string>
#include <vector>

FPC_NAMESPACE_BEGIN
namespace oiio {

namespace {

std::string window_text(const Box2i& b)
{
    return "(" + std::to_string(b.xmin) + ", " + std::to_string(b.ymin) + ") - (" +
           std::to_string(b.xmax) + ", " + std::to_string(b.ymax) + "), " +
           std::to_string(b.width()) + " x " + std::to_string(b.height());
}

std::string quoted(const std::string& s)
{
    return "\"" + s + "\"";
}

/// The channels whose associated alpha is channel `alpha`, as "R, G, B" (empty when none).
std::string driven_by(const std::vector<Channel>& channels, int alpha)
{
    std::string list;
    for (const Channel& c : channels)
        if (c.role == ChannelRole::Color && c.alpha == alpha)
            list += (list.empty() ? "" : ", ") + c.name;
    return list;
}

/// How a channel is treated, and for deep parts what --flatten makes of it.
std::string treatment(const std::vector<Channel>& channels, const Channel& c, bool deep)
{
    // OpenDCX's mask and flag channels look like colours by name, but hold bits.
    if (is_subpixel_mask_channel(c.name))
        return c.name == "deepmeta.flags" ? "OpenDCX sample flags"
                                          : "OpenDCX subpixel coverage mask bits (not composited)";
    switch (c.role) {
    case ChannelRole::Color:
        if (c.alpha < 0)
            return deep ? "colour without an associated alpha: --flatten refuses it"
                        : "colour without an associated alpha";
        return "colour, premultiplied by " + quoted(channels[c.alpha].name) +
               (deep ? ", composited front to back" : "");
    case ChannelRole::Alpha: {
        const std::string driven = driven_by(channels, int(&c - channels.data()));
        return (driven.empty() ? std::string("alpha, of no colour channel")
                               : "alpha of " + driven) +
               (deep ? ", accumulated" : "");
    }
    case ChannelRole::Z:
        return deep ? "depth (front of each sample); flattens to the front visible depth" : "depth";
    case ChannelRole::ZBack:
        return deep ? "back depth (volume samples); not written by --flatten" : "back depth";
    case ChannelRole::Id:
        return deep ? "id, never blended; flattens to the id of the front visible sample" : "id";
    }
    return "?";
}

const char* state_text(const ExrPartInfo& part)
{
    return part.has_state ? to_string(part.state) : "absent (treated as messy)";
}

void print_part(const ExrPartInfo& part, bool verbose, std::ostream& out)
{
    out << "part " << part.index;
    if (!part.name.empty())
        out << " " << quoted(part.name);
    out << ": " << part.type << "\n";
    const auto line = [&out](const char* name) -> std::ostream& {
        return out << "    " << std::left << std::setw(17) << name << std::right;
    };
    line("resolution:") << part.data_window.width() << " x " << part.data_window.height() << "\n";
    line("data window:") << window_text(part.data_window) << "\n";
    line("display window:") << window_text(part.display_window) << "\n";
    line("compression:") << part.compression << "\n";
    if (part.tiled)
        line("tiles:") << part.tile_width << " x " << part.tile_height << "\n";
    else
        line("tiles:") << "none (scanlines, " << part.rows_per_chunk << " per chunk)\n";
    if (part.deep)
        line("deepImageState:") << state_text(part) << "\n";
    line("channels:") << part.channels.size() << "\n";
    size_t width = 0;
    for (const Channel& c : part.channels)
        width = std::max(width, c.name.size());
    for (const Channel& c : part.channels)
        out << "      " << std::left << std::setw(int(width) + 2) << c.name << std::setw(7)
            << to_string(c.type) << std::right << treatment(part.channels, c, part.deep) << "\n";
    if (verbose) {
        out << "    attributes:\n";
        for (const auto& [name, value] : part.header.describe())
            out << "      " << name << ": " << value << "\n";
    }
}

} // namespace

void print_info(const std::string& path, bool verbose, std::ostream& out)
{
    const std::vector<ExrPartInfo> parts = read_exr_parts(path);
    out << quoted(path) << ": " << parts.size() << (parts.size() == 1 ? " part" : " parts") << "\n";
    for (const ExrPartInfo& part : parts)
        print_part(part, verbose, out);
}

} // namespace oiio
FPC_NAMESPACE_END
