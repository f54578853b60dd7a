// Helpers shared by the test programs.
#pragma once

#include <fpc/deep_image.h>
#include <fpc/flat_image.h>
#include <fpc/flatten.h>

#include <gtest/gtest.h>

#include <array>
#include <string>
#include <vector>

namespace fpc_test {

/// Path of a file under tests/data (FPC_TEST_DATA overrides the compiled-in folder).
std::string data_path(const std::string& relative);

/// A fresh empty folder for one test's outputs, under the test's working directory.
std::string scratch_dir(const std::string& name);
/// A fresh scratch folder named after the running test ("Suite.Name", '/' as '_'), so that tests
/// running at once (ctest -j) never share one.
std::string test_dir();

/// Tolerance of a comparison: |got - ref| <= abs + rel * |ref|. NaN and Inf must match exactly.
struct Tolerance {
    double abs = 0.0;
    double rel = 0.0;
};

/// Compares every channel that `ref` has (by name) over ref's data window; reports the first few
/// mismatches with pixel, channel, ref and got. `channels` limits the comparison when non-empty.
::testing::AssertionResult flat_near(const fpc::FlatImage& got, const fpc::FlatImage& ref,
                                     Tolerance tol, const std::vector<std::string>& channels = {});

/// Compares two deep images sample by sample: windows, channel names, sample counts, then every
/// value (Z, ZBack and UINT channels exactly, the others within `tol`); reports the first few
/// mismatches with pixel, sample, channel, ref and got.
::testing::AssertionResult deep_near(const fpc::DeepImage& got, const fpc::DeepImage& ref,
                                     Tolerance tol);

/// Multiplies the channels `rgb` (by name) of every pixel of `image` by the row-major 3x3
/// matrix `m`, in double: the by-hand conversion a flatten with a colour matrix is compared with.
void multiply_by_matrix(fpc::FlatImage& image, const std::array<double, 9>& m,
                        const std::array<std::string, 3>& rgb = {"R", "G", "B"});

/// The reference flatten (flatten_reference.h) of `deep` under `options`, into a new flat image.
fpc::FlatImage reference_of(const fpc::DeepImage& deep, const fpc::FlattenOptions& options = {});

/// One sample: a value per channel, in the image's channel order (UINT values as integers).
using SampleValues = std::vector<double>;
/// One pixel: its samples in stored order.
using PixelSamples = std::vector<SampleValues>;

/// A deep image one row high at (xmin, 0), one pixel per entry of `pixels`.
fpc::DeepImage make_deep(const std::vector<fpc::ChannelSpec>& specs,
                         const std::vector<PixelSamples>& pixels, int xmin = 0);

/// Rows [y0, y1] of an image as a band of its own, as a file reader would deliver it.
fpc::DeepImage band_of(const fpc::DeepImage& image, int y0, int y1);

/// A copy of `image` with another display window.
fpc::DeepImage with_display(const fpc::DeepImage& image, const fpc::Box2i& display);

/// `image` without its Z and ZBack channels (samples in stored order), with another display
/// window.
fpc::DeepImage without_depth(const fpc::DeepImage& image, const fpc::Box2i& display);

} // namespace fpc_test
