#include "raster.h"

#include <algorithm>
#include <utility>

namespace fpc_samples {

namespace {

bool before(const ScreenPoint& a, const ScreenPoint& b)
{
    return a.x < b.x || (a.x == b.x && a.y < b.y);
}

/// Twice the signed area of (a, b, p): positive when p lies to one side of a -> b. The value
/// for (b, a, p) is exactly the negative, since both are computed from the same end.
double edge(const ScreenPoint& a, const ScreenPoint& b, const ScreenPoint& p)
{
    if (before(b, a))
        return -edge(b, a, p);
    return (b.x - a.x) * (p.y - a.y) - (b.y - a.y) * (p.x - a.x);
}

/// Which of the two triangles sharing edge a -> b owns the points on it: exactly one of
/// owns(a, b) and owns(b, a) holds for distinct a and b.
bool owns(const ScreenPoint& a, const ScreenPoint& b)
{
    const double dx = b.x - a.x, dy = b.y - a.y;
    return dy > 0.0 || (dy == 0.0 && dx < 0.0);
}

bool inside(double w, const ScreenPoint& a, const ScreenPoint& b)
{
    return w > 0.0 || (w == 0.0 && owns(a, b));
}

} // namespace

TriangleCoverage::TriangleCoverage(const ScreenPoint& a, const ScreenPoint& b, const ScreenPoint& c)
    : m_v{a, b, c}, m_order{0, 1, 2}
{
    m_area = edge(a, b, c);
    if (m_area < 0.0) {
        std::swap(m_v[1], m_v[2]);
        std::swap(m_order[1], m_order[2]);
        m_area = -m_area;
    }
    m_xmin = std::min({a.x, b.x, c.x});
    m_xmax = std::max({a.x, b.x, c.x});
    m_ymin = std::min({a.y, b.y, c.y});
    m_ymax = std::max({a.y, b.y, c.y});
}

bool TriangleCoverage::covers(const ScreenPoint& p, double weights[3]) const
{
    if (m_area == 0.0)
        return false;
    const double w0 = edge(m_v[1], m_v[2], p);
    const double w1 = edge(m_v[2], m_v[0], p);
    const double w2 = edge(m_v[0], m_v[1], p);
    if (!inside(w0, m_v[1], m_v[2]) || !inside(w1, m_v[2], m_v[0]) || !inside(w2, m_v[0], m_v[1]))
        return false;
    const double sum = w0 + w1 + w2;
    weights[m_order[0]] = w0 / sum;
    weights[m_order[1]] = w1 / sum;
    weights[m_order[2]] = w2 / sum;
    return true;
}

} // namespace fpc_samples
