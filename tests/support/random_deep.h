// Random deep images for the test suites: fixed seeds, every case SPEC.md names.
#pragma once

#include <fpc/deep_image.h>

#include <cstdint>

namespace fpc_test {

/// Which alpha channels the image has.
enum class Alphas {
    Single,     ///< R G B A
    PerChannel, ///< R G B A AR AG AB
    RenderMan,  ///< R G B A RA GA BA
    Layered,    ///< R G B A diffuse.R diffuse.G diffuse.B diffuse.A
};

struct RandomDeepOptions {
    int width = 64;
    int height = 64;
    int xmin = 0; ///< data window origin
    int ymin = 0;
    uint64_t seed = 1;
    double mean_samples = 4.0; ///< mean samples of a non-empty pixel
    uint32_t max_samples = 64;
    double empty_fraction = 0.1;       ///< pixels with no samples
    double volume_fraction = 0.3;      ///< samples with ZBack > Z
    double coincident_fraction = 0.1;  ///< samples that repeat the previous one's Z and ZBack
    double unsorted_fraction = 0.5;    ///< pixels whose samples are shuffled
    double opaque_fraction = 0.05;     ///< alpha exactly 1
    double zero_alpha_fraction = 0.05; ///< alpha exactly 0 (half of them with colour)
    bool zback = true;                 ///< write a ZBack channel
    Alphas alphas = Alphas::Single;
    bool ids = false;               ///< add a UINT "id" channel
    uint32_t big_pixel_samples = 0; ///< when > 0, the first pixel gets this many samples
    float alpha_scale = 1.0f;       ///< scales every alpha and colour: tiny alphas probe precision
};

/// A deterministic random deep image: colours premultiplied, alpha in [0, 1], depth >= 0.
fpc::DeepImage random_deep(const RandomDeepOptions& options);

} // namespace fpc_test
