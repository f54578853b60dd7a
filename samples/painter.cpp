#include "painter.h"

#include <fpc/channel.h>

#include <algorithm>
#include <limits>
#include <stdexcept>
#include <vector>

namespace fpc_samples {

namespace {

bool behind(const Fragment& f, const Fragment& g)
{
    return f.z > g.z || (f.z == g.z && f.zback > g.zback);
}

std::vector<fpc::Channel> rgba_channels(bool with_z)
{
    std::vector<fpc::ChannelSpec> specs = {{"R", fpc::PixelType::Float},
                                           {"G", fpc::PixelType::Float},
                                           {"B", fpc::PixelType::Float},
                                           {"A", fpc::PixelType::Float}};
    if (with_z)
        specs.push_back({"Z", fpc::PixelType::Float});
    return fpc::make_channel_table(specs);
}

} // namespace

fpc::FlatImage paint(const Fragments& fragments)
{
    const fpc::Box2i window{0, 0, fragments.width() - 1, fragments.height() - 1};
    fpc::FlatImage image(window, window, rgba_channels(true));
    float* out[5];
    for (int c = 0; c < 5; ++c)
        out[c] = image.floats(c);

    const std::vector<uint64_t>& offsets = fragments.offsets();
    std::vector<Fragment> pixel;
    for (size_t p = 0; p + 1 < offsets.size(); ++p) {
        pixel.assign(fragments.fragments().begin() + int64_t(offsets[p]),
                     fragments.fragments().begin() + int64_t(offsets[p + 1]));
        std::stable_sort(pixel.begin(), pixel.end(), behind);
        double r = 0.0, g = 0.0, b = 0.0, a = 0.0;
        for (const Fragment& f : pixel) {
            const double clear = 1.0 - double(f.a);
            r = double(f.r) + clear * r;
            g = double(f.g) + clear * g;
            b = double(f.b) + clear * b;
            a = double(f.a) + clear * a;
        }
        out[0][p] = float(r);
        out[1][p] = float(g);
        out[2][p] = float(b);
        out[3][p] = float(a);
        out[4][p] = pixel.empty() ? std::numeric_limits<float>::infinity() : pixel.back().z;
    }
    return image;
}

fpc::FlatImage box_downsample(const fpc::FlatImage& image, int factor)
{
    const int width = image.data_window().width();
    const int height = image.data_window().height();
    if (factor < 1 || width % factor != 0 || height % factor != 0)
        throw std::logic_error("box_downsample: the image size is not a multiple of the factor");
    const fpc::Box2i window{0, 0, width / factor - 1, height / factor - 1};
    fpc::FlatImage filtered(window, window, rgba_channels(false));
    const double weight = 1.0 / (double(factor) * double(factor));
    for (int c = 0; c < 4; ++c) {
        const float* in = image.floats(image.find_channel(filtered.channels()[c].name));
        float* out = filtered.floats(c);
        for (int y = 0; y <= window.ymax; ++y)
            for (int x = 0; x <= window.xmax; ++x) {
                double sum = 0.0;
                for (int sy = 0; sy < factor; ++sy)
                    for (int sx = 0; sx < factor; ++sx)
                        sum += double(in[int64_t(y * factor + sy) * width + (x * factor + sx)]);
                out[filtered.pixel_index(x, y)] = float(sum * weight);
            }
    }
    return filtered;
}

} // namespace fpc_samples
