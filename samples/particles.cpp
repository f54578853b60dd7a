#include "particles.h"

#include "noise.h"
#include "rng.h"

#include <algorithm>
#include <cmath>

namespace fpc_samples {

namespace {

constexpr double kPi = 3.141592653589793;
constexpr double kJetLength = 10.0; ///< world units along +z
constexpr double kViewSize = 11.0;  ///< world units across the shorter image side
constexpr double kMinAlpha = 1.0 / 256.0;

/// One particle at the frame's time: centre, billboard radius, peak alpha, colour.
struct Particle {
    Vec3 centre;
    double radius = 0.0;
    double alpha = 0.0;
    Vec3 colour;
    Vec3 texture_offset; ///< where in the noise field this particle's texture lies
};

Particle make_particle(uint64_t seed, int index, const ParticlesScene& s, const ValueNoise& noise)
{
    Rng rng = stream_rng(seed, 1, uint64_t(index));
    // Age in [0, 1): how far along the jet the particle is; time moves every particle out.
    const double age = std::fmod(rng.uniform() + 0.05 * s.time, 1.0);
    const double spread = 0.3 + 2.4 * age;
    const double rho = spread * rng.uniform();
    const double angle = 2.0 * kPi * rng.uniform() + 3.0 * age + 0.4 * s.time;
    Vec3 centre{rho * std::cos(angle), rho * std::sin(angle), kJetLength * age};
    // Turbulence: older particles are pushed about more.
    const Vec3 q = 0.35 * centre + Vec3{0.0, 0.0, 0.2 * s.time};
    centre += (0.8 * age) * Vec3{noise(q) - 0.5, noise(q + Vec3{41.0, 0.0, 0.0}) - 0.5,
                                 noise(q + Vec3{0.0, 57.0, 0.0}) - 0.5};

    Particle p;
    p.centre = centre;
    p.radius = s.radius * (0.4 + 1.2 * age);
    p.alpha = s.opacity * std::sqrt(1.0 - age);
    const Vec3 ember{1.0, 0.55, 0.25};
    const Vec3 smoke = (0.45 + 0.25 * rng.uniform()) * Vec3{1.0, 1.0, 1.05};
    p.colour = lerp(ember, smoke, std::min(1.0, 4.0 * age));
    p.texture_offset = Vec3{rng.uniform(0.0, 1000.0), rng.uniform(0.0, 1000.0), 0.0};
    return p;
}

} // namespace

const char* ParticlesScene::summary() const
{
    return "The paper's particle system (section 4.1, Figure 2, Table 1): --count particles "
           "stream\n"
           "out of the origin along +z, spreading and swirling like smoke, each drawn as a\n"
           "camera-facing disc with a noisy alpha texture. Orthographic views: 'front' looks down\n"
           "the jet (head-on), 'side' across it. The defaults give about 2.9M fragments and a "
           "deepest\n"
           "pixel of about 790 fragments head-on, 140 from the side (the paper: 2.9M; 800 and "
           "170);\n"
           "--radius 0.9 gives about 14M, like the paper's Plate I.";
}

void ParticlesScene::add_options(OptionParser& parser)
{
    parser.add_int("--count", "N", &count, 1, 100000000, "particles");
    parser.add_double("--radius", "R", &radius, 1e-3, 100.0,
                      "billboard radius of a middle-aged particle, world units (the view is 11 "
                      "units across)");
    parser.add_double("--opacity", "A", &opacity, 1e-3, 1.0, "peak alpha of a young particle");
    parser.add_double("--time", "T", &time, 0.0, 1e6, "animation time");
    parser.add_choice("--view", &view, {"front", "side"}, "camera: head-on or from the side");
}

FragmentBuffer ParticlesScene::render(const Frame& frame) const
{
    const ValueNoise noise(frame.seed);
    const double scale = std::min(frame.width, frame.height) / kViewSize; // pixels per unit
    const bool front = view == "front";
    FragmentBuffer buffer(frame.width, frame.height);
    for (int i = 0; i < count; ++i) {
        const Particle p = make_particle(frame.seed, i, *this, noise);
        // Screen position and depth of the billboard's centre.
        const double sx = front ? p.centre.x : p.centre.z - 0.5 * kJetLength;
        const double depth = front ? p.centre.z + 5.0 : p.centre.x + 10.0;
        const double cx = 0.5 * frame.width + scale * sx;
        const double cy = 0.5 * frame.height - scale * p.centre.y;
        const double r = scale * p.radius;
        const int x0 = std::max(0, int(std::floor(cx - r)));
        const int x1 = std::min(frame.width - 1, int(std::ceil(cx + r)));
        const int y0 = std::max(0, int(std::floor(cy - r)));
        const int y1 = std::min(frame.height - 1, int(std::ceil(cy + r)));
        for (int y = y0; y <= y1; ++y)
            for (int x = x0; x <= x1; ++x) {
                const double u = (x + 0.5 - cx) / r, v = (y + 0.5 - cy) / r;
                const double d2 = u * u + v * v;
                if (d2 >= 1.0)
                    continue;
                const double falloff = (1.0 - d2) * (1.0 - d2);
                const double texture =
                    0.3 + 0.7 * noise.fractal(p.texture_offset + Vec3{2.5 * u, 2.5 * v, 0.0}, 3);
                const double alpha = p.alpha * falloff * texture;
                if (alpha >= kMinAlpha)
                    buffer.add_point(x, y, std::max(0.0, depth), p.colour, alpha);
            }
    }
    return buffer;
}

} // namespace fpc_samples
