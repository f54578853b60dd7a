#include "noise.h"

#include <cmath>

namespace fpc_samples {

namespace {

double smoothstep(double t)
{
    return t * t * (3.0 - 2.0 * t);
}

} // namespace

double ValueNoise::lattice(int64_t x, int64_t y, int64_t z) const
{
    // splitmix64's finaliser over the seed and the three coordinates.
    uint64_t h = m_seed ^ (uint64_t(x) * 0x9E3779B97F4A7C15ull) ^
                 (uint64_t(y) * 0xC2B2AE3D27D4EB4Full) ^ (uint64_t(z) * 0x165667B19E3779F9ull);
    h = (h ^ (h >> 30)) * 0xBF58476D1CE4E5B9ull;
    h = (h ^ (h >> 27)) * 0x94D049BB133111EBull;
    h ^= h >> 31;
    return double(h >> 11) * 0x1.0p-53;
}

double ValueNoise::operator()(const Vec3& p) const
{
    const double fx = std::floor(p.x), fy = std::floor(p.y), fz = std::floor(p.z);
    const int64_t x = int64_t(fx), y = int64_t(fy), z = int64_t(fz);
    const double tx = smoothstep(p.x - fx), ty = smoothstep(p.y - fy), tz = smoothstep(p.z - fz);
    double plane[2];
    for (int k = 0; k < 2; ++k) {
        const double v00 = lattice(x, y, z + k), v10 = lattice(x + 1, y, z + k);
        const double v01 = lattice(x, y + 1, z + k), v11 = lattice(x + 1, y + 1, z + k);
        const double bottom = v00 + tx * (v10 - v00);
        const double top = v01 + tx * (v11 - v01);
        plane[k] = bottom + ty * (top - bottom);
    }
    return plane[0] + tz * (plane[1] - plane[0]);
}

double ValueNoise::fractal(const Vec3& p, int octaves) const
{
    double sum = 0.0, amplitude = 1.0, total = 0.0;
    Vec3 q = p;
    for (int i = 0; i < octaves; ++i) {
        sum += amplitude * (*this)(q);
        total += amplitude;
        amplitude *= 0.5;
        q = 2.0 * q + Vec3{17.0, 31.0, 7.0}; // shifted so octaves do not share lattice points
    }
    return sum / total;
}

} // namespace fpc_samples
