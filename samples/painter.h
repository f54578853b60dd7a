// The painter's-order compositor of the sample programs: the "beauty" each program writes
// beside its deep image, computed without fpc's flatten so that tests can check one against the
// other.
#pragma once

#include "fragments.h"

#include <fpc/flat_image.h>

namespace fpc_samples {

/// The flat image of `fragments` by the painter's algorithm: each pixel's fragments are sorted
/// back to front and laid over one another in double precision, C = c + (1 - a) * C and
/// A = a + (1 - a) * A from an empty background. Channels R, G, B, A and Z (float): Z is the
/// depth of the front fragment, +inf where a pixel has none. Volume fragments are laid like
/// points: they never overlap (Fragments guarantees it), so nothing needs splitting.
fpc::FlatImage paint(const Fragments& fragments);

/// The paper's filter step for a supersampled image: each output pixel is the mean of the
/// factor x factor block of subpixels under it (a box filter), for R, G, B and A. The image's
/// size must be a multiple of `factor`.
fpc::FlatImage box_downsample(const fpc::FlatImage& image, int factor);

} // namespace fpc_samples
