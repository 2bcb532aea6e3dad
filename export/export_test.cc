// Export: ONNX (through OpenCV DNN) and TorchScript (through LibTorch, and PyTorch) equal
// the eager forward; metadata round trip; bad model files and inputs give clear errors.

#include <gtest/gtest.h>

#include <map>
#include <torch/torch.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <onnx/onnx_pb.h>

#include "common/check.h"
#include "common/config.h"
#include "common/file_util.h"
#include "export/export_model.h"
#include "runtime/inference_worker.h"
#include "runtime/predictor.h"
#ifdef BBC_RUNTIME_TORCHSCRIPT
#include "runtime/torchscript.h"
#endif
#include "tests/support/test_support.h"
#include "train/project_config.h"

namespace bbc {
namespace {

#ifdef BBC_RUNTIME_TORCHSCRIPT
// The runtime opens model.pt through BBCNet::runtime_torchscript.
[[maybe_unused]] const bool kTorchScript = (EnableTorchScriptModels(), true);
#endif

using testing_support::ThrowsErrorWith;

using testing_support::FreshDir;

ProjectConfig Config(const std::string& name, const std::vector<std::string>& overrides = {}) {
  ProjectConfig config;
  LoadOptions(std::string(BBC_SOURCE_DIR) + "/configs/" + name + ".yaml", overrides, config);
  return config;
}

// A network in eval mode whose batch norms have non-trivial statistics and affine terms, so
// that folding them is really tested.
BBCNet MakeNet(const NetOptions& options, uint64_t seed) {
  torch::manual_seed(seed);
  BBCNet net(options);
  torch::NoGradGuard no_grad;
  for (auto& m : net->modules(false)) {
    if (auto* bn = m->as<torch::nn::BatchNorm2dImpl>()) {
      bn->running_mean.uniform_(-0.2, 0.2);
      bn->running_var.uniform_(0.5, 2.0);
      bn->weight.uniform_(0.5, 1.5);
      bn->bias.uniform_(-0.1, 0.1);
    }
  }
  net->eval();
  return net;
}

// Deterministic inputs (also computed in the PyTorch check below).
cv::Mat TestImage(int h, int w) {
  cv::Mat gray(h, w, CV_8UC1);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) gray.at<uint8_t>(y, x) = static_cast<uint8_t>((x * 7 + y * 13) % 256);
  return gray;
}
cv::Mat TestSparse(int h, int w) {
  cv::Mat sparse(h, w, CV_32FC1, cv::Scalar(0));
  for (int y = 0; y < h; y += 7)
    for (int x = 0; x < w; x += 5) sparse.at<float>(y, x) = 1.0f + 0.01f * x;
  return sparse;
}

torch::Tensor ToTensor(const cv::Mat& m) {
  cv::Mat f;
  m.convertTo(f, CV_32F);
  return torch::from_blob(f.data, {1, 1, f.rows, f.cols}, torch::kFloat).clone();
}

// max |a − b| / max |b| over all bases and the confidence.
double RelativeError(const BasisDepth& got, const BBCNetOutput& want) {
  double max_diff = 0, max_ref = 0;
  auto compare = [&](const cv::Mat& a, const torch::Tensor& b) {
    const torch::Tensor t = torch::from_blob(a.clone().data, {a.rows, a.cols}, torch::kFloat).clone();
    max_diff = std::max(max_diff, (t - b).abs().max().item<double>());
    max_ref = std::max(max_ref, b.abs().max().item<double>());
  };
  for (int i = 0; i < got.num_bases(); ++i) compare(got.bases[i], want.bases[0][i]);
  if (want.confidence.defined()) compare(got.confidence, want.confidence[0][0]);
  return max_diff / std::max(max_ref, 1e-12);
}

struct Case {
  std::string config;
  std::vector<cv::Size> sizes;
  std::vector<std::string> overrides = {};
  std::string label = config;
};

class ExportEquality : public ::testing::TestWithParam<Case> {};

TEST_P(ExportEquality, OnnxAndTorchScriptEqualEagerForward) {
  const Case& c = GetParam();
  ProjectConfig config = Config(c.config, c.overrides);
  BBCNet net = MakeNet(config.net, 3);
  const std::string dir = FreshDir("export_" + c.label, false);
  ExportModel(net, OptionsToYaml(config), "both", dir);
  // model.onnx through each engine of the runtime (XNNPACK, OpenCV DNN), model.pt.
  std::vector<std::pair<std::string, std::string>> runs = {{"model.onnx", "opencv-dnn"}, {"model.pt", "auto"}};
  if (Predictor::HasEngine("xnnpack")) runs.push_back({"model.onnx", "xnnpack"});
  std::map<std::string, std::vector<BasisDepth>> outputs;
  for (const auto& [file, engine] : runs) {
    auto predictor = Predictor::Open(dir + "/" + file, engine);
    EXPECT_EQ(predictor->info().backend, file == "model.onnx" ? "onnx" : "torchscript");
    if (engine != "auto") {
      EXPECT_EQ(predictor->info().engine, engine);
    }
    for (const cv::Size& size : c.sizes) {
      const cv::Mat gray = TestImage(size.height, size.width), sparse = TestSparse(size.height, size.width);
      BBCNetOutput want;
      {
        torch::NoGradGuard no_grad;
        want = net->forward(ToTensor(gray), ToTensor(sparse));
      }
      const BasisDepth got = predictor->Predict(gray, sparse);
      ASSERT_EQ(got.num_bases(), config.net.num_bases);
      ASSERT_EQ(got.size(), size);
      ASSERT_EQ(got.has_confidence(), config.net.confidence_head);
      const double error = RelativeError(got, want);
      std::cout << c.label << " " << file << " (" << predictor->info().engine << ") " << size << " relative error " << error << "\n";
      EXPECT_LT(error, 1e-4) << c.label << " " << file << " at " << size;
      outputs[engine].push_back(got);
    }
  }
  // The XNNPACK engine equals OpenCV DNN's output within 1e-4 relative.
  for (size_t k = 0; k < outputs["xnnpack"].size(); ++k) {
    const BasisDepth &x = outputs["xnnpack"][k], &o = outputs["opencv-dnn"][k];
    double diff = 0, ref = 0;
    for (int i = 0; i < x.num_bases(); ++i) {
      diff = std::max(diff, cv::norm(x.bases[i], o.bases[i], cv::NORM_INF));
      ref = std::max(ref, cv::norm(o.bases[i], cv::NORM_INF));
    }
    if (o.has_confidence()) {
      diff = std::max(diff, cv::norm(x.confidence, o.confidence, cv::NORM_INF));
      ref = std::max(ref, cv::norm(o.confidence, cv::NORM_INF));
    }
    EXPECT_LT(diff / std::max(ref, 1e-12), 1e-4) << c.label << " size " << k << ": XNNPACK against OpenCV DNN";
  }
}

INSTANTIATE_TEST_SUITE_P(Networks, ExportEquality,
                         ::testing::Values(Case{"tiny", {{64, 48}, {96, 64}, {70, 50}}},
                                           // The fill as a model input, in the first basis and scaling every basis.
                                           Case{"tiny", {{70, 50}}, {"net.input_fill=linear", "net.fill_basis=none"}, "tiny_fill_input"},
                                           Case{"tiny", {{70, 50}}, {"net.input_fill=nearest", "net.fill_basis=add"}, "tiny_fill_add"},
                                           Case{"tiny", {{64, 48}}, {"net.input_fill=linear", "net.fill_basis=scale"}, "tiny_fill_scale"},
                                           Case{"tiny_qu2020", {{64, 48}}},
                                           Case{"bbcnet_nyu", {{64, 48}, {80, 64}}}),
                         [](const auto& info) { return info.param.label; });

TEST(Export, MetadataRoundTrip) {
  ProjectConfig config = Config("tiny");
  // A fit rule other than the defaults: the runtime must read the model's own (ModelInfo::fit).
  config.fit.ridge = 1e-4;
  config.fit.robust_iterations = 3;
  config.fit.huber_relative = 0.1;
  config.fit.underdetermined = "error";
  BBCNet net = MakeNet(config.net, 1);
  const std::string dir = FreshDir("export_meta", false);
  const std::string yaml = OptionsToYaml(config);
  ExportModel(net, yaml, "both", dir);
  const ExportGraph graph = BuildExportGraph(net, yaml);
  // Folding turns each batch norm's 2·C parameters into the convolution's C biases.
  int64_t bn_channels = 0;
  for (auto& m : net->modules(false)) {
    if (auto* bn = m->as<torch::nn::BatchNorm2dImpl>()) bn_channels += bn->options.num_features();
  }
  EXPECT_EQ(graph.NumParameters(), net->NumParameters() - bn_channels);
  for (const std::string file : {"model.onnx", "model.pt"}) {
    auto p = Predictor::Open(dir + "/" + file);
    EXPECT_EQ(p->info().metadata, graph.metadata) << file;
    EXPECT_EQ(p->info().num_bases, config.net.num_bases);
    EXPECT_EQ(p->info().stride, config.net.Stride());
    EXPECT_TRUE(p->info().has_confidence);
    EXPECT_EQ(p->info().fit.ridge, 1e-4) << file;
    EXPECT_EQ(p->info().fit.robust_iterations, 3) << file;
    EXPECT_EQ(p->info().fit.huber_relative, 0.1) << file;
    EXPECT_TRUE(p->info().fit.RefusesUnderdetermined()) << file;
    // The stored config loads back into the same network options.
    ProjectConfig back;
    LoadOptionsFromText(p->info().metadata.at("bbc.config"), file, {}, back);
    EXPECT_EQ(back.net.decoder_channels, config.net.decoder_channels);
  }
  // Without a stored config: the default rule. With an invalid fit section: an error naming
  // the file and the key.
  const std::string bare = FreshDir("export_meta_bare", false);
  ExportModel(net, "", "onnx", bare);
  EXPECT_EQ(Predictor::Open(bare + "/model.onnx")->info().fit.robust_iterations, FitRule().robust_iterations);
  config.fit.robust_iterations = 99;
  const std::string bad = FreshDir("export_meta_bad_fit", false);
  ExportModel(net, OptionsToYaml(config), "onnx", bad);
  EXPECT_TRUE(ThrowsErrorWith([&] { Predictor::Open(bad + "/model.onnx"); },
                              bad + "/model.onnx (bbc.config): fit.robust_iterations = 99: must be in [0, 20]"));
}

TEST(Export, GroupNormIsRefusedWithAClearError) {
  ProjectConfig config = Config("tiny");
  config.net.norm = "group";
  BBCNet net(config.net);
  const std::string dir = FreshDir("export_group", false);
  try {
    ExportModel(net, "", "onnx", dir);
    FAIL() << "expected an error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("net.norm"), std::string::npos) << e.what();
  }
  EXPECT_FALSE(std::filesystem::exists(dir + "/model.onnx"));
}

void ExpectOpenError(const std::string& path, const std::string& needle) {
  try {
    Predictor::Open(path);
    FAIL() << "expected an error for " << path;
  } catch (const Error& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find(path), std::string::npos) << what;
    EXPECT_NE(what.find(needle), std::string::npos) << what;
    EXPECT_EQ(what.find('\n'), std::string::npos) << "one line: " << what;
  }
}

