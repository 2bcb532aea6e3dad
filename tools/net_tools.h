#pragma once

// The LibTorch-side commands (`bbc info`, `train`, `eval`, `export`), kept out of bbc.cc so
// that only this translation unit of tools/ includes torch. The benchmarks are in bench/.

#include <string>

#include "common/json_io.h"
#include "train/project_config.h"

namespace bbc {

// torch::set_num_threads (intra-op); called from --threads.
void SetTorchThreads(int threads);

// Parameters, FLOPs, input and output shapes of the configured network at height × width.
Json NetInfo(const ProjectConfig& config, int height, int width);

// `bbc train`: trains and prints a summary line.
void RunTrainCommand(const ProjectConfig& config, const std::string& out, const std::string& resume,
                     int64_t max_steps);
// `bbc eval`: evaluates a checkpoint on config.data; writes eval.md and eval.csv into `out`
// and prints the Markdown table.
// `out` is staged (StagingDir): an existing folder is an error unless `overwrite`, and then
// replaced only when bbc wrote it.
void RunEvalCommand(const ProjectConfig& config, const std::string& model, const std::string& out,
                    bool overwrite = false);

// `bbc eval --transfer`: the model on the held-out rooms of its training world, the unseen
// world's sequences under `unseen` and the real frames under `real_frames` (each optional but
// the first; train/eval_suite.h); writes eval.md, eval.csv and pictures/ (the first frames of
// every set: input with points, ground truth, network, linear fill, errors, confidence,
// bases) into `out` and prints the tables.
void RunTransferEvalCommand(const ProjectConfig& config, const std::string& model,
                            const std::string& unseen, const std::string& real_frames, const std::string& out,
                            bool overwrite = false);

// `bbc export`: from a checkpoint, or (checkpoint empty) freshly initialized weights of
// config.net seeded by config.train.seed; format onnx, torchscript or both.
// `out` is staged (StagingDir): both model files appear together; an existing folder is an
// error unless `overwrite`, and then replaced only when bbc wrote it.
void RunExportCommand(const ProjectConfig& config, const std::string& checkpoint, const std::string& format,
                      const std::string& out, bool overwrite = false);

}  // namespace bbc
