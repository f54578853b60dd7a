#include "commands_pvt.h"

#include <fpc/band_plan.h>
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

/// Accumulates the statistics of a part band by band, through one reused band image.
DeepStats part_stats(DeepExrReader& reader)
{
    DeepStats stats;
    DeepImage band;
    for (const RowBand& rows : plan_bands(reader)) {
        reader.read_rows(rows.y0, rows.y1, band);
        stats.add(band);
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

void print_stats(const StackImage& image, int threads, std::ostream& out)
{
    if (image.part_given()) {
        DeepExrReader reader = image.open_reader(threads);
        print_part_stats(reader, out);
        return;
    }
    bool any_deep = false;
    for (const ExrPartInfo& part : read_exr_parts(image.path())) {
        if (!part.deep)
            continue;
        any_deep = true;
        DeepExrReader reader(image.path(), part.index, threads);
        print_part_stats(reader, out);
    }
    if (!any_deep)
        throw Error(ErrorCode::NotDeep,
                    "\"" + image.path() + "\" has no deep part: --stats needs a deep image");
}

} // namespace oiio
FPC_NAMESPACE_END