TEST(Export, BadModelFilesGiveClearErrors) {
  ProjectConfig config = Config("tiny");
  BBCNet net = MakeNet(config.net, 2);
  const std::string dir = FreshDir("export_bad", false);
  ExportModel(net, "", "both", dir);
  const std::string onnx = ReadFile(dir + "/model.onnx"), pt = ReadFile(dir + "/model.pt");
  ExpectOpenError(dir + "/missing.onnx", "missing.onnx");
  WriteFileAtomic(dir + "/garbage.onnx", std::string(1000, '\xff'));
  ExpectOpenError(dir + "/garbage.onnx", "ONNX");
  for (double share : {0.5, 0.999}) {
    const std::string name = dir + "/truncated_" + std::to_string(share) + ".onnx";
    WriteFileAtomic(name, onnx.substr(0, static_cast<size_t>(onnx.size() * share)));
    ExpectOpenError(name, "");
  }
  WriteFileAtomic(dir + "/truncated.pt", pt.substr(0, pt.size() / 2));
  ExpectOpenError(dir + "/truncated.pt", "TorchScript");
  WriteFileAtomic(dir + "/empty.onnx", "");
  ExpectOpenError(dir + "/empty.onnx", "empty");
}

// A tensor whose data is shorter or longer than its shape passes protobuf and the ONNX
// checker; OpenCV DNN 4.6 then copies shape × type bytes out of it (a heap overflow found by
// fuzz_model). The runtime refuses it first (runtime/predictor.cc, CheckTensorSizes).
TEST(Export, TensorsWhoseDataDoesNotFitTheirShapeAreRefused) {
  ProjectConfig config = Config("tiny");
  BBCNet net = MakeNet(config.net, 2);
  const std::string dir = FreshDir("export_tensor_sizes", false);
  ExportModel(net, "", "onnx", dir);
  onnx::ModelProto model;
  ASSERT_TRUE(model.ParseFromString(ReadFile(dir + "/model.onnx")));
  const auto with = [&](const std::string& name, const std::function<void(onnx::ModelProto&)>& change) {
    onnx::ModelProto changed = model;
    change(changed);
    const std::string path = dir + "/" + name + ".onnx";
    WriteFileAtomic(path, changed.SerializeAsString());
    return path;
  };
  ASSERT_GT(model.graph().initializer_size(), 0);
  const std::string first = model.graph().initializer(0).name();
  const auto shorten = [](onnx::TensorProto* t) {
    if (t->has_raw_data()) {
      t->mutable_raw_data()->resize(t->raw_data().size() / 2);
    } else {
      t->mutable_float_data()->RemoveLast();
    }
  };
  ExpectOpenError(with("short", [&](onnx::ModelProto& m) { shorten(m.mutable_graph()->mutable_initializer(0)); }),
                  "tensor '" + first + "' holds fewer or more values than its shape says");
  ExpectOpenError(with("long", [&](onnx::ModelProto& m) {
                    onnx::TensorProto* t = m.mutable_graph()->mutable_initializer(0);
                    if (t->has_raw_data()) {
                      t->mutable_raw_data()->append(4, '\0');
                    } else {
                      t->add_float_data(0.0f);
                    }
                  }),
                  "holds fewer or more values");
  ExpectOpenError(with("huge_dim", [&](onnx::ModelProto& m) { m.mutable_graph()->mutable_initializer(0)->set_dims(0, int64_t{1} << 40); }),
                  "impossible shape");
  // (The checker or we: either way one line naming the file.)
  ExpectOpenError(with("external", [&](onnx::ModelProto& m) {
                    onnx::TensorProto* t = m.mutable_graph()->mutable_initializer(0);
                    t->clear_raw_data();
                    t->clear_float_data();
                    t->set_data_location(onnx::TensorProto::EXTERNAL);
                    auto* location = t->add_external_data();
                    location->set_key("location");
                    location->set_value("weights.bin");
                  }),
                  "xternal");
  // Unchanged, the model opens.
  EXPECT_NO_THROW(Predictor::Open(with("same", [](onnx::ModelProto&) {})));

  // Outputs that disagree with the bbc.* metadata are errors, not reads past their data
  // (fuzz_model: a confidence output smaller than the image was copied as H×W).
  const auto swap_outputs = [](onnx::ModelProto& m) {
    const auto swap = [](std::string* name) {
      if (*name == "bases") {
        *name = "confidence";
      } else if (*name == "confidence") {
        *name = "bases";
      }
    };
    for (auto& output : *m.mutable_graph()->mutable_output()) swap(output.mutable_name());
    for (auto& node : *m.mutable_graph()->mutable_node()) {
      for (auto& name : *node.mutable_output()) swap(&name);
    }
  };
  const cv::Mat gray(64, 80, CV_8UC1, cv::Scalar(100));
  const std::vector<SparseDepthPoint> points = {{5, 5, 1.0f}, {40, 30, 2.0f}, {70, 50, 1.5f}, {20, 60, 1.2f}};
  const auto predict_error = [&](const std::string& path) {
    try {
      Predictor::Open(path)->Predict(gray, points);
    } catch (const Error& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  EXPECT_NE(predict_error(with("swapped", swap_outputs)).find("output 'bases' is not 1×4×64×80"), std::string::npos)
      << predict_error(with("swapped", swap_outputs));
  const std::string one_basis = with("swapped_one_basis", [&](onnx::ModelProto& m) {
    swap_outputs(m);
    for (auto& p : *m.mutable_metadata_props()) {
      if (p.key() == "bbc.num_bases") p.set_value("1");
    }
  });
  EXPECT_NE(predict_error(one_basis).find("output 'confidence' is not 1×1×64×80"), std::string::npos)
      << predict_error(one_basis);
}

TEST(Export, BadInputsGiveClearErrors) {
  ProjectConfig config = Config("tiny");
  BBCNet net = MakeNet(config.net, 2);
  const std::string dir = FreshDir("export_inputs", false);
  ExportModel(net, "", "onnx", dir);
  auto p = Predictor::Open(dir + "/model.onnx");
  const cv::Mat gray = TestImage(48, 64);
  EXPECT_TRUE(ThrowsErrorWith([&] { p->Predict(gray, TestSparse(32, 64)); },
                              "Predict: sparse depth 64x32 does not match the image 64x48"));       // size mismatch
  EXPECT_TRUE(ThrowsErrorWith([&] { p->Predict(cv::Mat(), cv::Mat()); }, "Predict: empty image"));  // empty
  EXPECT_TRUE(ThrowsErrorWith([&] { p->Predict(cv::Mat(48, 64, CV_8UC3), TestSparse(48, 64)); },
                              "Predict: the image must be single-channel 8-bit or float grey, got type 16"));  // colour
  EXPECT_TRUE(ThrowsErrorWith([&] { p->Predict(gray, cv::Mat(48, 64, CV_32FC1, cv::Scalar(0))); },
                              "Predict: the sparse depth has no points (every pixel is 0, none has a depth)"));  // no point
  EXPECT_TRUE(ThrowsErrorWith([&] { p->Predict(gray, std::vector<SparseDepthPoint>{{100000, 5, 1}, {-3, 2, 1}}); },
                              "Predict: all 2 sparse points lie outside the 64x48 image (the first at u = 100000, v = 5"));
  cv::Mat nan_sparse = TestSparse(48, 64);
  nan_sparse.at<float>(3, 4) = std::numeric_limits<float>::quiet_NaN();
  EXPECT_TRUE(ThrowsErrorWith([&] { p->Predict(gray, nan_sparse); },
                              "Predict: sparse depth at (4, 3) is nan (must be finite and >= 0, 0 = none)"));
  // Larger than kMaxPredictSide: a message before OpenCV DNN's overflow.
  try {
    p->Predict(TestImage(16, kMaxPredictSide + 16), TestSparse(16, kMaxPredictSide + 16));
    ADD_FAILURE() << "no error for a too large image";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("larger than 4096 px on a side"), std::string::npos) << e.what();
  }
  const BasisDepth ok = p->Predict(gray, TestSparse(48, 64));
  EXPECT_TRUE(ThrowsErrorWith([&] { FitWeights(ok, {}); },
                              "FitWeights: no usable sparse depth point (0 given: "));  // zero sparse points
}

TEST(Export, TorchScriptLoadsInPyTorch) {
  // PyTorch of the same version (Debian's python3-torch, in scripts/packages.txt).
  ProjectConfig config = Config("tiny");
  BBCNet net = MakeNet(config.net, 4);
  const std::string dir = FreshDir("export_pytorch", false);
  ExportModel(net, "", "torchscript", dir);
  const std::string script = dir + "/check.py";
  std::ofstream(script) << "import json, sys, torch\n"
                           "extra = {'bbc_metadata.json': ''}\n"
                           "m = torch.jit.load(sys.argv[1], _extra_files=extra)\n"
                           "h, w = 48, 64\n"
                           "y, x = torch.meshgrid(torch.arange(h), torch.arange(w), indexing='ij')\n"
                           "img = ((x * 7 + y * 13) % 256).float().view(1, 1, h, w)\n"
                           "sp = torch.where((x % 5 == 0) & (y % 7 == 0), 1.0 + 0.01 * x.float(), torch.zeros(h, w))\n"
                           "meta = json.loads(extra['bbc_metadata.json'])\n"
                           "s = sp.float().view(1, 1, h, w)\n"
                           "# A model with a densified input takes it as a third tensor (any map will do here).\n"
                           "inputs = (img, s) if meta['bbc.input_fill'] == 'none' else (img, s, s)\n"
                           "with torch.no_grad():\n"
                           "    b, c = m(*inputs)\n"
                           "print(json.dumps({'bases': b.double().abs().sum().item(), 'conf': c.double().sum().item(),\n"
                           "                  'num_bases': int(meta['bbc.num_bases'])}))\n";
  const std::string command = "/usr/bin/python3 " + script + " " + dir + "/model.pt > " + dir + "/out.json";
  ASSERT_EQ(std::system(command.c_str()), 0) << command;
  const auto j = nlohmann::json::parse(ReadFile(dir + "/out.json"));
  torch::NoGradGuard no_grad;
  ASSERT_NE(config.net.input_fill, "none");  // the case above with three inputs
  const torch::Tensor sparse = ToTensor(TestSparse(48, 64));
  const BBCNetOutput want = net->ForwardAligned(ToTensor(TestImage(48, 64)), sparse, sparse);
  const double bases = want.bases.to(torch::kDouble).abs().sum().item<double>();
  const double conf = want.confidence.to(torch::kDouble).sum().item<double>();
  EXPECT_NEAR(j["bases"].get<double>(), bases, 1e-4 * bases);
  EXPECT_NEAR(j["conf"].get<double>(), conf, 1e-4 * conf);
  EXPECT_EQ(j["num_bases"].get<int>(), config.net.num_bases);
}

TEST(Export, WorkerRunsAThousandRealPredictions) {
  ProjectConfig config = Config("tiny");
  BBCNet net = MakeNet(config.net, 5);
  const std::string dir = FreshDir("export_worker", false);
  ExportModel(net, "", "onnx", dir);
  InferenceWorker worker(Predictor::Open(dir + "/model.onnx"), 8);
  const cv::Mat gray = TestImage(32, 32), sparse = TestSparse(32, 32);
  auto reference = Predictor::Open(dir + "/model.onnx")->Predict(gray, sparse);
  int64_t next_wait = 0;
  for (int64_t id = 0; id < 1000; ++id) {
    worker.Submit(id, gray, sparse);
    if (id % 3 == 2) {
      const BasisDepth r = worker.Wait(next_wait++);
      ASSERT_EQ(cv::norm(r.bases[0], reference.bases[0], cv::NORM_INF), 0.0);
    }
  }
  while (next_wait < 1000) worker.Wait(next_wait++);
  EXPECT_EQ(worker.Outstanding(), 0u);
}

}  // namespace
}  // namespace bbc
