// The "did you mean" of fpctool's messages: the known name nearest to a misspelt one.
#pragma once

#include <fpc/config.h>

#include <string>
#include <string_view>
#include <vector>

FPC_NAMESPACE_BEGIN
namespace oiio {

/// The name in `names` nearest to `word`: one that `word` begins (when `word` has at least 3
/// characters), else one at most `max_edits` edits away (the fewest); empty when none is.
std::string nearest_name(std::string_view word, const std::vector<std::string>& names,
                         size_t max_edits = 2);

} // namespace oiio
FPC_NAMESPACE_END
