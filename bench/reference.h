#pragma once

// The fixed reference workload every benchmark times in its own run (docs/design.md,
// "Benchmarks"): its figures are also given as multiples of it, which travel between machines
// where absolute times do not. Internal to bbc_bench.

#include "common/json_io.h"

namespace bbc {

// A fixed CPU workload (four 256×256 matrix products and ten 9×9 Gaussian blurs of a 640×480
// image): milliseconds, the median of 5.
double ReferenceWorkloadMs();

// Adds to `row` (recursively into objects and arrays) every figure also as a multiple of the
// reference: a time "<x>_ms…" as "<key>_in_references" (value / reference_ms) and a rate
// "<x>_per_s" as "<x>_per_reference" (value × reference seconds).
void AddReferenceRatios(Json& row, double reference_ms);

// {"ms_before": …, "ms_after": …, "ms": their mean}: the reference timed before and after a
// benchmark (their spread shows how steady the machine was).
Json ReferenceRecord(double before_ms, double after_ms);

}  // namespace bbc
