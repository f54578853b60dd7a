// Band planning: bands tile the data window in whole chunks and keep to the sample budget.
#include "test_support.h"

#include <fpc/band_plan.h>
#include <fpc/exr_reader.h>

#include <gtest/gtest.h>

#include <string>
#include <vector>

using namespace fpc;

namespace {

uint64_t samples_in_rows(DeepExrReader& reader, int y0, int y1)
{
    std::vector<uint32_t> counts(size_t(reader.info().data_window.width()) * size_t(y1 - y0 + 1));
    reader.read_sample_counts(y0, y1, counts.data());
    uint64_t total = 0;
    for (uint32_t c : counts)
        total += c;
    return total;
}

void expect_plan_holds(const std::string& file, uint64_t budget)
{
    DeepExrReader reader(fpc_test::data_path("deep/" + file));
    const ExrPartInfo& info = reader.info();
    const std::vector<RowBand> bands = plan_bands(reader, budget);
    ASSERT_FALSE(bands.empty()) << file;
    EXPECT_EQ(bands.front().y0, info.data_window.ymin) << file;
    EXPECT_EQ(bands.back().y1, info.data_window.ymax) << file;
    for (size_t b = 0; b < bands.size(); ++b) {
        const RowBand& band = bands[b];
        if (b > 0) {
            EXPECT_EQ(band.y0, bands[b - 1].y1 + 1) << file << " band " << b;
        }
        EXPECT_EQ((band.y0 - info.data_window.ymin) % info.rows_per_chunk, 0) << file;
        const bool one_chunk = band.y1 - band.y0 + 1 <= info.rows_per_chunk;
        if (!one_chunk) {
            EXPECT_LE(samples_in_rows(reader, band.y0, band.y1), budget)
                << file << " band " << b << " rows " << band.y0 << "-" << band.y1;
        }
    }
}

} // namespace

TEST(BandPlan, ScanlineBandsTileTheWindowWithinBudget)
{
    expect_plan_holds("Balls_LowResLeftView.exr", 4096);
    expect_plan_holds("representativeDeepImage.exr", 10000);
}

TEST(BandPlan, TiledBandsAreWholeTileRows)
{
    expect_plan_holds("deepalpha_tiled.exr", 2000);
}

TEST(BandPlan, LargeBudgetGivesOneBand)
{
    DeepExrReader reader(fpc_test::data_path("deep/11.deep.exr"));
    const std::vector<RowBand> bands = plan_bands(reader, uint64_t(1) << 40);
    ASSERT_EQ(bands.size(), 1u);
    EXPECT_EQ(bands[0].y0, reader.info().data_window.ymin);
    EXPECT_EQ(bands[0].y1, reader.info().data_window.ymax);
}
