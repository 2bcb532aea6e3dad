#include "slam/depth_factor_options.h"

#include <cmath>
#include <sstream>

namespace bbc {

std::string DepthFactorOptions::Validate() const {
  // Fast path: factors are built by the thousand per solve.
  if (sigma > 0 && std::isfinite(sigma) && min_confidence >= 0 && min_depth > 0 &&
      (max_cell_depth_ratio == 0 || max_cell_depth_ratio >= 1)) {
    return std::string();
  }
  std::ostringstream s;
  if (!(sigma > 0) || !std::isfinite(sigma)) s << "sigma = " << sigma << ": must be > 0";
  else if (!(min_confidence >= 0)) s << "min_confidence = " << min_confidence << ": must be >= 0";
  else if (!(min_depth > 0)) s << "min_depth = " << min_depth << ": must be > 0";
  else s << "max_cell_depth_ratio = " << max_cell_depth_ratio << ": must be 0 or >= 1";
  return s.str();
}

}  // namespace bbc
