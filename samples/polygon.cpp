#include "polygon.h"

#include "raster.h"
#include "rng.h"

#include <algorithm>
#include <array>
#include <cmath>

namespace fpc_samples {

namespace {

constexpr double kPi = 3.141592653589793;

/// A placement: origin and three axes (not necessarily unit: they scale).
struct Placement {
    Vec3 origin;
    Vec3 x{1.0, 0.0, 0.0};
    Vec3 y{0.0, 1.0, 0.0};
    Vec3 z{0.0, 0.0, 1.0};

    Vec3 operator()(const Vec3& p) const { return origin + p.x * x + p.y * y + p.z * z; }
};

/// A placement at `origin` turned by `angle` radians about the vertical axis.
Placement turned(const Vec3& origin, double angle)
{
    return {origin,
            {std::cos(angle), 0.0, -std::sin(angle)},
            {0.0, 1.0, 0.0},
            {std::sin(angle), 0.0, std::cos(angle)}};
}

/// A placement whose y axis runs from `from` to `to` (a limb).
Placement along(const Vec3& from, const Vec3& to)
{
    const Vec3 axis = to - from;
    const Vec3 dir = normalized(axis);
    const Vec3 helper = std::fabs(dir.y) < 0.9 ? Vec3{0.0, 1.0, 0.0} : Vec3{1.0, 0.0, 0.0};
    const Vec3 x = normalized(cross(helper, dir));
    return {from, x, axis, cross(dir, x)};
}

class MeshBuilder {
public:
    /// A box of half extents `half` centred on the placement's origin.
    void box(const Placement& at, const Vec3& half, const Vec3& colour, double alpha)
    {
        std::array<Vec3, 8> c;
        for (int i = 0; i < 8; ++i)
            c[i] = at(
                {(i & 1 ? 1 : -1) * half.x, (i & 2 ? 1 : -1) * half.y, (i & 4 ? 1 : -1) * half.z});
        static const int faces[6][4] = {{0, 1, 3, 2}, {4, 6, 7, 5}, {0, 4, 5, 1},
                                        {2, 3, 7, 6}, {0, 2, 6, 4}, {1, 5, 7, 3}};
        for (const auto& f : faces)
            quad(c[f[0]], c[f[1]], c[f[2]], c[f[3]], colour, alpha);
    }

    /// A closed cylinder of `radius` along the placement's y axis from 0 to 1.
    void cylinder(const Placement& at, double radius, int segments, const Vec3& colour,
                  double alpha)
    {
        std::vector<Vec3> bottom(segments), top(segments);
        for (int i = 0; i < segments; ++i) {
            const double a = 2.0 * kPi * i / segments;
            const Vec3 offset =
                radius * (std::cos(a) * normalized(at.x) + std::sin(a) * normalized(at.z));
            bottom[i] = at.origin + offset;
            top[i] = at.origin + at.y + offset;
        }
        const Vec3 bottom_centre = at.origin, top_centre = at.origin + at.y;
        for (int i = 0; i < segments; ++i) {
            const int j = (i + 1) % segments;
            quad(bottom[i], bottom[j], top[j], top[i], colour, alpha);
            m_triangles.push_back({{bottom_centre, bottom[j], bottom[i]}, colour, alpha});
            m_triangles.push_back({{top_centre, top[i], top[j]}, colour, alpha});
        }
    }

    std::vector<Triangle> take() { return std::move(m_triangles); }

private:
    void quad(const Vec3& a, const Vec3& b, const Vec3& c, const Vec3& d, const Vec3& colour,
              double alpha)
    {
        m_triangles.push_back({{a, b, c}, colour, alpha});
        m_triangles.push_back({{a, c, d}, colour, alpha});
    }

