// fpc::Box2i: an inclusive integer pixel rectangle, as OpenEXR's windows are.
#pragma once

#include <fpc/config.h>

#include <cstdint>

FPC_NAMESPACE_BEGIN

/// Inclusive pixel bounds, [xmin, xmax] x [ymin, ymax], like an OpenEXR data or display window.
/// A box with xmax < xmin or ymax < ymin is empty.
struct Box2i {
    int xmin = 0;
    int ymin = 0;
    int xmax = -1;
    int ymax = -1;

    FPC_HD int width() const { return xmax >= xmin ? xmax - xmin + 1 : 0; }
    FPC_HD int height() const { return ymax >= ymin ? ymax - ymin + 1 : 0; }
    FPC_HD int64_t area() const { return int64_t(width()) * int64_t(height()); }
    FPC_HD bool empty() const { return width() == 0 || height() == 0; }
    FPC_HD bool contains(int x, int y) const
    {
        return x >= xmin && x <= xmax && y >= ymin && y <= ymax;
    }
    FPC_HD bool contains(const Box2i& b) const
    {
        return b.empty() || (contains(b.xmin, b.ymin) && contains(b.xmax, b.ymax));
    }
    friend bool operator==(const Box2i& a, const Box2i& b)
    {
        return a.xmin == b.xmin && a.ymin == b.ymin && a.xmax == b.xmax && a.ymax == b.ymax;
    }
    friend bool operator!=(const Box2i& a, const Box2i& b) { return !(a == b); }
};

FPC_NAMESPACE_END
