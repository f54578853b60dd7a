#include "commands_pvt.h"
#include "oiio_module_pvt.h"

#include <fpc/exr_reader.h>

#include <algorithm>

FPC_NAMESPACE_BEGIN
namespace oiio {

namespace {

/// Rows of sample counts read at a time from a file.
constexpr int k_count_rows = 256;

/// The samples per pixel: from the file's counts alone for an input not read yet (no sample is
/// decoded), else from the image in memory.
SampleCounts sample_counts(StackImage& image, int threads)
{
    SampleCounts counts;
    counts.name = image.label();
    if (image.kind() == StackImage::Kind::DeepFile) {
        DeepExrReader reader = image.open_reader(threads);
        const Box2i& window = reader.info().data_window;
        counts.data_window = window;
        counts.display_window = reader.info().display_window;
        counts.counts.resize(size_t(window.area()));
        for (int y = window.ymin; y <= window.ymax; y += k_count_rows) {
            const int last = std::min(window.ymax, y + k_count_rows - 1);
            reader.read_sample_counts(
                y, last, counts.counts.data() + size_t(y - window.ymin) * size_t(window.width()));
        }
        return counts;
    }
    const DeepImage& deep = image.deep_samples(threads);
    counts.data_window = deep.data_window();
    counts.display_window = deep.display_window();
    counts.counts.resize(size_t(deep.pixel_count()));
    for (int64_t p = 0; p < deep.pixel_count(); ++p)
        counts.counts[size_t(p)] = deep.samples_in_pixel(p);
    return counts;
}

} // namespace

void write_heatmap(StackImage& image, const Command& command, int threads)
{
    const std::string max = command.modifier("max", "0");
    oiio_output_module().write_heatmap(command.args[0], sample_counts(image, threads),
                                       uint32_t(parse_count("--heatmap:max", max, 1 << 30)));
}

void write_histogram(StackImage& image, const Command& command, int threads)
{
    oiio_output_module().write_histogram(command.args[0], sample_counts(image, threads));
}

} // namespace oiio
FPC_NAMESPACE_END
