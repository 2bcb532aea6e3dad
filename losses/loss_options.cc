#include "losses/loss_options.h"

namespace bbc {

void LossOptions::Visit(OptionsVisitor& v) {
  v.Field("depth_norm", depth_norm);
  v.Field("reduction", reduction);
  v.Field("confidence_weight", confidence_weight);
  v.Field("confidence_w0", confidence_w0);
  v.Field("confidence_scale", confidence_scale);
  v.Field("confidence_detach_error", confidence_detach_error);
  v.Field("balance_weight", balance_weight);
  v.Field("balance_eps", balance_eps);
  v.Field("span_weight", span_weight);
  v.Field("span_ridge", span_ridge);
}

std::string LossOptions::Validate() const {
  return Validator("")
      .OneOf("depth_norm", depth_norm, {"l1", "l2"})
      .OneOf("reduction", reduction, {"mean", "sum", "norm"})
      .InRange("confidence_weight", confidence_weight, 0.0, 1e6)
      .InRange("confidence_w0", confidence_w0, 0.0, 1e6)
      .OneOf("confidence_scale", confidence_scale, {"absolute", "depth", "batch"})
      .InRange("balance_weight", balance_weight, 0.0, 1e6)
      .InRange("balance_eps", balance_eps, 0.0, 1.0)
      .InRange("span_weight", span_weight, 0.0, 1e6)
      .InRange("span_ridge", span_ridge, 0.0, 1.0)
      .message();
}

}  // namespace bbc
