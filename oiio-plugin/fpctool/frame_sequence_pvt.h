// Frame sequences as oiiotool spells them: in a file name, each '#' stands for 4 digits of the
// frame number and each '@' for one ("shot.#.exr" -> shot.0042.exr, "shot.@@@.exr" ->
// shot.042.exr), "%04d" is printf's; "shot.1-10#.exr" carries its own range. --frames gives the
// range otherwise ("1001-1100", "1-10x2", "10-1", "1,5,9", "1-3,7").
#pragma once

#include <fpc/config.h>

#include <string>
#include <vector>

FPC_NAMESPACE_BEGIN
namespace oiio {

/// The frames of a --frames RANGE, in order; throws UsageError for bad syntax.
std::vector<int> parse_frame_range(const std::string& text);

/// Whether `name` holds a frame wildcard ('#', '@' or a printf "%d" / "%0Nd").
bool has_frame_wildcard(const std::string& name);

/// A range written in the name before its wildcard ("shot.1-10#.exr"): the frames and the name
/// without the range ("shot.#.exr"). Empty frames when the name carries none.
struct NamedRange {
    std::vector<int> frames;
    std::string name;
};
NamedRange split_named_range(const std::string& name);

/// `name` with its wildcard replaced by `frame`, padded as the wildcard says.
std::string substitute_frame(const std::string& name, int frame);

/// The frames of the files on disk that `pattern` matches, in increasing order.
std::vector<int> frames_on_disk(const std::string& pattern);

} // namespace oiio
FPC_NAMESPACE_END
