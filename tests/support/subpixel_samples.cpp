#include "subpixel_samples.h"

#include <fpc/flatten_reference.h>

#include <cstring>

namespace fpc_test {

namespace {

float bits_as_float(uint32_t bits)
{
    float f = 0.0f;
    std::memcpy(&f, &bits, sizeof f);
    return f;
}

std::vector<fpc::Channel> masked_channels()
{
    return fpc::make_channel_table({{"R"},
                                    {"G"},
                                    {"B"},
                                    {"A"},
                                    {"Z"},
                                    {"deepabuf.sp1"},
                                    {"deepabuf.sp2"},
                                    {"deepmeta.flags"}});
}

} // namespace

fpc::DeepImage masked_image(const std::vector<std::vector<MaskedSample>>& pixels, int width)
{
    const int w = width > 0 ? width : int(pixels.size());
    const fpc::Box2i window{0, 0, w - 1, int(pixels.size()) / w - 1};
    fpc::DeepImage image(window, window, masked_channels());
    std::vector<uint32_t> counts;
    for (const auto& p : pixels)
        counts.push_back(uint32_t(p.size()));
    image.set_sample_counts(counts.data());
    uint64_t i = 0;
    for (const auto& p : pixels)
        for (const MaskedSample& s : p) {
            const float values[] = {s.r,
                                    s.g,
                                    s.b,
                                    s.a,
                                    s.z,
                                    bits_as_float(uint32_t(s.mask)),
                                    bits_as_float(uint32_t(s.mask >> 32)),
                                    s.flags};
            for (int c = 0; c < 8; ++c)
                image.floats(c)[i] = values[c];
            ++i;
        }
    return image;
}

fpc::FlatImage flatten_reference_per_subpixel(const fpc::DeepImage& masked)
{
    const auto out_channels = fpc::make_channel_table({{"R"}, {"G"}, {"B"}, {"A"}, {"Z"}});
    fpc::FlatImage result(masked.data_window(), masked.display_window(), out_channels);
    for (int64_t p = 0; p < masked.pixel_count(); ++p)
        for (int bit = 0; bit < 64; ++bit) {
            std::vector<uint64_t> covering;
            for (uint64_t i = masked.offsets()[p]; i < masked.offsets()[p + 1]; ++i) {
                uint32_t lo = 0, hi = 0;
                std::memcpy(&lo, &masked.floats(5)[i], 4);
                std::memcpy(&hi, &masked.floats(6)[i], 4);
                const uint64_t mask = uint64_t(lo) | uint64_t(hi) << 32;
                if (mask == 0 || (mask >> bit & 1))
                    covering.push_back(i);
            }
            const fpc::Box2i one{0, 0, 0, 0};
            fpc::DeepImage bin(one, one, out_channels);
            const uint32_t n = uint32_t(covering.size());
            bin.set_sample_counts(&n);
            for (uint32_t k = 0; k < n; ++k)
                for (int c = 0; c < 5; ++c)
                    bin.floats(c)[k] = masked.floats(c)[covering[k]];
            fpc::FlatImage flat(one, one, out_channels);
            fpc::flatten_reference(flat, bin);
            for (int c = 0; c < 4; ++c)
                result.floats(c)[p] += flat.floats(c)[0] / 64.0f;
        }
    return result;
}

} // namespace fpc_test
