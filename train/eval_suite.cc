#include "train/eval_suite.h"

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <sstream>

#include "common/check.h"
#include "common/table.h"

namespace bbc {
namespace {

namespace fs = std::filesystem;

bool IsTumSequence(const fs::path& folder) {
  std::error_code ec;
  return fs::exists(folder / "rgb.txt", ec) && fs::exists(folder / "depth.txt", ec);
}

// The tum-kind parts of a folder that is a TUM sequence or holds several (sorted by name).
std::vector<DatasetOptions> TumParts(const std::string& path, const std::vector<double>& intrinsics, const char* flag) {
  std::error_code ec;
  if (!fs::is_directory(path, ec)) BBC_THROW() << flag << " " << path << ": not a folder";
  std::vector<std::string> folders;
  if (IsTumSequence(path)) {
    folders.push_back(path);
  } else {
    for (const auto& e : fs::directory_iterator(path, ec)) {
      if (e.is_directory() && IsTumSequence(e.path())) folders.push_back(e.path().string());
    }
    std::sort(folders.begin(), folders.end());
  }
  if (folders.empty()) BBC_THROW() << flag << " " << path << ": no TUM sequence (a folder with rgb.txt and depth.txt) in it";
  std::vector<DatasetOptions> parts;
  for (const std::string& f : folders) {
    DatasetOptions d;
    d.kind = "tum";
    d.path = f;
    d.intrinsics = intrinsics;
    parts.push_back(d);
  }
  return parts;
}

double LinearRmse(const std::vector<EvalRow>& rows, const EvalRow& r) {
  for (const EvalRow& b : rows) {
    if (b.method == "linear fill" && b.protocol == r.protocol && b.noise == r.noise) return b.all.rmse;
  }
  return 0.0;
}

}  // namespace

const std::vector<RealFrameFolder>& RealFrameFolders() {
  // The cameras their sources publish (docs/formats.md, "Real frames").
  static const std::vector<RealFrameFolder> folders = {
      {"tum-desk", {520.9, 521.0, 325.1, 249.7}, "real Kinect frames of an office desk (TUM RGB-D)"},
      {"icl-living-room", {481.2, 480.0, 319.5, 239.5}, "a living room of another group's ray tracer (ICL-NUIM)"},
  };
  return folders;
}

std::vector<EvalSet> TransferSets(const ProjectConfig& trained, const std::string& unseen, const std::string& real_frames) {
  std::vector<EvalSet> sets;
  EvalSet own;
  own.name = "held-out rooms of the training world";
  DatasetOptions held_out = trained.data;
  held_out.split = "test";
  own.what = held_out.kind == "synth-stream" ? "rooms of the training stream's test key, never trained on"
                                             : "the test split of " + held_out.kind + " " + held_out.path;
  own.parts.push_back(held_out);
  sets.push_back(own);
  if (!unseen.empty()) {
    EvalSet u;
    u.name = "unseen world";
    u.what = "rooms of the independently written unseen world (bbc synth --world unseen)";
    u.parts = TumParts(unseen, {}, "--unseen");
    sets.push_back(u);
  }
  if (!real_frames.empty()) {
    std::error_code ec;
    if (!fs::is_directory(real_frames, ec)) BBC_THROW() << "--real-frames " << real_frames << ": not a folder";
    const size_t before = sets.size();
    for (const RealFrameFolder& f : RealFrameFolders()) {
      const fs::path folder = fs::path(real_frames) / f.folder;
      if (!fs::is_directory(folder, ec)) continue;
      EvalSet r;
      r.name = std::string("real: ") + f.folder;
      r.what = f.what;
      r.parts = TumParts(folder.string(), f.intrinsics, "--real-frames");
      sets.push_back(r);
    }
    if (sets.size() == before) {
      std::string known;
      for (const RealFrameFolder& f : RealFrameFolders()) known += (known.empty() ? "" : " or ") + std::string(f.folder) + "/";
      BBC_THROW() << "--real-frames " << real_frames << ": holds no " << known;
    }
  }
  return sets;
}

std::vector<EvalSetResult> EvaluateSets(const EvalModel& model, const ProjectConfig& config,
                                        const std::vector<EvalSet>& sets, int pictures, const SetPictureFn& picture) {
  // The network, fit, loss and geometry are the model's; a stream renders its training world.
  ProjectConfig used = config;
  used.net = model.trained.net;
  used.fit = model.trained.fit;
  used.loss = model.trained.loss;
  used.augment = model.trained.augment;
  used.synth = model.trained.synth;
  const auto settings = EvalSettings(used.eval);
  std::vector<std::unique_ptr<Dataset>> datasets;
  int64_t total = 0;
  for (const EvalSet& set : sets) {
    std::vector<std::unique_ptr<Dataset>> parts;
    for (const DatasetOptions& part : set.parts) {
      parts.push_back(OpenDataset(part, &used.synth));
      if (parts.back()->streamed()) BBC_THROW() << set.name << ": a training stream has no end (use its test split)";
    }
    datasets.push_back(ConcatDatasets(std::move(parts)));
    const size_t n = datasets.back()->size();
    total += static_cast<int64_t>(settings.size()) * (used.eval.max_images > 0 ? std::min<size_t>(used.eval.max_images, n) : n);
  }
  ProgressBar progress("eval", total, "images");
  std::vector<EvalSetResult> results;
  for (size_t k = 0; k < sets.size(); ++k) {
    EvalSetResult r;
    r.set = sets[k];
    r.frames = datasets[k]->size();
    used.data = sets[k].parts.front();  // the kind decides the evaluation geometry (EvalGeometry)
    r.rows = Evaluate(model.forward, *datasets[k], used, settings, used.eval.max_images, &progress, pictures,
                      picture ? PictureFn([&, k](int i, const EvalPicture& p) { picture(k, i, p); }) : PictureFn());
    if (r.rows.empty() || r.rows[0].images == 0) BBC_THROW() << sets[k].name << ": no frame could be evaluated";
    results.push_back(r);
  }
  progress.Finish();
  return results;
}

std::string SuiteMarkdown(const std::vector<EvalSetResult>& results) {
  std::ostringstream s;
  Table summary({"set", "frames", "protocol", "noise", "network RMSE (m)", "nearest fill", "linear fill", "network × linear fill",
                 "δ1 network / linear"});
  for (const EvalSetResult& r : results) {
    for (const EvalRow& row : r.rows) {
      if (row.method != "network") continue;
      double nearest = 0;
      for (const EvalRow& b : r.rows) {
        if (b.method == "nearest fill" && b.protocol == row.protocol && b.noise == row.noise) nearest = b.all.rmse;
      }
      const double linear = LinearRmse(r.rows, row);
      double linear_delta1 = 0;
      for (const EvalRow& b : r.rows) {
        if (b.method == "linear fill" && b.protocol == row.protocol && b.noise == row.noise) linear_delta1 = b.all.delta1;
      }
      summary.AddRow({r.set.name, std::to_string(row.images), row.protocol, row.noise ? "with" : "without",
                      Table::Format("%.4f", row.all.rmse), Table::Format("%.4f", nearest), Table::Format("%.4f", linear),
                      Table::Format("**%.3f**", linear > 0 ? row.all.rmse / linear : 0.0),
                      Table::Format("%.3f / %.3f", row.all.delta1, linear_delta1)});
    }
  }
  s << "## Summary: the network against the fills of the same points on data it never trained on\n\n" << summary.Markdown();
  for (const EvalSetResult& r : results) {
    s << "\n## " << r.set.name << ": " << r.set.what << " (" << r.frames << " frames";
    for (size_t k = 0; k < r.set.parts.size() && k < 4; ++k) {
      if (!r.set.parts[k].path.empty()) s << (k ? ", " : "; ") << r.set.parts[k].path;
    }
    if (r.set.parts.size() > 4) s << ", …";
    s << ")\n\n" << EvalMarkdown(r.rows);
  }
  return s.str();
}

std::string SuiteCsv(const std::vector<EvalSetResult>& results) {
  std::ostringstream s;
  for (size_t k = 0; k < results.size(); ++k) {
    std::istringstream csv(EvalCsv(results[k].rows));
    std::string line;
    for (bool header = true; std::getline(csv, line); header = false) {
      if (header) {
        if (k == 0) s << "set," << line << "\n";
        continue;
      }
      s << "\"" << results[k].set.name << "\"," << line << "\n";
    }
  }
  return s.str();
}

}  // namespace bbc
