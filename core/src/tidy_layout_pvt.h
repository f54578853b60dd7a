// TidyLayout: which channel plays which part in tidy(), resolved and checked once, for the CPU
// tidy (tidy.cpp) and the CUDA one (cuda/tidy_cuda.cu). Plain C++.
#pragma once

#include <fpc/deep_image.h>

#include <vector>

FPC_NAMESPACE_BEGIN
namespace detail {

struct TidyLayout {
    int z = -1;
    int zback = -1;
    std::vector<int> alphas;               ///< alpha channel of each group
    std::vector<std::vector<int>> colours; ///< colour channels of each group
    std::vector<int> ids;
    std::vector<int> masks; ///< OpenDCX mask and flag bits: copied from the ids' sample
};

/// The layout of src. Throws Error(MissingChannel) when src has no alpha channel or a colour
/// channel has no associated alpha.
TidyLayout make_tidy_layout(const DeepImage& src);

} // namespace detail
FPC_NAMESPACE_END
