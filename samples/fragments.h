// fpc_samples::FragmentBuffer and Fragments: what a sample renderer emits, grouped per pixel, and
// the deep image made of them.
#pragma once

#include "vec3.h"

#include <fpc/deep_image.h>

#include <cstdint>
#include <vector>

namespace fpc_samples {

/// One fragment: premultiplied colour, alpha in (0, 1], and its place in depth: a point sample
/// at z when zback == z, a volume sample over [z, zback) when zback > z.
struct Fragment {
    float z = 0.0f;
    float zback = 0.0f;
    float r = 0.0f;
    float g = 0.0f;
    float b = 0.0f;
    float a = 0.0f;
};

/// Fragments in the order a renderer makes them, each with its pixel.
class FragmentBuffer {
public:
    /// A buffer for an image of width x height pixels (subpixels for a supersampled scene),
    /// fewer than 2^31 of them; throws fpc::Error(InvalidArgument) otherwise.
    FragmentBuffer(int width, int height);

    int width() const { return m_width; }
    int height() const { return m_height; }
    size_t size() const { return m_fragments.size(); }

    /// Adds a fragment of un-premultiplied `colour` and `alpha` at pixel (x, y), which must lie
    /// in the image; alpha must lie in (0, 1] and 0 <= z <= zback.
    void add(int x, int y, double z, double zback, const Vec3& colour, double alpha);
    void add_point(int x, int y, double z, const Vec3& colour, double alpha)
    {
        add(x, y, z, z, colour, alpha);
    }

private:
    friend class Fragments;
    int m_width;
    int m_height;
    std::vector<uint32_t> m_pixels;
    std::vector<Fragment> m_fragments;
};

/// Fragments grouped by pixel, row by row; within a pixel they keep the renderer's order.
/// Grouping makes the depths of point fragments distinct within each pixel (a point at the same
/// depth as an earlier one moves back by one float step): coincident samples are merged by deep
/// compositing rules, not composited over one another, and the painter's order would be
/// undefined for them. Throws std::logic_error when a fragment starts inside a volume fragment
/// of its pixel (the renderers never make overlapping volumes).
class Fragments {
public:
    explicit Fragments(FragmentBuffer buffer);

    int width() const { return m_width; }
    int height() const { return m_height; }
    size_t size() const { return m_fragments.size(); }
    bool has_volumes() const { return m_has_volumes; }
    /// Fragments of pixel p are [offsets()[p], offsets()[p + 1]).
    const std::vector<uint64_t>& offsets() const { return m_offsets; }
    const std::vector<Fragment>& fragments() const { return m_fragments; }
    /// The most fragments any pixel has.
    uint32_t max_depth() const;

private:
    void make_depths_distinct(uint64_t begin, uint64_t end);

    int m_width;
    int m_height;
    bool m_has_volumes = false;
    std::vector<uint64_t> m_offsets;
    std::vector<Fragment> m_fragments;
};

/// How to store each pixel's samples in the deep image.
enum class SampleOrder {
    FrontToBack, ///< sorted by (Z, ZBack): deepImageState TIDY
    AsRendered,  ///< the renderer's order: deepImageState MESSY
};

/// The deep image of `fragments`: channels R, G, B, A and Z (float), plus ZBack when some
/// fragment is a volume; data and display window [0, width-1] x [0, height-1].
fpc::DeepImage to_deep_image(const Fragments& fragments, SampleOrder order);

} // namespace fpc_samples
