#include "slam_app/ablation.h"

#include <limits>
#include <map>
#include <utility>

#include "common/table.h"
#include "data/dataset.h"
#include "data/synth_dataset.h"
#include "slam_app/slam_setup.h"

namespace bbc {

const std::vector<AblationRow>& AblationRows() {
  static const std::vector<AblationRow> rows = {
      {"Sp (map points)", "qu", "Sp", false, "frames"},
      {"Qu-R", "qu", "network fit", false, "frames"},
      {"+B", "b", "network fit", false, "frames"},
      {"+B,C", "full", "network fit", true, "frames"},
      {"+full (LBA + GBA)", "full", "after GBA", true, "keyframes_final"},
      {"+full,M (marginalization)", "full_m", "after GBA", true, "keyframes_final"},
      {"linear fill (baseline)", "qu", "linear fill", false, "frames"},
      {"linear fill, +B,C's confident pixels", "full", "linear fill", true, "frames"},
  };
  return rows;
}

AblationTables RunAblation(const AblationInputs& in, const std::string& dir, const std::function<void()>& after_run) {
  const std::vector<AblationRow>& rows = AblationRows();
  // Per row, per sequence: (depth RMSE, APE RMSE).
  std::vector<std::vector<std::pair<double, double>>> cells(rows.size());
  for (int k = 0; k < in.sequences; ++k) {
    DatasetOptions data;
    data.kind = "tum";
    data.path = synth::WriteSynthSequence(in.world, in.frames, in.seed + k, dir + "/sequence_" + std::to_string(k));
    const auto sequence = OpenDataset(data);
    const cv::Size size = sequence->Get(0).image.size();
    std::map<std::string, Json> metrics;
    for (const std::string name : {"qu", "b", "full", "full_m"}) {
      SlamOptions options = in.slam;
      options.global_ba = name == "full" || name == "full_m";
      options.optimizer.marginalize = name == "full_m";
      SlamRun run = NetworkRun(name == "qu" ? in.model_qu : name == "b" ? in.model_b : in.model_bc, size);
      run.sequence = sequence.get();
      run.ground_truth_mesh = data.path + "/mesh.ply";
      run.out = dir + "/runs/sequence_" + std::to_string(k) + "_" + name;
      metrics[name] = RunSlam(run, options).metrics;
      if (after_run) after_run();
    }
    for (size_t r = 0; r < rows.size(); ++r) {
      const Json& m = metrics.at(rows[r].run);
      const double rmse = m.at("depth").at(rows[r].stage).at(rows[r].confident ? "confident" : "all").at("rmse_m");
      // A run with fewer than 3 (key)frames has no APE: NaN, written as "nan".
      const bool has_ape = m.contains("ape") && m.at("ape").contains(rows[r].ape);
      cells[r].emplace_back(rmse, has_ape ? m.at("ape").at(rows[r].ape).at("rmse").get<double>()
                                          : std::numeric_limits<double>::quiet_NaN());
    }
  }
  std::vector<std::string> header = {"row"}, csv_header = {"row"};
  for (int k = 0; k < in.sequences; ++k) {
    header.push_back("seq " + std::to_string(k) + " depth RMSE (m)");
    header.push_back("seq " + std::to_string(k) + " APE (m)");
    csv_header.push_back("seq" + std::to_string(k) + "_depth_rmse_m");
    csv_header.push_back("seq" + std::to_string(k) + "_ape_m");
  }
  header.insert(header.end(), {"mean depth RMSE (m)", "mean APE (m)"});
  csv_header.insert(csv_header.end(), {"mean_depth_rmse_m", "mean_ape_m"});
  Table md(header), csv(csv_header);
  for (size_t r = 0; r < rows.size(); ++r) {
    std::vector<std::string> md_row = {rows[r].name}, csv_row = {rows[r].name};
    double depth = 0, ape = 0;
    for (const auto& [d, a] : cells[r]) {
      md_row.insert(md_row.end(), {Table::Format("%.4f", d), Table::Format("%.4f", a)});
      csv_row.insert(csv_row.end(), {Table::Format("%.6f", d), Table::Format("%.6f", a)});
      depth += d / in.sequences;
      ape += a / in.sequences;
    }
    md_row.insert(md_row.end(), {Table::Format("%.4f", depth), Table::Format("%.4f", ape)});
    csv_row.insert(csv_row.end(), {Table::Format("%.6f", depth), Table::Format("%.6f", ape)});
    md.AddRow(std::move(md_row));
    csv.AddRow(std::move(csv_row));
  }
  AblationTables tables;
  tables.markdown =
      md.Markdown() +
      "\nDepth RMSE over the keyframes against the ground-truth depth: all pixels for Sp (at the map points), "
      "Qu-R, +B and the first linear-fill row; confident pixels (confidence > slam.optimizer.min_confidence) from "
      "+B,C on and in the last row (the fill on the pixels +B,C keeps). "
      "APE: every frame of the front end, or the keyframes after GBA for the +full rows (" +
      std::string(in.slam.frontend.Mode() == FrontendMode::kMono ? "Sim(3) alignment; depths median-scaled per keyframe, the monocular "
                                                    "map's scale being free"
                                                  : "SE(3) alignment") +
      "). Front end: " + in.slam.frontend.mode + ".\n";
  tables.csv = csv.Csv();
  return tables;
}

}  // namespace bbc
