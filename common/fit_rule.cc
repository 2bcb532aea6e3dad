#include "common/fit_rule.h"

namespace bbc {

void FitRule::Visit(OptionsVisitor& v) {
  v.Field("ridge", ridge);
  v.Field("underdetermined", underdetermined);
  v.Field("robust_iterations", robust_iterations);
  v.Field("huber_relative", huber_relative);
}

std::string FitRule::Validate() const {
  return Validator("")
      .InRange("ridge", ridge, 0.0, 1.0)
      .OneOf("underdetermined", underdetermined, {"ridge", "error"})
      .InRange("robust_iterations", robust_iterations, 0, 20)
      .InRange("huber_relative", huber_relative, 1e-4, 10.0)
      .message();
}

}  // namespace bbc
