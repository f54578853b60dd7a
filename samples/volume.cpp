#include "volume.h"

#include "noise.h"

#include <algorithm>
#include <cmath>

namespace fpc_samples {

namespace {

constexpr double kPi = 3.141592653589793;
constexpr double kViewSize = 2.6;     ///< world units across the shorter image side; cube is 2
constexpr double kCameraDistance = 5; ///< image plane to the cube's centre
constexpr double kMinAlpha = 1.0 / 1024.0;

/// Density (0..255) of the head at q in [-1, 1]^3 (x right, y up, the face towards -z).
double head_density(const Vec3& q, const ValueNoise& noise)
{
    const double wobble = 0.04 * (noise.fractal(3.0 * q, 2) - 0.5);
    const double r = std::sqrt((q.x / 0.8) * (q.x / 0.8) + (q.y / 0.92) * (q.y / 0.92) +
                               (q.z / 0.99) * (q.z / 0.99)) +
                     wobble;
    const bool socket =
        std::min(length(q - Vec3{0.32, 0.1, -0.8}), length(q - Vec3{-0.32, 0.1, -0.8})) < 0.2;
    if (r < 0.76) // brain: soft, with folds
        return 45.0 + 50.0 * noise.fractal(6.0 * q + Vec3{5.0, 0.0, 0.0}, 3);
    if (r < 0.9) // skull
        return socket ? 0.0 : 170.0 + 80.0 * noise.fractal(9.0 * q, 2);
    if (r < 0.95) // fat and skin
        return socket ? 0.0 : 30.0 + 20.0 * noise(12.0 * q);
    const double neck = std::hypot(q.x / 0.3, (q.z - 0.1) / 0.3);
    if (q.y < -0.5 && neck < 1.0) // neck, spine inside
        return std::hypot(q.x, q.z - 0.18) < 0.09 ? 210.0 : 50.0;
    return 0.0;
}

/// Colour and extinction per world unit of a density, the transfer function of a CT viewer:
/// air invisible, soft tissue a faint red, bone bright and dense.
struct Medium {
    Vec3 colour;
    double extinction = 0.0;
};

Medium transfer(double density, double scale)
{
    if (density < 20.0)
        return {};
    if (density < 120.0)
        return {Vec3{0.85, 0.45, 0.38}, scale * 0.25 * density / 120.0};
    const double bone = (density - 120.0) / 135.0;
    return {lerp(Vec3{0.95, 0.85, 0.7}, Vec3{1.0, 1.0, 0.97}, bone), scale * (1.5 + 12.0 * bone)};
}

/// Trilinear lookup of the grid at p in [-1, 1]^3.
double sample_grid(const std::vector<uint8_t>& grid, int n, const Vec3& p)
{
    const auto coordinate = [n](double w) {
        return std::clamp((w + 1.0) * 0.5 * n - 0.5, 0.0, double(n - 1));
    };
    const double u = coordinate(p.x), v = coordinate(p.y), w = coordinate(p.z);
    const int x0 = std::min(int(u), n - 2);
    const int y0 = std::min(int(v), n - 2);
    const int z0 = std::min(int(w), n - 2);
    const int x1 = std::min(x0 + 1, n - 1), y1 = std::min(y0 + 1, n - 1),
              z1 = std::min(z0 + 1, n - 1);
    const double fx = u - x0, fy = v - y0, fz = w - z0;
    const auto at = [&](int x, int y, int z) {
        return double(grid[(size_t(z) * size_t(n) + size_t(y)) * size_t(n) + size_t(x)]);
    };
    const auto row = [&](int y, int z) {
        return at(x0, y, z) + fx * (at(x1, y, z) - at(x0, y, z));
    };
    const double near = row(y0, z0) + fy * (row(y1, z0) - row(y0, z0));
    const double far = row(y0, z1) + fy * (row(y1, z1) - row(y0, z1));
    return near + fz * (far - near);
}

/// Lighting of a voxel from the density gradient (a surface normal where density changes fast):
/// 1 inside uniform regions, darker where a surface turns away from the light.
double shading(const std::vector<uint8_t>& grid, int n, const Vec3& p)
{
    const double d = 2.0 / n;
    const Vec3 gradient{
        sample_grid(grid, n, p + Vec3{d, 0.0, 0.0}) - sample_grid(grid, n, p - Vec3{d, 0.0, 0.0}),
        sample_grid(grid, n, p + Vec3{0.0, d, 0.0}) - sample_grid(grid, n, p - Vec3{0.0, d, 0.0}),
        sample_grid(grid, n, p + Vec3{0.0, 0.0, d}) - sample_grid(grid, n, p - Vec3{0.0, 0.0, d})};
    const double magnitude = length(gradient);
    if (magnitude < 20.0)
        return 1.0;
    const Vec3 light = normalized(Vec3{0.5, 0.7, -0.5});
    return 0.3 + 0.7 * std::fabs(dot(gradient, light)) / magnitude;
}

double component(const Vec3& v, int axis)
{
    return axis == 0 ? v.x : axis == 1 ? v.y : v.z;
}

} // namespace

std::vector<uint8_t> make_head_density(int voxels, uint64_t seed)
{
    const ValueNoise noise(seed);
    const size_t n = size_t(voxels);
    std::vector<uint8_t> grid(n * n * n);
    const double h = 2.0 / voxels;
    for (size_t z = 0; z < n; ++z)
        for (size_t y = 0; y < n; ++y)
            for (size_t x = 0; x < n; ++x) {
                const Vec3 q{-1.0 + (double(x) + 0.5) * h, -1.0 + (double(y) + 0.5) * h,
                             -1.0 + (double(z) + 0.5) * h};
                grid[(z * n + y) * n + x] =
                    uint8_t(std::clamp(std::lround(head_density(q, noise)), 0L, 255L));
            }
    return grid;
}

const char* VolumeScene::summary() const
{
    return "The paper's volume renderer (section 4.1, Table 1): a procedural head (skin, skull,\n"
           "brain, neck) on a voxels^3 grid of 8-bit densities, standing in for the CT skull,\n"
           "rendered orthographically by major-axis slicing: one slice per voxel layer across the\n"
           "axis closest to the view, a fragment wherever a ray crosses visible density, made "
           "back\n"
           "to front as a slicer draws them. --samples points gives point fragments at the slices\n"
           "(the paper); slabs gives volume samples from one voxel face to the next (Z to ZBack).\n"
           "The defaults give about 2.7M fragments and a deepest pixel of 223 (the paper: 2.8M, "
           "256).";
}

void VolumeScene::add_options(OptionParser& parser)
{
    parser.add_int("--voxels", "N", &voxels, 2, 1024, "grid size along each axis");
    parser.add_double("--yaw", "DEG", &yaw, -360.0, 360.0, "camera turn about the vertical axis");
    parser.add_double("--pitch", "DEG", &pitch, -89.0, 89.0, "camera tilt");
    parser.add_double("--density", "S", &density, 1e-3, 1e3, "opacity scale");
    parser.add_choice("--samples", &samples, {"points", "slabs"},
                      "point fragments at the slices, or volume samples over the slabs");
}

FragmentBuffer VolumeScene::render(const Frame& frame) const
{
    const std::vector<uint8_t> grid = make_head_density(voxels, frame.seed);
    const double y = yaw * kPi / 180.0, p = pitch * kPi / 180.0;
    const Vec3 forward{std::sin(y) * std::cos(p), std::sin(p), std::cos(y) * std::cos(p)};
    const Vec3 right{std::cos(y), 0.0, -std::sin(y)};
    const Vec3 up = cross(forward, right);
    // The slicing axis: the one closest to the view direction.
    int axis = 0;
    for (int a = 1; a < 3; ++a)
        if (std::fabs(component(forward, a)) > std::fabs(component(forward, axis)))
            axis = a;
    const double f_axis = component(forward, axis);
    const double h = 2.0 / voxels;
    const double scale = std::min(frame.width, frame.height) / kViewSize;
    const bool slabs = samples == "slabs";

    FragmentBuffer buffer(frame.width, frame.height);
    std::vector<Vec3> origins(size_t(frame.width) * size_t(frame.height));
    for (int py = 0; py < frame.height; ++py)
        for (int px = 0; px < frame.width; ++px)
            origins[size_t(py) * size_t(frame.width) + size_t(px)] =
                ((px + 0.5 - 0.5 * frame.width) / scale) * right +
                ((0.5 * frame.height - py - 0.5) / scale) * up - kCameraDistance * forward;
    // Depth along a ray to voxel face j (slice k lies between faces k and k + 1): one function,
    // so that a slab's ZBack and the next slab's Z are the same float.
    const auto face_depth = [&](const Vec3& origin, int j) {
        return (-1.0 + j * h - component(origin, axis)) / f_axis;
    };
    for (int step = 0; step < voxels; ++step) {
        const int k = f_axis > 0.0 ? voxels - 1 - step : step; // back to front
        for (int py = 0; py < frame.height; ++py)
            for (int px = 0; px < frame.width; ++px) {
                const Vec3& origin = origins[size_t(py) * size_t(frame.width) + size_t(px)];
                const double t0 = float(face_depth(origin, k));
                const double t1 = float(face_depth(origin, k + 1));
                const double t = 0.5 * (t0 + t1);
                const Vec3 point = origin + t * forward;
                if (std::fabs(point.x) > 1.0 || std::fabs(point.y) > 1.0 ||
                    std::fabs(point.z) > 1.0)
                    continue;
                const Medium m = transfer(sample_grid(grid, voxels, point), density);
                const double alpha = -std::expm1(-m.extinction * std::fabs(t1 - t0));
                if (alpha < kMinAlpha)
                    continue;
                const Vec3 colour = shading(grid, voxels, point) * m.colour;
                if (slabs)
                    buffer.add(px, py, std::min(t0, t1), std::max(t0, t1), colour, alpha);
                else
                    buffer.add_point(px, py, t, colour, alpha);
            }
    }
    return buffer;
}

} // namespace fpc_samples