    std::vector<Triangle> m_triangles;
};

const Vec3 kArmour{0.82, 0.84, 0.88};
const Vec3 kFrame{0.35, 0.37, 0.42};
const Vec3 kAccent{0.85, 0.2, 0.15};
const Vec3 kGlass{0.3, 0.7, 0.95};

void add_leg(MeshBuilder& m, double side, int segments)
{
    const Vec3 hip{0.32 * side, 1.85, 0.0}, knee{0.38 * side, 1.0, 0.18},
        ankle{0.36 * side, 0.2, -0.05};
    m.cylinder(along(hip, knee), 0.2, segments, kFrame, 0.35);
    m.box(turned(knee, 0.0), {0.2, 0.16, 0.22}, kAccent, 0.45);
    m.box(along(knee, ankle), {0.17, 0.5, 0.2}, kArmour, 0.3); // shin, centred half way down
    m.cylinder(along(knee, ankle), 0.12, segments, kFrame, 0.4);
    m.box(turned({ankle.x, 0.1, ankle.z + 0.1}, 0.0), {0.22, 0.1, 0.38}, kArmour, 0.4);
}

void add_arm(MeshBuilder& m, double side, int segments)
{
    const Vec3 shoulder{0.9 * side, 3.0, 0.0}, elbow{1.0 * side, 2.35, 0.1},
        wrist{1.05 * side, 1.9, 0.55};
    m.box(turned(shoulder + Vec3{0.05 * side, 0.08, 0.0}, 0.0), {0.32, 0.22, 0.34}, kArmour, 0.35);
    m.cylinder(along(shoulder, elbow), 0.14, segments, kFrame, 0.4);
    m.cylinder(along(elbow, wrist), 0.17, segments, kArmour, 0.3);
    m.box(turned(wrist, 0.0), {0.12, 0.12, 0.12}, kFrame, 0.5);
    if (side > 0) // a cannon on the right forearm
        m.cylinder(along(elbow + Vec3{0.2, 0.0, -0.2}, wrist + Vec3{0.2, 0.0, 0.7}), 0.08, segments,
                   kAccent, 0.45);
}

} // namespace

std::vector<Triangle> make_mech(int greebles, int segments, uint64_t seed)
{
    MeshBuilder m;
    m.box(turned({0.0, 1.95, 0.0}, 0.0), {0.45, 0.2, 0.3}, kFrame, 0.4);     // pelvis
    m.box(turned({0.0, 2.6, 0.0}, 0.0), {0.6, 0.5, 0.4}, kArmour, 0.3);      // torso
    m.box(turned({0.0, 2.7, 0.43}, 0.0), {0.45, 0.3, 0.06}, kAccent, 0.4);   // chest plate
    m.box(turned({0.0, 3.3, 0.08}, 0.0), {0.22, 0.17, 0.25}, kArmour, 0.35); // cockpit
    m.box(turned({0.0, 3.32, 0.3}, 0.0), {0.15, 0.06, 0.05}, kGlass, 0.5);   // visor
    m.box(turned({0.0, 2.7, -0.55}, 0.0), {0.45, 0.42, 0.16}, kFrame, 0.35); // backpack
    for (double side : {-1.0, 1.0}) {
        m.cylinder(along({0.22 * side, 2.5, -0.65}, {0.25 * side, 1.9, -0.85}), 0.13, segments,
                   kFrame, 0.4); // thrusters
        m.cylinder(along({0.15 * side, 3.45, 0.0}, {0.25 * side, 4.0, -0.1}), 0.02, 6, kAccent,
                   0.6); // antennae
        add_leg(m, side, segments);
        add_arm(m, side, segments);
    }
    // Greebles: small panels on the torso, backpack, shoulders, arms and legs.
    Rng rng = stream_rng(seed, 3);
    for (int i = 0; i < greebles; ++i) {
        const double u = rng.uniform(-1.0, 1.0), v = rng.uniform(-1.0, 1.0);
        const Vec3 half{rng.uniform(0.03, 0.1), rng.uniform(0.03, 0.1), rng.uniform(0.02, 0.05)};
        Vec3 at;
        const double side = u < 0 ? -1.0 : 1.0;
        switch (rng.below(7)) {
        case 0: at = {0.55 * u, 2.6 + 0.45 * v, 0.42}; break;                // torso front
        case 1: at = {0.55 * u, 2.6 + 0.45 * v, -0.42}; break;               // torso back
        case 2: at = {0.42 * u, 2.7 + 0.38 * v, -0.73}; break;               // backpack
        case 3: at = {0.37 * side, 0.6 + 0.35 * v, 0.25}; break;             // shins
        case 4: at = {0.95 * side + 0.2 * v, 3.32, 0.3 * (u - side)}; break; // shoulder tops
        case 5: at = {0.6 * side + 0.2 * v, 1.7 + 0.3 * u, 0.12}; break;     // hips and thighs
        default: at = {1.2 * side, 2.1 + 0.25 * v, 0.3 + 0.2 * u}; break;    // forearms
        }
        m.box(turned(at, 0.0), half, rng.uniform() < 0.3 ? kAccent : kFrame, rng.uniform(0.3, 0.6));
    }
    return m.take();
}

const char* PolygonScene::summary() const
{
    return "The paper's polygon rasterizer (section 4.1, Table 1): a procedural walking robot\n"
           "standing in for the AMD Mecha model, closed boxes and cylinders of semi-transparent,\n"
           "flat-shaded triangles, rasterized with a perspective camera at pixel centres "
           "(top-left\n"
           "rule: a mesh covers each pixel once per layer). The defaults give about 1.1M "
           "fragments\n"
           "and a deepest pixel of 34 (the paper: 1.1M, 34).";
}

void PolygonScene::add_options(OptionParser& parser)
{
    parser.add_int("--greebles", "N", &greebles, 0, 1000000, "small panels on the armour");
    parser.add_int("--segments", "N", &segments, 3, 1024, "sides of each cylinder");
    parser.add_double("--yaw", "DEG", &yaw, -360.0, 360.0, "camera orbit about the model");
    parser.add_double("--opacity", "S", &opacity, 1e-3, 1.0, "scales every part's alpha");
}

FragmentBuffer PolygonScene::render(const Frame& frame) const
{
    const std::vector<Triangle> mesh = make_mech(greebles, segments, frame.seed);
    const double a = yaw * kPi / 180.0;
    const Vec3 target{0.0, 2.0, 0.0};
    const Vec3 eye = target + Vec3{6.0 * std::sin(a), 0.9, 6.0 * std::cos(a)};
    const Vec3 forward = normalized(target - eye);
    const Vec3 right = normalized(cross(forward, Vec3{0.0, 1.0, 0.0}));
    const Vec3 up = cross(right, forward);
    const double focal = 0.5 * frame.height / std::tan(0.5 * 40.0 * kPi / 180.0);
    const Vec3 light = normalized(Vec3{0.4, 0.8, 0.6});

    FragmentBuffer buffer(frame.width, frame.height);
    for (const Triangle& t : mesh) {
        ScreenPoint screen[3];
        double depth[3];
        for (int i = 0; i < 3; ++i) {
            const Vec3 rel = t.v[i] - eye;
            depth[i] = dot(rel, forward);
            screen[i] = {0.5 * frame.width + focal * dot(rel, right) / depth[i],
                         0.5 * frame.height - focal * dot(rel, up) / depth[i]};
        }
        const TriangleCoverage coverage(screen[0], screen[1], screen[2]);
        if (coverage.empty())
            continue;
        // Flat shading, lit from both sides: the back faces show through the front ones.
        const Vec3 normal = normalized(cross(t.v[1] - t.v[0], t.v[2] - t.v[0]));
        const Vec3 colour = (0.35 + 0.65 * std::fabs(dot(normal, light))) * t.colour;
        const double alpha = std::min(1.0, t.alpha * opacity);
        const int x0 = std::max(0, int(std::floor(coverage.xmin())));
        const int x1 = std::min(frame.width - 1, int(std::ceil(coverage.xmax())));
        const int y0 = std::max(0, int(std::floor(coverage.ymin())));
        const int y1 = std::min(frame.height - 1, int(std::ceil(coverage.ymax())));
        for (int y = y0; y <= y1; ++y)
            for (int x = x0; x <= x1; ++x) {
                double w[3];
                if (!coverage.covers({x + 0.5, y + 0.5}, w))
                    continue;
                // Perspective-correct depth: 1/z is linear on the screen.
                const double z = 1.0 / (w[0] / depth[0] + w[1] / depth[1] + w[2] / depth[2]);
                buffer.add_point(x, y, z, colour, alpha);
            }
    }
    return buffer;
}

} // namespace fpc_samples
