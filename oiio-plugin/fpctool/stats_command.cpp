#include "commands_pvt.h"

#include <fpc/deep_stats.h>
#include <fpc/error.h>
#include <fpc/exr_reader.h>

#include <algorithm>
#include <ostream>
#include <string>
#include <vector>

FPC_NAMESPACE_BEGIN
namespace oiio {

namespace {

/// Samples per band: bounds memory like flatten_exr_file's default band.
constexpr uint64_t k_band_samples = uint64_t(1) << 21;

/// Accumulates the statistics of a part band by band: whole chunks, about k_band_samples each.
DeepStats part_stats(DeepExrReader& reader)
{
    const ExrPartInfo& info = reader.info();
    const Box2i& w = info.data_window;
    const int step = std::max(1, info.rows_per_chunk);
    DeepStats stats;
    std::vector<uint32_t> counts;
    int band_start = w.ymin;
    uint64_t in_band = 0;
    for (int y = w.ymin; y <= w.ymax; y += step) {
        const int y1 = std::min(w.ymax, y + step - 1);
        counts.resize(size_t(w.width()) * size_t(y1 - y + 1));
        reader.read_sample_counts(y, y1, counts.data());
        for (uint32_t c : counts)
            in_band += c;
        if (in_band >= k_band_samples || y1 == w.ymax) {
            stats.add(reader.read_rows(band_start, y1));
            band_start = y1 + 1;
            in_band = 0;
        }
    }
    return stats;
}

void print_part_stats(DeepExrReader& reader, std::ostream& out)
{
    const ExrPartInfo& info = reader.info();
    out << "\"" << reader.path() << "\" part " << info.index;
    if (!info.name.empty())
        out << " \"" << info.name << "\"";
    out << ": " << info.type << ", " << info.data_window.width() << " x "
        << info.data_window.height() << "\n"
        << part_stats(reader);
}

} // namespace

void print_stats(const Options& options, std::ostream& out)
{
    if (!options.part_name.empty()) {
        DeepExrReader reader(options.input, std::string_view(options.part_name), options.threads);
        print_part_stats(reader, out);
        return;
    }
    if (options.part >= 0) {
        DeepExrReader reader(options.input, options.part, options.threads);
        print_part_stats(reader, out);
        return;
    }
    bool any_deep = false;
    for (const ExrPartInfo& part : read_exr_parts(options.input)) {
        if (!part.deep)
            continue;
        any_deep = true;
        DeepExrReader reader(options.input, part.index, options.threads);
        print_part_stats(reader, out);
    }
    if (!any_deep)
        throw Error(ErrorCode::NotDeep,
                    "\"" + options.input + "\" has no deep part: --stats needs a deep image");
}

} // namespace oiio
FPC_NAMESPACE_END
