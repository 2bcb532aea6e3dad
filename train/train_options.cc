#include "train/train_options.h"

namespace bbc {

void TrainOptions::Visit(OptionsVisitor& v) {
  v.Field("optimizer", optimizer);
  v.Field("learning_rate", learning_rate);
  v.Field("weight_decay", weight_decay);
  v.Field("schedule", schedule);
  v.Field("step_epochs", step_epochs);
  v.Field("gamma", gamma);
  v.Field("warmup_epochs", warmup_epochs);
  v.Field("epochs", epochs);
  v.Field("batch_size", batch_size);
  v.Field("workers", workers);
  v.Field("seed", seed);
  v.Field("device", device);
  v.Field("grad_clip", grad_clip);
  v.Field("max_nonfinite", max_nonfinite);
  v.Field("samples_per_epoch", samples_per_epoch);
  v.Field("val_samples", val_samples);
  v.Field("keep_last", keep_last);
  v.Field("max_rejected_share", max_rejected_share);
  v.Field("sample_pictures", sample_pictures);
  v.Field("fast_cache", fast_cache);
  v.Field("init", init);
}

std::string TrainOptions::Validate() const {
  return Validator("")
      .OneOf("optimizer", optimizer, {"adam", "adamw"})
      .Require(learning_rate > 0 && learning_rate < 10, "learning_rate", learning_rate, "must be in (0, 10)")
      .InRange("weight_decay", weight_decay, 0.0, 1.0)
      .OneOf("schedule", schedule, {"none", "step", "cosine"})
      .InRange("step_epochs", step_epochs, 1, 100000)
      .Require(gamma > 0 && gamma <= 1, "gamma", gamma, "must be in (0, 1]")
      .InRange("warmup_epochs", warmup_epochs, 0.0, 100000.0)
      .InRange("epochs", epochs, 1, 100000)
      .InRange("batch_size", batch_size, 1, 4096)
      .InRange("workers", workers, 0, 64)
      .AtLeast("seed", seed, 0)
      .Require(device == "cpu" || device.rfind("cuda", 0) == 0, "device", "'" + device + "'",
               "must be cpu or cuda:N")
      .InRange("grad_clip", grad_clip, 0.0, 1e9)
      .InRange("max_nonfinite", max_nonfinite, 0, 1000000)
      .AtLeast("samples_per_epoch", samples_per_epoch, 0)
      .AtLeast("val_samples", val_samples, 0)
      .InRange("keep_last", keep_last, 1, 1000)
      .InRange("max_rejected_share", max_rejected_share, 0.0, 1.0)
      .InRange("sample_pictures", sample_pictures, 0, 64)
      .message();
}

void EvalOptions::Visit(OptionsVisitor& v) {
  v.Field("protocol", protocol);
  v.Field("noise", noise);
  v.Field("confidence_threshold", confidence_threshold);
  v.Field("max_images", max_images);
  v.Field("seed", seed);
  v.Field("input", input);
  v.Field("fit_points", fit_points);
  v.Field("max_rejected_share", max_rejected_share);
}

std::string EvalOptions::Validate() const {
  return Validator("")
      .OneOf("protocol", protocol, {"random", "fast", "all"})
      .OneOf("noise", noise, {"off", "on", "both"})
      .InRange("confidence_threshold", confidence_threshold, 0.0, 1e6)
      .AtLeast("max_images", max_images, 0)
      .AtLeast("seed", seed, 0)
      .OneOf("input", input, {"real", "zero", "shuffle"})
      .OneOf("fit_points", fit_points, {"input", "disjoint"})
      .InRange("max_rejected_share", max_rejected_share, 0.0, 1.0)
      .message();
}

}  // namespace bbc
