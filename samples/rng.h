// fpc_samples::Rng: the random generator of every sample program.
#pragma once

#include <cmath>
#include <cstdint>

namespace fpc_samples {

/// splitmix64 (Steele, Lea, Flood 2014): small, fast, and the same on every platform, unlike the
/// std distributions, so a seed gives the same file everywhere.
class Rng {
public:
    explicit Rng(uint64_t seed) : m_state(seed) {}

    uint64_t next()
    {
        uint64_t z = (m_state += 0x9E3779B97F4A7C15ull);
        z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
        z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
        return z ^ (z >> 31);
    }
    /// Uniform in [0, 1).
    double uniform() { return double(next() >> 11) * 0x1.0p-53; }
    /// Uniform in [lo, hi).
    double uniform(double lo, double hi) { return lo + (hi - lo) * uniform(); }
    /// Uniform in [0, 1), single precision.
    float uniform_float() { return float(next() >> 40) * 0x1.0p-24f; }
    /// Uniform integer in [0, n).
    uint32_t below(uint32_t n) { return uint32_t((next() >> 32) * n >> 32); }
    /// Standard normal (Box-Muller).
    double normal()
    {
        const double u1 = 1.0 - uniform(); // (0, 1]
        const double u2 = uniform();
        return std::sqrt(-2.0 * std::log(u1)) * std::cos(6.283185307179586 * u2);
    }

private:
    uint64_t m_state;
};

/// A generator for one purpose of one seed (a particle, a row, a blade), independent of the
/// others: the output then does not depend on the order or the threads things are made in.
inline Rng stream_rng(uint64_t seed, uint64_t stream, uint64_t index = 0)
{
    Rng mix(seed ^ (stream << 56) ^ (index * 0xD1B54A32D192ED03ull));
    mix.next();
    return Rng(mix.next());
}

} // namespace fpc_samples
