#pragma once

// The sparse point text file `bbc infer --sparse` reads (docs/formats.md, "Sparse points"):
// one point per line, "u v depth" (pixel coordinates, metres), '#' starts a comment.
// It lives with the runtime because its points are the runtime's SparseDepthPoint.

#include <string>
#include <vector>

#include "runtime/basis_depth.h"

namespace bbc {

// Reads `path`; throws bbc::Error naming the file and line on a malformed line, a
// non-finite value or a depth ≤ 0.
std::vector<SparseDepthPoint> ReadSparseText(const std::string& path);

// The same for text already in memory; `source` names it in errors.
std::vector<SparseDepthPoint> ParseSparseText(const std::string& text, const std::string& source);

}  // namespace bbc
