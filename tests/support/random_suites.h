// The named random suites every flatten backend is tested on against the reference.
#pragma once

#include "random_deep.h"

#include <fpc/flatten.h>

#include <iosfwd>
#include <vector>

namespace fpc_test {

/// One suite: a name for test logs and the options of its image.
struct RandomSuite {
    const char* name;
    RandomDeepOptions options;
};

/// Sorted and unsorted points, overlapping and coincident volumes, points inside volumes,
/// opaque volumes, alpha exactly 0 and 1, per-channel (AR/AG/AB, RA/GA/BA) and layered alphas,
/// UINT ids, empty pixels with an offset window, a 10,000-sample pixel, a long tail, tiny alphas.
std::vector<RandomSuite> random_suites();

/// Prints the suite's name (GoogleTest would print its bytes).
void PrintTo(const RandomSuite& suite, std::ostream* os);

/// Flatten options beyond the defaults, one case each (SPEC.md sections 4 and 5), that every
/// backend is tested with on every random suite: each z mode, 1/Z with an empty-depth fill, and
/// front/min/max rules on colours, alphas, ids, Z and ZBack.
struct OptionCase {
    const char* name;
    fpc::FlattenOptions options;
};
std::vector<OptionCase> flatten_option_cases();
void PrintTo(const OptionCase& option_case, std::ostream* os);

} // namespace fpc_test
