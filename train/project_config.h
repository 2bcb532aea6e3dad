#pragma once

// The whole configuration of the `bbc` tool: one section per library. Every command
// loads a complete config, so a key unknown to all sections is an error wherever it is.

#include "common/options.h"
#include "data/augment.h"
#include "data/dataset.h"
#include "data/sparse.h"
#include "data/synth_dataset.h"
#include "losses/loss_options.h"
#include "net/net_options.h"
#include "train/train_options.h"

namespace bbc {

struct ProjectConfig {
  // The synthetic world (bbc synth, bbc demo).
  synth::SynthOptions synth;
  // The dataset to read (bbc data, training, evaluation).
  DatasetOptions data;
  // Sparse-depth protocol.
  SparseOptions sparse;
  // Training augmentation.
  AugmentOptions augment;
  // The network.
  NetOptions net;
  // The least-squares fit of the basis weights.
  FitOptions fit;
  // The training loss.
  LossOptions loss;
  // The trainer.
  TrainOptions train;
  // Evaluation (bbc eval, per-epoch validation).
  EvalOptions eval;

  void Visit(OptionsVisitor& v) {
    v.Section("synth", synth);
    v.Section("data", data);
    v.Section("sparse", sparse);
    v.Section("augment", augment);
    v.Section("net", net);
    v.Section("fit", fit);
    v.Section("loss", loss);
    v.Section("train", train);
    v.Section("eval", eval);
  }
  std::string Validate() const {
    return Validator("")
        .Section("synth", synth.Validate())
        .Section("data", data.Validate())
        .Section("sparse", sparse.Validate())
        .Section("augment", augment.Validate())
        .Section("net", net.Validate())
        .Section("fit", fit.Validate())
        .Section("loss", loss.Validate())
        .Section("train", train.Validate())
        .Section("eval", eval.Validate())
        .message();
  }
};

}  // namespace bbc
