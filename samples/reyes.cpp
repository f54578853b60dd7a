#include "reyes.h"

#include "raster.h"
#include "rng.h"
#include "vec3.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <vector>

namespace fpc_samples {

namespace {

constexpr double kPi = 3.141592653589793;
constexpr double kNear = 0.05;
constexpr int kTuft = 32; ///< blades per tuft

/// A bicubic Bezier patch: control points p[v][u], u across the blade, v from root to tip.
struct Patch {
    std::array<std::array<Vec3, 4>, 4> p;
};

/// Cubic Bernstein weights at t, and their derivatives.
void bernstein(double t, double b[4], double db[4])
{
    const double s = 1.0 - t;
    b[0] = s * s * s;
    b[1] = 3.0 * t * s * s;
    b[2] = 3.0 * t * t * s;
    b[3] = t * t * t;
    db[0] = -3.0 * s * s;
    db[1] = 3.0 * s * s - 6.0 * t * s;
    db[2] = 6.0 * t * s - 3.0 * t * t;
    db[3] = 3.0 * t * t;
}

/// Point and normal of the patch at (u, v).
void evaluate(const Patch& patch, double u, double v, Vec3& point, Vec3& normal)
{
    double bu[4], dbu[4], bv[4], dbv[4];
    bernstein(u, bu, dbu);
    bernstein(v, bv, dbv);
    Vec3 du, dv;
    point = {};
    for (int j = 0; j < 4; ++j)
        for (int i = 0; i < 4; ++i) {
            point += (bu[i] * bv[j]) * patch.p[j][i];
            du += (dbu[i] * bv[j]) * patch.p[j][i];
            dv += (bu[i] * dbv[j]) * patch.p[j][i];
        }
    const Vec3 n = cross(du, dv);
    normal = length(n) > 0.0 ? normalized(n) : Vec3{0.0, 0.0, 1.0};
}

/// One blade: its patch, colours at root and tip, and opacity.
struct Blade {
    Patch patch;
    Vec3 root_colour;
    Vec3 tip_colour;
    double alpha = 0.7;
};

Blade make_blade(uint64_t seed, int index, double wind)
{
    // Blades grow in tufts of kTuft around a tuft centre.
    Rng tuft = stream_rng(seed, 4, uint64_t(index / kTuft));
    const Vec3 centre_of_tuft{tuft.uniform(-2.0, 2.0), 0.0, tuft.uniform(-3.0, 1.6)};
    Rng rng = stream_rng(seed, 5, uint64_t(index));
    const double spread = rng.uniform(0.0, 0.04), around = rng.uniform(0.0, 2.0 * kPi);
    const Vec3 root =
        centre_of_tuft + Vec3{spread * std::cos(around), 0.0, spread * std::sin(around)};
    const double height = rng.uniform(0.25, 0.6);
    const double width = rng.uniform(0.015, 0.035);
    const double facing = rng.uniform(0.0, kPi);
    const Vec3 across{std::cos(facing), 0.0, std::sin(facing)};
    const Vec3 normal = cross(across, Vec3{0.0, 1.0, 0.0});
    // Bend: mostly along the wind, partly random; the tip sinks as the blade bends.
    const double lean_angle = 0.3 + 0.8 * (rng.uniform() - 0.5);
    const double bend = wind * height * rng.uniform(0.3, 1.0);
    const Vec3 lean = bend * Vec3{std::cos(lean_angle), 0.0, std::sin(lean_angle)};
    const double tip_height = height * (1.0 - 0.35 * bend / height * bend / height);
    const Vec3 centre[4] = {root, root + Vec3{0.0, 0.4 * height, 0.0},
                            root + Vec3{0.0, 0.8 * tip_height, 0.0} + 0.45 * lean,
                            root + Vec3{0.0, tip_height, 0.0} + lean};
    const double taper[4] = {1.0, 0.85, 0.55, 0.05};
    const double offsets[4] = {-0.5, -1.0 / 6.0, 1.0 / 6.0, 0.5};
    Blade blade;
    for (int j = 0; j < 4; ++j)
        for (int i = 0; i < 4; ++i) {
            const double w = width * taper[j];
            const double cup = (i == 1 || i == 2) ? 0.3 * w : 0.0;
            blade.patch.p[j][i] = centre[j] + (offsets[i] * w) * across + cup * normal;
        }
    const double tint = rng.uniform();
    blade.root_colour = lerp(Vec3{0.08, 0.2, 0.04}, Vec3{0.2, 0.22, 0.06}, tint);
    blade.tip_colour = lerp(Vec3{0.45, 0.75, 0.2}, Vec3{0.75, 0.78, 0.35}, tint);
    blade.alpha = rng.uniform(0.45, 0.85);
    return blade;
}

/// The camera: perspective, looking slightly down across the field.
struct Camera {
    Vec3 eye{0.0, 0.45, 3.0};
    Vec3 forward, right, up;
    double focal = 0.0; ///< subpixels
    double cx = 0.0, cy = 0.0;

