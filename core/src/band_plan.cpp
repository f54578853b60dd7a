#include <fpc/band_plan.h>

#include <algorithm>

FPC_NAMESPACE_BEGIN

std::vector<RowBand> plan_bands(DeepExrReader& reader, uint64_t budget)
{
    const ExrPartInfo& info = reader.info();
    const Box2i& w = info.data_window;
    const int step = std::max(1, info.rows_per_chunk);
    std::vector<uint32_t> counts;
    std::vector<RowBand> bands;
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

FPC_NAMESPACE_END
