// fpc_samples::Vec3: the 3-vector (double) of the sample renderers: points, directions, colours.
#pragma once

#include <cmath>

namespace fpc_samples {

struct Vec3 {
    double x = 0.0;
    double y = 0.0;
    double z = 0.0;

    Vec3& operator+=(const Vec3& b)
    {
        x += b.x;
        y += b.y;
        z += b.z;
        return *this;
    }
    friend Vec3 operator+(Vec3 a, const Vec3& b) { return a += b; }
    friend Vec3 operator-(const Vec3& a, const Vec3& b)
    {
        return {a.x - b.x, a.y - b.y, a.z - b.z};
    }
    friend Vec3 operator-(const Vec3& a) { return {-a.x, -a.y, -a.z}; }
    friend Vec3 operator*(double s, const Vec3& a) { return {s * a.x, s * a.y, s * a.z}; }
    friend Vec3 operator*(const Vec3& a, double s) { return s * a; }
    /// Component-wise product (colour times colour).
    friend Vec3 operator*(const Vec3& a, const Vec3& b)
    {
        return {a.x * b.x, a.y * b.y, a.z * b.z};
    }
};

inline double dot(const Vec3& a, const Vec3& b)
{
    return a.x * b.x + a.y * b.y + a.z * b.z;
}
inline Vec3 cross(const Vec3& a, const Vec3& b)
{
    return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x};
}
inline double length(const Vec3& a)
{
    return std::sqrt(dot(a, a));
}
/// `a` scaled to length 1 (a must not be zero).
inline Vec3 normalized(const Vec3& a)
{
    return (1.0 / length(a)) * a;
}
/// Linear interpolation, t = 0 gives a.
inline Vec3 lerp(const Vec3& a, const Vec3& b, double t)
{
    return a + t * (b - a);
}

} // namespace fpc_samples
