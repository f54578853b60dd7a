// fpc_samples::TriangleCoverage: which sample points a screen-space triangle covers, with the
// top-left rule, for the polygon rasterizer and the Reyes sampler.
#pragma once

namespace fpc_samples {

/// A point on the screen, in pixel (or subpixel) units, y down.
struct ScreenPoint {
    double x = 0.0;
    double y = 0.0;
};

/// Coverage of one triangle. A sample point exactly on an edge shared by two triangles belongs
/// to exactly one of them, whatever the triangles' winding, so a mesh hits each sample once per
/// layer: edge functions are computed from the edge's lexicographically smaller end (exact
/// negatives for the two directions of the edge) and a fixed rule owns the zeros.
class TriangleCoverage {
public:
    TriangleCoverage(const ScreenPoint& a, const ScreenPoint& b, const ScreenPoint& c);

    /// Zero-area triangles cover nothing.
    bool empty() const { return m_area == 0.0; }
    /// Whether the triangle covers point p; if so, weights[i] are p's barycentric coordinates
    /// for the vertices in the order given to the constructor.
    bool covers(const ScreenPoint& p, double weights[3]) const;
    /// Bounding box of the triangle.
    double xmin() const { return m_xmin; }
    double xmax() const { return m_xmax; }
    double ymin() const { return m_ymin; }
    double ymax() const { return m_ymax; }

private:
    ScreenPoint m_v[3];
    int m_order[3]; ///< constructor's vertex index of each of m_v (wound positively)
    double m_area = 0.0;
    double m_xmin, m_xmax, m_ymin, m_ymax;
};

} // namespace fpc_samples
