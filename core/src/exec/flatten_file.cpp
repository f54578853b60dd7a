// Streams a deep EXR part through flatten band by band: memory is bounded by the band budget,
// and the next band decodes while the current one is flattened.
#include "flatten_layout_pvt.h"

#include <fpc/error.h>
#include <fpc/exr_reader.h>
#include <fpc/flatten_file.h>
#include <fpc/validate.h>

#include <future>
#include <string>
#include <vector>

FPC_NAMESPACE_BEGIN
namespace {

/// Inclusive rows of one band.
struct Band {
    int y0;
    int y1;
};

/// Cuts the part into bands of whole chunks holding about `budget` samples each.
std::vector<Band> plan_bands(DeepExrReader& reader, uint64_t budget)
{
    const ExrPartInfo& info = reader.info();
    const Box2i& w = info.data_window;
    const int step = std::max(1, info.rows_per_chunk);
    std::vector<uint32_t> counts;
    std::vector<Band> bands;
    uint64_t in_band = 0;
    for (int y = w.ymin; y <= w.ymax; y += step) {
        const int y1 = std::min(w.ymax, y + step - 1);
        counts.resize(size_t(w.width()) * size_t(y1 - y + 1));
        reader.read_sample_counts(y, y1, counts.data());
        uint64_t chunk = 0;
        for (uint32_t c : counts)
            chunk += c;
        if (bands.empty() || (in_band > 0 && in_band + chunk > budget)) {
            bands.push_back({y, y1});
            in_band = 0;
        }
        bands.back().y1 = y1;
        in_band += chunk;
    }
    return bands;
}

std::string part_label(const std::string& path, const ExrPartInfo& info)
{
    std::string label = "\"" + path + "\" part " + std::to_string(info.index);
    if (!info.name.empty())
        label += " (\"" + info.name + "\")";
    return label;
}

DeepExrReader open_reader(const std::string& path, const FlattenFileOptions& options,
                          const Exec& exec)
{
    if (!options.part_name.empty())
        return DeepExrReader(path, options.part_name, exec.threads);
    return DeepExrReader(path, options.part, exec.threads);
}

} // namespace

FlattenFileResult flatten_exr_file(const std::string& path, const FlattenFileOptions& options,
                                   const Exec& exec)
{
    DeepExrReader reader = open_reader(path, options, exec);
    const ExrPartInfo& info = reader.info();
    const std::string label = part_label(path, info);

    FlattenFileResult result;
    result.image = make_flat_image(info.data_window, info.display_window, info.channels);
    result.header = info.header;
    result.backend = resolve_backend(exec.backend);
    const Exec band_exec{result.backend, exec.threads};

    try {
        // Reject a file without alpha before decoding any pixel.
        detail::make_flatten_layout(DeepImage(Box2i{}, Box2i{}, info.channels), result.image);
        const std::vector<Band> bands = plan_bands(reader, options.band_samples);
        result.bands = int(bands.size());
        // Two band images, alternating: band b + 1 decodes into one while band b, in the other,
        // is validated and flattened. Both keep their memory from band to band.
        DeepImage buffers[2];
        const auto read_band = [&](size_t b) {
            return std::async(std::launch::async, [&, b] {
                reader.read_rows(bands[b].y0, bands[b].y1, buffers[b % 2]);
            });
        };
        std::future<void> next;
        if (!bands.empty())
            next = read_band(0);
        for (size_t b = 0; b < bands.size(); ++b) {
            next.get();
            if (b + 1 < bands.size())
                next = read_band(b + 1);
            const DeepImage& band = buffers[b % 2];
            if (options.validate)
                validate_samples(band);
            flatten(result.image, band, options.flatten, band_exec);
            if (options.progress)
                options.progress(bands[b].y1 - info.data_window.ymin + 1,
                                 info.data_window.height());
        }
    } catch (const Error& e) {
        const std::string message = e.what();
        if (message.rfind("\"" + path + "\"", 0) == 0)
            throw;
        throw Error(e.code(), label + ": " + message);
    }
    return result;
}

FPC_NAMESPACE_END
