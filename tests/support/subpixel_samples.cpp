#include "subpixel_samples.h"

#include <fpc/flatten_reference.h>

#include <algorithm>
#include <cstring>
#include <ios>
#include <random>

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

uint32_t float_bits(const fpc::DeepImage& image, int c, uint64_t i)
{
    uint32_t bits = 0;
    std::memcpy(&bits, &image.floats(c)[i], sizeof bits);
    return bits;
}

fpc::DeepImage masked_volume_and_point()
{
    const fpc::Box2i w{0, 0, 0, 0};
    fpc::DeepImage image(w, w,
                         fpc::make_channel_table({{"R"},
                                                  {"G"},
                                                  {"B"},
                                                  {"A"},
                                                  {"Z"},
                                                  {"ZBack"},
                                                  {"deepabuf.sp1"},
                                                  {"deepabuf.sp2"},
                                                  {"deepmeta.flags"}}));
    const uint32_t count = 2;
    image.set_sample_counts(&count);
    const float volume[] = {
        0.5f, 0.25f, 0.0f, 0.5f, 1.0f, 3.0f, bits_as_float(0x3f3f3f3fu), bits_as_float(0xffffffffu),
        1.0f};
    const float point[] = {
        0.0f, 0.0f, 1.0f, 1.0f, 2.0f, 2.0f, bits_as_float(0x0f0f0f0fu), bits_as_float(0x0f0f0f0fu),
        2.0f};
    for (int c = 0; c < 9; ++c) {
        image.floats(c)[0] = volume[c];
        image.floats(c)[1] = point[c];
    }
    return image;
}

fpc::DeepImage with_random_masks(const fpc::DeepImage& image, uint64_t seed)
{
    const char* names[] = {"deepabuf.sp1", "deepabuf.sp2", "deepmeta.flags"};
    std::vector<fpc::ChannelSpec> specs;
    for (const fpc::Channel& c : image.channels())
        specs.push_back({c.name, c.type});
    for (const char* name : names)
        specs.push_back({name, fpc::PixelType::Float});
    fpc::DeepImage out(image.data_window(), image.display_window(), fpc::make_channel_table(specs));
    std::vector<uint32_t> counts(size_t(image.pixel_count()));
    for (int64_t p = 0; p < image.pixel_count(); ++p)
        counts[size_t(p)] = image.samples_in_pixel(p);
    out.set_sample_counts(counts.data());
    for (int c = 0; c < image.channel_count(); ++c) {
        const int to = out.find_channel(image.channels()[size_t(c)].name);
        if (image.channels()[size_t(c)].type == fpc::PixelType::Uint)
            std::copy_n(image.uints(c), image.sample_count(), out.uints(to));
        else
            std::copy_n(image.floats(c), image.sample_count(), out.floats(to));
    }
    std::mt19937_64 rng(seed);
    const uint32_t patterns[] = {0u, 0xffffffffu, 0x7f800000u, 0xff800000u};
    for (const char* name : names) {
        float* values = out.floats(out.find_channel(name));
        for (uint64_t i = 0; i < out.sample_count(); ++i) {
            const uint64_t draw = rng();
            const uint32_t bits = draw % 8 < 4 ? patterns[draw % 4] : uint32_t(draw >> 32);
            values[i] = bits_as_float(bits);
        }
    }
    return out;
}

::testing::AssertionResult same_mask_bits(const fpc::DeepImage& got, uint64_t i,
                                          const fpc::DeepImage& src, uint64_t from)
{
    for (const char* name : {"deepabuf.sp1", "deepabuf.sp2", "deepmeta.flags"}) {
        const uint32_t g = float_bits(got, got.find_channel(name), i);
        const uint32_t r = float_bits(src, src.find_channel(name), from);
        if (g != r)
            return ::testing::AssertionFailure()
                   << name << " of sample " << i << " is 0x" << std::hex << g << ", expected 0x"
                   << r << " (sample " << std::dec << from << " of the source)";
    }
    return ::testing::AssertionSuccess();
}

::testing::AssertionResult mask_bits_equal(const fpc::DeepImage& got, const fpc::DeepImage& ref)
{
    if (got.pixel_count() != ref.pixel_count())
        return ::testing::AssertionFailure() << "pixel counts differ";
    for (int64_t p = 0; p < ref.pixel_count(); ++p)
        if (got.samples_in_pixel(p) != ref.samples_in_pixel(p))
            return ::testing::AssertionFailure()
                   << "pixel " << p << " has " << got.samples_in_pixel(p) << " samples, expected "
                   << ref.samples_in_pixel(p);
    for (uint64_t i = 0; i < ref.sample_count(); ++i) {
        const ::testing::AssertionResult same = same_mask_bits(got, i, ref, i);
        if (!same)
            return same;
    }
    return ::testing::AssertionSuccess();
}

} // namespace fpc_test
