#include "train/checkpoint.h"

#include <cstdio>
#include <filesystem>

#include "common/check.h"
#include "common/file_util.h"
#include "common/config.h"
#include "common/zip_check.h"

namespace bbc {
namespace {

// c10 messages carry a backtrace after the first line.
std::string FirstLine(const c10::Error& e) {
  const std::string text = e.what_without_backtrace();
  return text.substr(0, text.find('\n'));
}

torch::Tensor Scalar(double v) { return torch::tensor({v}, torch::kDouble); }
double ScalarOf(torch::serialize::InputArchive& a, const char* key) {
  torch::Tensor t;
  a.read(key, t);
  return t.item<double>();
}

}  // namespace

void SaveCheckpoint(const std::string& path, BBCNet& model, torch::optim::Optimizer* optimizer,
                    const CheckpointState& state) {
  torch::serialize::OutputArchive archive;
  torch::serialize::OutputArchive model_archive, optimizer_archive;
  model->save(model_archive);
  archive.write("model", model_archive);
  if (optimizer != nullptr) {
    optimizer->save(optimizer_archive);
    archive.write("optimizer", optimizer_archive);
  }
  archive.write("format", torch::IValue(std::string("bbc-checkpoint-1")));
  archive.write("step", Scalar(static_cast<double>(state.step)));
  archive.write("nonfinite", Scalar(static_cast<double>(state.nonfinite)));
  archive.write("best_val_rmse", Scalar(state.best_val_rmse));
  archive.write("config", torch::IValue(state.config_yaml));
  archive.write("torch_rng", at::detail::getDefaultCPUGenerator().get_state());
  // One temporary name pattern for every checkpoint of the folder, so that what a killed run
  // left is found and removed (RemoveStaleLeftovers) by the next save there.
  const std::filesystem::path target(path);
  const std::string folder = target.has_parent_path() ? target.parent_path().string() : ".";
  RemoveStaleLeftovers(folder, ".checkpoint.tmp-");
  const std::string temp = folder + "/.checkpoint.tmp-" + UniqueSuffix();
  // Held until it is in place (LibTorch rewrites the same file: the lock stays on it).
  const HeldPath held(temp, /*folder=*/false);
  try {
    archive.save_to(temp);
  } catch (const c10::Error& e) {
    std::remove(temp.c_str());
    BBC_THROW() << path << ": cannot write checkpoint: " << FirstLine(e);
  }
  if (std::rename(temp.c_str(), path.c_str()) != 0) {
    std::remove(temp.c_str());
    BBC_THROW() << path << ": cannot move the checkpoint into place";
  }
}

namespace {

void Open(torch::serialize::InputArchive& archive, const std::string& path) {
  if (!std::filesystem::is_regular_file(path)) BBC_THROW() << path << ": checkpoint not found";
  // LibTorch does not check the archive's CRCs and can crash on corrupt contents (common/zip_check.h).
  CheckZipFile(path, "checkpoint");
  try {
    archive.load_from(path);
    c10::IValue format;
    if (!archive.try_read("format", format) || !format.isString() ||
        format.toStringRef() != "bbc-checkpoint-1") {
      BBC_THROW() << path << ": not a BBC-Net checkpoint";
    }
  } catch (const Error&) {
    throw;
  } catch (const std::exception&) {
    // c10::Error, and torch::jit::ErrorReport (a std::exception with a multi-line message) for
    // a corrupt TorchScript type name in the archive (found by fuzz_checkpoint).
    BBC_THROW() << path << ": corrupt or truncated checkpoint";
  }
}

CheckpointState ReadState(torch::serialize::InputArchive& archive, const std::string& path) {
  CheckpointState state;
  try {
    state.step = static_cast<int64_t>(ScalarOf(archive, "step"));
    state.nonfinite = static_cast<int64_t>(ScalarOf(archive, "nonfinite"));
    state.best_val_rmse = ScalarOf(archive, "best_val_rmse");
    c10::IValue config;
    archive.read("config", config);
    if (!config.isString()) BBC_THROW() << path << ": checkpoint's 'config' is not text (corrupt checkpoint?)";
    state.config_yaml = config.toStringRef();
  } catch (const Error&) {
    throw;
  } catch (const std::exception&) {
    BBC_THROW() << path << ": corrupt checkpoint state (step / nonfinite / best_val_rmse / config)";
  }
  return state;
}

}  // namespace

CheckpointState ReadCheckpointState(const std::string& path) {
  torch::serialize::InputArchive archive;
  Open(archive, path);
  return ReadState(archive, path);
}

namespace {

// The network (and optimizer, and LibTorch's random state) from an opened checkpoint.
void LoadInto(torch::serialize::InputArchive& archive, const std::string& path, BBCNet& model,
              torch::optim::Optimizer* optimizer) {
  // Module::load replaces tensors whatever their shape: compare shapes ourselves.
  std::vector<std::pair<std::string, std::vector<int64_t>>> shapes;
  for (const auto& p : model->named_parameters()) shapes.emplace_back(p.key(), p.value().sizes().vec());
  for (const auto& b : model->named_buffers()) shapes.emplace_back(b.key(), b.value().sizes().vec());
  try {
    torch::serialize::InputArchive model_archive;
    archive.read("model", model_archive);
    model->load(model_archive);
    size_t k = 0;
    for (const auto& p : model->named_parameters()) {
      if (p.value().sizes().vec() != shapes[k++].second) {
        BBC_THROW() << path << ": checkpoint does not fit this network ('" << p.key() << "' has another shape)";
      }
    }
    if (optimizer != nullptr) {
      torch::serialize::InputArchive optimizer_archive;
      archive.read("optimizer", optimizer_archive);
      optimizer->load(optimizer_archive);
    }
    torch::Tensor rng;
    archive.read("torch_rng", rng);
    at::Generator generator = at::detail::getDefaultCPUGenerator();
    generator.set_state(rng);
  } catch (const c10::Error& e) {
    BBC_THROW() << path << ": checkpoint does not fit this network/optimizer (" << FirstLine(e)
                << ")";
  } catch (const Error&) {
    throw;
  } catch (const std::exception& e) {
    BBC_THROW() << path << ": corrupt checkpoint (" << OneLine(e.what()) << ")";
  }
}

}  // namespace

CheckpointState LoadCheckpoint(const std::string& path, BBCNet& model, torch::optim::Optimizer* optimizer) {
  torch::serialize::InputArchive archive;
  Open(archive, path);
  LoadInto(archive, path, model, optimizer);
  return ReadState(archive, path);
}

BBCNet LoadModel(const std::string& path, ProjectConfig* config) {
  // One read of the file: the stored config says which network to build, then its weights load.
  torch::serialize::InputArchive archive;
  Open(archive, path);
  const CheckpointState state = ReadState(archive, path);
  ProjectConfig stored;
  LoadOptionsFromText(state.config_yaml, path + " (stored config)", {}, stored);
  const std::string invalid = stored.net.Validate();
  if (!invalid.empty()) throw Error(path + " (stored config): " + InSection("net", invalid));
  BBCNet model(stored.net);
  LoadInto(archive, path, model, nullptr);
  model->eval();
  if (config != nullptr) *config = stored;
  return model;
}

}  // namespace bbc
