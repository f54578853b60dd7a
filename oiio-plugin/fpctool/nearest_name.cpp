#include "nearest_name_pvt.h"

#include <algorithm>

FPC_NAMESPACE_BEGIN
namespace oiio {

namespace {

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

} // namespace

std::string nearest_name(std::string_view word, const std::vector<std::string>& names,
                         size_t max_edits)
{
    std::string best;
    size_t best_distance = max_edits + 1;
    for (const std::string& name : names) {
        const bool prefix =
            word.size() >= 3 && std::string_view(name).substr(0, word.size()) == word;
        const size_t d = prefix ? 0 : edit_distance(word, name);
        if (d < best_distance) {
            best_distance = d;
            best = name;
        }
    }
    return best;
}

} // namespace oiio
FPC_NAMESPACE_END
