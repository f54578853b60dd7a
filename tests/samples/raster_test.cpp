// TriangleCoverage (samples/raster.h): a mesh without gaps covers every sample point exactly
// once, edges and vertices included (the top-left rule), whatever the triangles' winding.
#include "raster.h"
#include "rng.h"

#include <gtest/gtest.h>

#include <vector>

namespace {

using fpc_samples::ScreenPoint;
using fpc_samples::TriangleCoverage;

/// Counts, for every point of a grid with spacing 0.25 over [0, 8]^2, how many triangles of a
/// triangulated 8 x 8 square cover it. Vertices are jittered but shared, and lie on the sample
/// grid where `on_grid` (so many samples fall exactly on edges and vertices).
std::vector<int> coverage_counts(bool on_grid, bool flip_odd, uint64_t seed)
{
    fpc_samples::Rng rng(seed);
    const int n = 8;
    std::vector<ScreenPoint> v((n + 1) * (n + 1));
    for (int y = 0; y <= n; ++y)
        for (int x = 0; x <= n; ++x) {
            const bool border = x == 0 || y == 0 || x == n || y == n;
            double jx = 0.0, jy = 0.0;
            if (!border) {
                jx = on_grid ? 0.25 * (int(rng.below(3)) - 1) : rng.uniform(-0.3, 0.3);
                jy = on_grid ? 0.25 * (int(rng.below(3)) - 1) : rng.uniform(-0.3, 0.3);
            }
            v[y * (n + 1) + x] = {x + jx, y + jy};
        }
    std::vector<TriangleCoverage> triangles;
    for (int y = 0; y < n; ++y)
        for (int x = 0; x < n; ++x) {
            const ScreenPoint& a = v[y * (n + 1) + x];
            const ScreenPoint& b = v[y * (n + 1) + x + 1];
            const ScreenPoint& c = v[(y + 1) * (n + 1) + x + 1];
            const ScreenPoint& d = v[(y + 1) * (n + 1) + x];
            const bool flip = flip_odd && (x + y) % 2 == 1;
            triangles.emplace_back(a, flip ? c : b, flip ? b : c);
            triangles.emplace_back(a, flip ? d : c, flip ? c : d);
        }
    // Interior sample points only: the square's own outer edges belong to its neighbours.
    std::vector<int> counts;
    for (int sy = 1; sy < 4 * n; ++sy)
        for (int sx = 1; sx < 4 * n; ++sx) {
            int hits = 0;
            double w[3];
            for (const TriangleCoverage& t : triangles)
                hits += t.covers({0.25 * sx, 0.25 * sy}, w);
            counts.push_back(hits);
        }
    return counts;
}

TEST(TriangleCoverage, MeshCoversEverySampleOnce)
{
    for (bool on_grid : {false, true})
        for (bool flip : {false, true})
            for (uint64_t seed : {1u, 2u, 3u}) {
                const std::vector<int> counts = coverage_counts(on_grid, flip, seed);
                for (size_t i = 0; i < counts.size(); ++i)
                    ASSERT_EQ(counts[i], 1) << "sample " << i << " on_grid " << on_grid << " flip "
                                            << flip << " seed " << seed;
            }
}

TEST(TriangleCoverage, BarycentricWeights)
{
    // Triangle (0,0) (4,0) (0,4): the point (1,2) is 1/4 of the way to the second vertex and
    // 2/4 to the third, so its weights are (1/4, 1/4, 2/4), in the order given, for either
    // winding.
    double w[3];
    ASSERT_TRUE(TriangleCoverage({0, 0}, {4, 0}, {0, 4}).covers({1, 2}, w));
    EXPECT_DOUBLE_EQ(w[0], 0.25);
    EXPECT_DOUBLE_EQ(w[1], 0.25);
    EXPECT_DOUBLE_EQ(w[2], 0.5);
    ASSERT_TRUE(TriangleCoverage({0, 0}, {0, 4}, {4, 0}).covers({1, 2}, w));
    EXPECT_DOUBLE_EQ(w[0], 0.25);
    EXPECT_DOUBLE_EQ(w[1], 0.5);
    EXPECT_DOUBLE_EQ(w[2], 0.25);
    EXPECT_FALSE(TriangleCoverage({0, 0}, {4, 0}, {0, 4}).covers({3, 3}, w));
    EXPECT_TRUE(TriangleCoverage({0, 0}, {4, 0}, {8, 0}).empty());
}

} // namespace
