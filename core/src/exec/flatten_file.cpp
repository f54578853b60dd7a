// Streams a deep EXR part through flatten band by band: memory is bounded by the band budget,
// and the next band decodes while the current one is flattened.
#include "flatten_layout_pvt.h"

#include <fpc/band_plan.h>
#include <fpc/error.h>
#include <fpc/exr_reader.h>
#include <fpc/flatten_file.h>
#include <fpc/validate.h>

#include <future>
#include <string>
#include <vector>

FPC_NAMESPACE_BEGIN
namespace {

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
    result.image =
        make_flat_image(info.data_window, info.display_window, info.channels, options.flatten);
    result.header = info.header;
    result.backend = flatten_backend(options.flatten, exec.backend);
    const Exec band_exec{result.backend, exec.threads};

    try {
        // Reject a file without alpha before decoding any pixel.
        detail::make_flatten_layout(DeepImage(Box2i{}, Box2i{}, info.channels), result.image,
                                    options.flatten);
        const std::vector<RowBand> bands = plan_bands(reader, options.band_samples);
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
            DeepImage& band = buffers[b % 2];
            if (options.validate) {
                const InvalidReport fixed = apply_invalid_policy(band, options.invalid, label);
                result.invalid.values_clamped += fixed.values_clamped;
                result.invalid.samples_dropped += fixed.samples_dropped;
            }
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
