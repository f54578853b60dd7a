#include "command_line_pvt.h"
#include "frame_sequence_pvt.h"

#include <algorithm>
#include <cctype>
#include <cstdio>
#include <filesystem>
#include <optional>
#include <regex>
#include <system_error>

FPC_NAMESPACE_BEGIN
namespace oiio {

namespace {

/// Digits oiiotool gives one '#'.
constexpr int k_hash_digits = 4;

/// Where the wildcard of a name is and how many digits it pads to (0: printf "%d", no padding).
struct Wildcard {
    size_t start = 0;
    size_t length = 0;
    int digits = 0;
};

std::optional<Wildcard> find_wildcard(const std::string& name)
{
    for (size_t i = 0; i < name.size(); ++i) {
        const char c = name[i];
        if (c == '#' || c == '@') {
            size_t end = i;
            while (end < name.size() && name[end] == c)
                ++end;
            const int run = int(end - i);
            return Wildcard{i, end - i, c == '#' ? run * k_hash_digits : run};
        }
        if (c == '%') {
            size_t end = i + 1;
            while (end < name.size() && std::isdigit(static_cast<unsigned char>(name[end])))
                ++end;
            if (end < name.size() && name[end] == 'd') {
                const std::string width = name.substr(i + 1, end - i - 1);
                return Wildcard{i, end + 1 - i, width.empty() ? 0 : std::stoi(width)};
            }
        }
    }
    return std::nullopt;
}

std::string format_frame(int frame, int digits)
{
    char text[32];
    std::snprintf(text, sizeof text, "%0*d", digits, frame);
    return text;
}

bool parse_int(const std::string& text, int& value)
{
    if (text.empty() || text.size() > 9)
        return false;
    size_t start = text[0] == '-' ? 1 : 0;
    if (start == text.size() ||
        !std::all_of(text.begin() + std::ptrdiff_t(start), text.end(),
                     [](char c) { return std::isdigit(static_cast<unsigned char>(c)); }))
        return false;
    value = std::stoi(text);
    return true;
}

/// One piece of a range: "N", "A-B" or "A-BxS" (A or B may be negative: "-5--1").
bool parse_range_piece(const std::string& piece, std::vector<int>& frames)
{
    int single = 0;
    if (parse_int(piece, single)) {
        frames.push_back(single);
        return true;
    }
    const size_t dash = piece.find('-', 1);
    if (dash == std::string::npos)
        return false;
    std::string rest = piece.substr(dash + 1);
    int step = 1;
    if (const size_t x = rest.find('x'); x != std::string::npos) {
        if (!parse_int(rest.substr(x + 1), step) || step <= 0)
            return false;
        rest = rest.substr(0, x);
    }
    int first = 0, last = 0;
    if (!parse_int(piece.substr(0, dash), first) || !parse_int(rest, last))
        return false;
    if (std::abs(double(last) - double(first)) / step > 1e6)
        return false;
    if (first <= last)
        for (int f = first; f <= last; f += step)
            frames.push_back(f);
    else
        for (int f = first; f >= last; f -= step)
            frames.push_back(f);
    return true;
}

} // namespace

std::vector<int> parse_frame_range(const std::string& text)
{
    std::vector<int> frames;
    size_t start = 0;
    while (start <= text.size()) {
        const size_t comma = std::min(text.find(',', start), text.size());
        if (!parse_range_piece(text.substr(start, comma - start), frames))
            throw UsageError("--frames \"" + text +
                             "\": expected frames such as 1001-1100, 1-10x2, 10-1 or 1,5,9");
        start = comma + 1;
    }
    return frames;
}

bool has_frame_wildcard(const std::string& name)
{
    return find_wildcard(name).has_value();
}

NamedRange split_named_range(const std::string& name)
{
    const std::optional<Wildcard> wildcard = find_wildcard(name);
    if (!wildcard || name[wildcard->start] == '%')
        return {{}, name};
    // The range is the longest run of digits, '-', 'x' and ',' right before the wildcard that
    // parses as one; a plain number there ("shot_v2#") is part of the name.
    size_t begin = wildcard->start;
    while (begin > 0 &&
           (std::isdigit(static_cast<unsigned char>(name[begin - 1])) || name[begin - 1] == '-' ||
            name[begin - 1] == 'x' || name[begin - 1] == ','))
        --begin;
    for (; begin < wildcard->start; ++begin) {
        const std::string range = name.substr(begin, wildcard->start - begin);
        if (range.find('-', 1) == std::string::npos && range.find(',') == std::string::npos)
            continue;
        std::vector<int> frames;
        try {
            frames = parse_frame_range(range);
        } catch (const UsageError&) {
            continue;
        }
        return {frames, name.substr(0, begin) + name.substr(wildcard->start)};
    }
    return {{}, name};
}

std::string substitute_frame(const std::string& name, int frame)
{
    const std::optional<Wildcard> wildcard = find_wildcard(name);
    if (!wildcard)
        return name;
    return name.substr(0, wildcard->start) + format_frame(frame, wildcard->digits) +
           name.substr(wildcard->start + wildcard->length);
}

std::vector<int> frames_on_disk(const std::string& pattern)
{
    const std::optional<Wildcard> wildcard = find_wildcard(pattern);
    if (!wildcard)
        return {};
    const std::filesystem::path path(pattern);
    const std::string file = path.filename().string();
    const std::optional<Wildcard> in_file = find_wildcard(file);
    if (!in_file)
        return {}; // a wildcard in a folder name is not searched for
    const auto quote = [](const std::string& text) {
        return std::regex_replace(text, std::regex(R"([.^$|()\[\]{}*+?\\])"), R"(\$&)");
    };
    const std::string digits =
        in_file->digits > 0 ? "{" + std::to_string(in_file->digits) + ",}" : "+";
    const std::regex match(quote(file.substr(0, in_file->start)) + "(-?[0-9]" + digits + ")" +
                           quote(file.substr(in_file->start + in_file->length)));
    std::vector<int> frames;
    std::error_code ec;
    const std::filesystem::path folder = path.has_parent_path() ? path.parent_path() : ".";
    for (const auto& entry : std::filesystem::directory_iterator(folder, ec)) {
        std::smatch m;
        const std::string name = entry.path().filename().string();
        int frame = 0;
        if (std::regex_match(name, m, match) && parse_int(m[1].str(), frame) &&
            substitute_frame(file, frame) == name)
            frames.push_back(frame);
    }
    std::sort(frames.begin(), frames.end());
    return frames;
}

} // namespace oiio
FPC_NAMESPACE_END
