#include "slam_app/slam_setup.h"

#include <memory>

#include "common/check.h"
#include "common/config.h"
#include "runtime/model.h"

namespace bbc {
namespace {

// configs/slam.yaml: one section, `slam` (kept apart from the training config so that an
// exported model does not carry SLAM settings; docs/design.md, "SLAM integration").
struct SlamConfig {
  SlamOptions slam;
  void Visit(OptionsVisitor& v) { v.Section("slam", slam); }
};

}  // namespace

SlamRun NetworkRun(const std::string& model, cv::Size image_size, const std::string& engine) {
  SlamRun run;
  run.model = Model::Open(model, engine);
  run.model->InputSize(image_size);  // an input smaller than the stride is refused here
  return run;
}

SlamOptions LoadSlamOptions(const std::string& path, const std::vector<std::string>& overrides) {
  SlamConfig config;
  LoadOptions(path, overrides, VisitFn([&](OptionsVisitor& v) { config.Visit(v); }));
  const std::string invalid = config.slam.Validate();
  if (!invalid.empty()) BBC_THROW() << (path.empty() ? std::string("config") : path) << ": " << InSection("slam", invalid);
  return config.slam;
}


}  // namespace bbc
