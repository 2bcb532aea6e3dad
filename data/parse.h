#pragma once

// Internal to bbc_data (not installed): number parsing the text readers share.

#include <cmath>
#include <cstdlib>
#include <string>

namespace bbc {

// `text` whole as a finite double (strtod syntax); false for anything else, nan and inf.
inline bool ParseFiniteDouble(const std::string& text, double* value) {
  char* end = nullptr;
  *value = std::strtod(text.c_str(), &end);
  return !text.empty() && end == text.c_str() + text.size() && std::isfinite(*value);
}

}  // namespace bbc
