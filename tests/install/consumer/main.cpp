// Flattens one two-sample pixel through the installed library and checks the result.
#include <fpc/flatten.h>

#include <cmath>
#include <cstdio>

int main()
{
    const fpc::Box2i w{0, 0, 0, 0};
    fpc::DeepImage deep(w, w,
                        fpc::make_channel_table({{"R", fpc::PixelType::Half},
                                                 {"A", fpc::PixelType::Half},
                                                 {"Z", fpc::PixelType::Float}}));
    const uint32_t counts[1] = {2};
    deep.set_sample_counts(counts);
    const float r[2] = {0.25f, 0.5f}, a[2] = {0.5f, 1.0f}, z[2] = {1.0f, 2.0f};
    for (int s = 0; s < 2; ++s) {
        deep.floats(0)[s] = r[s];
        deep.floats(1)[s] = a[s];
        deep.floats(2)[s] = z[s];
    }
    fpc::FlatImage flat = fpc::make_flat_image(deep);
    fpc::flatten(flat, deep, {}, fpc::Exec{fpc::Backend::Cpu, 1});
    // 0.25 over 0.5 with alpha 0.5 in front: R = 0.25 + 0.5 * 0.5, A = 0.5 + 0.5 * 1.
    const bool ok = std::fabs(flat.floats(0)[0] - 0.5f) < 1e-6f && flat.floats(1)[0] == 1.0f;
    std::printf("fpc %s consumer: R=%g A=%g %s\n", FPC_VERSION_STRING, flat.floats(0)[0],
                flat.floats(1)[0], ok ? "ok" : "WRONG");
    return ok ? 0 : 1;
}
