// The reference flatten: the oracle every fast path is tested against.
#pragma once

#include <fpc/config.h>
#include <fpc/deep_image.h>
#include <fpc/flat_image.h>
#include <fpc/flatten.h>
#include <fpc/tidy.h>

FPC_NAMESPACE_BEGIN

/// Flattens src into dst by SPEC.md's formulas, literally: per pixel, serially, in double
/// precision, stable sort by (Z, ZBack), split every volume sample at every other sample's Z and
/// ZBack, merge coincident samples (opaque-exact), then composite front to back per alpha group.
/// Same contract as flatten() in flatten.h, options included (the schedule is ignored). Depths
/// under the depth policy are computed independently of the fast path: opaque mode walks the
/// tidy samples, filtered mode composites their midpoints, range and min/max
/// scan the original samples. Slow by design: no cleverness, no threads.
void flatten_reference(FlatImage& dst, const DeepImage& src, const FlattenOptions& options = {});

/// The tidy of src by the same literal steps (gather, stable sort, split every volume at every
/// boundary, sort the pieces, merge coincident ones pairwise, opaque-exact), then TidyOptions'
/// pruning applied to the list. Same contract as tidy() in tidy.h.
DeepImage tidy_reference(const DeepImage& src, const TidyOptions& options = {});

FPC_NAMESPACE_END
