#include "net/tensor_check.h"

#include <sstream>
#include <string>

#include "common/check.h"

namespace bbc {

void CheckShape(const torch::Tensor& t, std::vector<int64_t> expected, const char* what) {
  bool ok = t.defined() && t.dim() == static_cast<int64_t>(expected.size());
  for (size_t i = 0; ok && i < expected.size(); ++i) ok = expected[i] < 0 || t.size(i) == expected[i];
  if (ok) return;
  std::ostringstream s;
  s << what << ": expected shape [";
  for (size_t i = 0; i < expected.size(); ++i) s << (i ? ", " : "") << (expected[i] < 0 ? std::string("*") : std::to_string(expected[i]));
  s << "], got " << (t.defined() ? "[" : "undefined");
  if (t.defined()) {
    for (int64_t i = 0; i < t.dim(); ++i) s << (i ? ", " : "") << t.size(i);
    s << "]";
  }
  throw Error(s.str());
}

}  // namespace bbc