    Camera(int width, int height)
    {
        forward = normalized(Vec3{0.0, 0.2, 0.0} - eye);
        right = normalized(cross(forward, Vec3{0.0, 1.0, 0.0}));
        up = cross(right, forward);
        focal = 0.5 * height / std::tan(0.5 * 40.0 * kPi / 180.0);
        cx = 0.5 * width;
        cy = 0.5 * height;
    }
    /// Screen position (subpixels) and depth of a world point.
    ScreenPoint project(const Vec3& p, double& depth) const
    {
        const Vec3 rel = p - eye;
        depth = dot(rel, forward);
        return {cx + focal * dot(rel, right) / depth, cy - focal * dot(rel, up) / depth};
    }
};

/// A shaded grid vertex on the screen.
struct GridVertex {
    ScreenPoint screen;
    double depth = 0.0;
    Vec3 colour;
    double alpha = 0.0;
};

/// Samples of one micropolygon triangle: every subpixel whose jittered sample it covers.
void sample_triangle(const GridVertex& a, const GridVertex& b, const GridVertex& c,
                     const std::vector<ScreenPoint>& jitter, FragmentBuffer& buffer)
{
    const TriangleCoverage coverage(a.screen, b.screen, c.screen);
    if (coverage.empty())
        return;
    const int width = buffer.width();
    const int x0 = std::max(0, int(std::floor(coverage.xmin())) - 1);
    const int x1 = std::min(width - 1, int(std::ceil(coverage.xmax())));
    const int y0 = std::max(0, int(std::floor(coverage.ymin())) - 1);
    const int y1 = std::min(buffer.height() - 1, int(std::ceil(coverage.ymax())));
    for (int y = y0; y <= y1; ++y)
        for (int x = x0; x <= x1; ++x) {
            const ScreenPoint& j = jitter[size_t(y) * size_t(width) + size_t(x)];
            double w[3];
            if (!coverage.covers({x + j.x, y + j.y}, w))
                continue;
            const double depth = w[0] * a.depth + w[1] * b.depth + w[2] * c.depth;
            const Vec3 colour = w[0] * a.colour + w[1] * b.colour + w[2] * c.colour;
            const double alpha = w[0] * a.alpha + w[1] * b.alpha + w[2] * c.alpha;
            if (depth > kNear && alpha > 0.0)
                buffer.add_point(x, y, depth, colour, std::min(alpha, 1.0));
        }
}

/// Longest screen length of the patch's control polygon along u (across) and v (along).
void screen_extent(const std::array<std::array<ScreenPoint, 4>, 4>& s, double& across,
                   double& along)
{
    across = along = 0.0;
    const auto distance = [](const ScreenPoint& a, const ScreenPoint& b) {
        return std::hypot(a.x - b.x, a.y - b.y);
    };
    for (int k = 0; k < 4; ++k) {
        double u = 0.0, v = 0.0;
        for (int m = 0; m < 3; ++m) {
            u += distance(s[k][m], s[k][m + 1]);
            v += distance(s[m][k], s[m + 1][k]);
        }
        across = std::max(across, u);
        along = std::max(along, v);
    }
}

} // namespace

const char* ReyesScene::summary() const
{
    return "The paper's Reyes-style renderer (section 4.1, Table 1): grass blades as bicubic\n"
           "Bezier patches, diced into micropolygons about --shading-rate pixels across, shaded "
           "at\n"
           "the grid vertices and sampled at one jittered position per subpixel. The deep image\n"
           "holds the subpixels (--supersample times the frame on each axis) for a filtered\n"
           "flatten to the frame; --filtered-beauty is the beauty box-filtered to the frame. The\n"
           "defaults give about 0.9M fragments and a deepest subpixel of 45 (the paper:\n"
           "0.88M, ~40).";
}

void ReyesScene::add_options(OptionParser& parser)
{
    parser.add_int("--blades", "N", &blades, 1, 10000000, "grass blades");
    parser.add_int("--supersample", "K", &supersample, 1, 16,
                   "subpixels per pixel along each axis");
    parser.add_double("--shading-rate", "R", &shading_rate, 0.05, 16.0,
                      "micropolygon size in pixels");
    parser.add_double("--wind", "W", &wind, 0.0, 1.0, "blade bend, fraction of the height");
}

FragmentBuffer ReyesScene::render(const Frame& frame) const
{
    const int width = frame.width * supersample;
    const int height = frame.height * supersample;
    FragmentBuffer buffer(width, height);
    const Camera camera(width, height);
    const Vec3 light = normalized(Vec3{-0.4, 0.8, 0.5});
    const double rate = shading_rate * supersample; // micropolygon size in subpixels

    // One stochastic sample position per subpixel, the same for every blade.
    std::vector<ScreenPoint> jitter(size_t(width) * size_t(height));
    Rng jitter_rng = stream_rng(frame.seed, 6);
    for (ScreenPoint& j : jitter)
        j = {jitter_rng.uniform(), jitter_rng.uniform()};

    std::vector<GridVertex> grid;
    for (int b = 0; b < blades; ++b) {
        const Blade blade = make_blade(frame.seed, b, wind);
        // Bound: skip blades behind the camera or off screen; dice the rest.
        std::array<std::array<ScreenPoint, 4>, 4> s;
        bool in_front = true;
        double xmin = 1e30, xmax = -1e30, ymin = 1e30, ymax = -1e30;
        for (int j = 0; j < 4; ++j)
            for (int i = 0; i < 4; ++i) {
                double depth;
                s[j][i] = camera.project(blade.patch.p[j][i], depth);
                in_front = in_front && depth > kNear;
                xmin = std::min(xmin, s[j][i].x);
                xmax = std::max(xmax, s[j][i].x);
                ymin = std::min(ymin, s[j][i].y);
                ymax = std::max(ymax, s[j][i].y);
            }
        if (!in_front || xmax < 0.0 || ymax < 0.0 || xmin > width || ymin > height)
            continue;
        double across, along;
        screen_extent(s, across, along);
        const int nu = std::clamp(int(std::ceil(across / rate)), 1, 64);
        const int nv = std::clamp(int(std::ceil(along / rate)), 1, 1024);
        // Dice and shade the grid's vertices.
        grid.resize(size_t(nu + 1) * size_t(nv + 1));
        for (int j = 0; j <= nv; ++j)
            for (int i = 0; i <= nu; ++i) {
                const double u = double(i) / nu, v = double(j) / nv;
                Vec3 point, normal;
                evaluate(blade.patch, u, v, point, normal);
                GridVertex& g = grid[size_t(j) * size_t(nu + 1) + size_t(i)];
                g.screen = camera.project(point, g.depth);
                const double lit = 0.3 + 0.7 * std::fabs(dot(normal, light));
                g.colour = lit * lerp(blade.root_colour, blade.tip_colour, v);
                g.alpha = blade.alpha * (1.0 - 0.3 * v);
            }
        // Sample each micropolygon as two triangles.
        for (int j = 0; j < nv; ++j)
            for (int i = 0; i < nu; ++i) {
                const GridVertex& g00 = grid[size_t(j) * size_t(nu + 1) + size_t(i)];
                const GridVertex& g10 = grid[size_t(j) * size_t(nu + 1) + size_t(i + 1)];
                const GridVertex& g01 = grid[size_t(j + 1) * size_t(nu + 1) + size_t(i)];
                const GridVertex& g11 = grid[size_t(j + 1) * size_t(nu + 1) + size_t(i + 1)];
                sample_triangle(g00, g10, g11, jitter, buffer);
                sample_triangle(g00, g11, g01, jitter, buffer);
            }
    }
    return buffer;
}

} // namespace fpc_samples
