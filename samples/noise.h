// fpc_samples::ValueNoise: smooth procedural noise for textures and density fields.
#pragma once

#include "vec3.h"

#include <cstdint>

namespace fpc_samples {

/// Value noise: random values on the integer lattice, blended with a smoothstep. Deterministic
/// per seed and the same on every platform (no tables, no std distributions).
class ValueNoise {
public:
    explicit ValueNoise(uint64_t seed) : m_seed(seed) {}

    /// Noise in [0, 1) at p; features are about one unit apart.
    double operator()(const Vec3& p) const;
    /// Sum of `octaves` octaves (each twice the frequency and half the amplitude of the one
    /// before), scaled back to [0, 1).
    double fractal(const Vec3& p, int octaves) const;

private:
    double lattice(int64_t x, int64_t y, int64_t z) const;

    uint64_t m_seed;
};

} // namespace fpc_samples
