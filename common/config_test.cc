#include "common/config.h"

#include <gtest/gtest.h>

#include <fstream>

#include "common/check.h"

namespace bbc {
namespace {

struct TrainLike {
  double learning_rate = 1e-3;
  int epochs = 10;
  bool amp = false;
  std::string schedule = "cosine";
  std::vector<double> milestones = {5, 8};
  void Visit(OptionsVisitor& v) {
    v.Field("learning_rate", learning_rate);
    v.Field("epochs", epochs);
    v.Field("amp", amp);
    v.Field("schedule", schedule);
    v.Field("milestones", milestones);
  }
  std::string Validate() const {
    return Validator("")
        .Positive("learning_rate", learning_rate)
        .OneOf("schedule", schedule, {"step", "cosine"})
        .message();
  }
};

struct Root {
  TrainLike train;
  int seed = 0;
  void Visit(OptionsVisitor& v) {
    v.Field("seed", seed);
    v.Section("train", train);
  }
};

std::string WriteConfig(const std::string& name, const std::string& text) {
  const std::string path = testing::TempDir() + "/" + name;
  std::ofstream(path) << text;
  return path;
}

std::string LoadError(const std::string& path, const std::vector<std::string>& overrides) {
  Root root;
  try {
    LoadOptions(path, overrides, root);
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

TEST(Config, LoadsFileThenOverrides) {
  const std::string path = WriteConfig("ok.yaml",
                                       "seed: 3\ntrain:\n  learning_rate: 0.01\n  epochs: 4\n"
                                       "  schedule: step\n  milestones: [1, 2, 3]\n");
  Root root;
  LoadOptions(path, {"train.learning_rate=1e-4", "train.amp=true"}, root);
  EXPECT_EQ(root.seed, 3);
  EXPECT_DOUBLE_EQ(root.train.learning_rate, 1e-4);
  EXPECT_EQ(root.train.epochs, 4);
  EXPECT_TRUE(root.train.amp);
  EXPECT_EQ(root.train.schedule, "step");
  EXPECT_EQ(root.train.milestones, (std::vector<double>{1, 2, 3}));
}

// A UTF-8 byte-order mark before the first line (some editors write one) is not YAML: the
// file reads as without it, its first comment and keys included.
TEST(Config, AByteOrderMarkIsNotPartOfTheFile) {
  const std::string path = WriteConfig("bom.yaml", "\xEF\xBB\xBF# a comment first\nseed: 5\ntrain:\n  epochs: 2\n");
  Root root;
  LoadOptions(path, {}, root);
  EXPECT_EQ(root.seed, 5);
  EXPECT_EQ(root.train.epochs, 2);
}

TEST(Config, DefaultsWithoutFile) {
  Root root;
  LoadOptions("", {"train.epochs=7"}, root);
  EXPECT_EQ(root.train.epochs, 7);
  EXPECT_DOUBLE_EQ(root.train.learning_rate, 1e-3);
}

TEST(Config, UnknownKeyNamesKeyAndLine) {
  const std::string path = WriteConfig("unknown.yaml", "seed: 1\ntrain:\n  lerning_rate: 0.1\n");
  const std::string message = LoadError(path, {});
  EXPECT_NE(message.find("unknown key 'train.lerning_rate'"), std::string::npos) << message;
  EXPECT_NE(message.find("unknown.yaml:3"), std::string::npos) << message;
  EXPECT_NE(LoadError(WriteConfig("section.yaml", "trian:\n  epochs: 1\n"), {}).find("'trian'"),
            std::string::npos);
}

TEST(Config, BadOverridesAreNamed) {
  EXPECT_NE(LoadError("", {"train.epochs"}).find("--set train.epochs: expected key=value"),
            std::string::npos);
  EXPECT_NE(LoadError("", {"train.nope=1"}).find("--set train.nope=1: unknown key 'train.nope'"),
            std::string::npos);
  const std::string type_error = LoadError("", {"train.epochs=abc"});
  EXPECT_NE(type_error.find("train.epochs: expected an integer, got 'abc'"), std::string::npos)
      << type_error;
  EXPECT_NE(LoadError("", {"train.epochs=1.5"}).find("expected an integer"), std::string::npos);
  EXPECT_NE(LoadError("", {"train.amp=maybe"}).find("expected true or false"), std::string::npos);
  EXPECT_NE(LoadError("", {"train=3"}).find("is a section"), std::string::npos);
  EXPECT_NE(LoadError("", {"train..epochs=3"}).find("empty key segment"), std::string::npos);
}

TEST(Config, FileErrorsNameTheFile) {
  EXPECT_NE(LoadError("/nonexistent/cfg.yaml", {}).find("/nonexistent/cfg.yaml: cannot open"),
            std::string::npos);
  const std::string bad = WriteConfig("syntax.yaml", "train:\n  epochs: [1, 2\n");
  EXPECT_NE(LoadError(bad, {}).find("syntax.yaml:"), std::string::npos);
  EXPECT_NE(LoadError(WriteConfig("list.yaml", "- 1\n- 2\n"), {}).find("must be a map"),
            std::string::npos);
  // A folder given as the config file, and a key given twice (yaml-cpp would read the first).
  EXPECT_EQ(LoadError(testing::TempDir(), {}), testing::TempDir() + ": is a folder, not a config file");
  const std::string twice = WriteConfig("twice.yaml", "seed: 1\ntrain:\n  epochs: 2\n  epochs: 3\n");
  EXPECT_EQ(LoadError(twice, {}), twice + ":4: key 'train.epochs' given twice (first at " + twice + ":3)");
  EXPECT_NE(LoadError(WriteConfig("twice_top.yaml", "seed: 1\nseed: 2\n"), {}).find("key 'seed' given twice"),
            std::string::npos);
}

TEST(Config, AListReadsItsOlderStringForm) {
  // Stored configs (models, checkpoints) from before data.intrinsics became a list hold a
  // list as one string of space-separated values; they still load.
  Root root;
  LoadOptions(WriteConfig("words.yaml", "train:\n  milestones: \"4 7.5\"\n"), {}, root);
  EXPECT_EQ(root.train.milestones, (std::vector<double>{4, 7.5}));
  LoadOptions("", {"train.milestones=''"}, root);
  EXPECT_TRUE(root.train.milestones.empty());
  LoadOptions("", {"train.milestones=[2, 3]"}, root);
  EXPECT_EQ(root.train.milestones, (std::vector<double>{2, 3}));
  EXPECT_NE(LoadError("", {"train.milestones='4 x'"}).find("train.milestones: expected a list of numbers"),
            std::string::npos);
  EXPECT_NE(LoadError("", {"train.milestones=4"}).find("train.milestones: expected a list of numbers"), std::string::npos);
  EXPECT_NE(LoadError("", {"train.milestones={a: 1}"}).find("train.milestones: expected a list of numbers"),
            std::string::npos);
  EXPECT_NE(LoadError("", {"train.milestones='[1'"}).find("train.milestones: expected a list of numbers"),
            std::string::npos);
}

TEST(Config, YamlWriterRoundTrips) {
  Root root;
  root.seed = 9;
  root.train.learning_rate = 0.1;
  root.train.schedule = "step";
  root.train.milestones = {0.5, 30};
  const std::string path = WriteConfig("dumped.yaml", OptionsToYaml(root));
  Root back;
  LoadOptions(path, {}, back);
  EXPECT_EQ(back.seed, 9);
  EXPECT_DOUBLE_EQ(back.train.learning_rate, 0.1);
  EXPECT_EQ(back.train.schedule, "step");
  EXPECT_EQ(back.train.milestones, root.train.milestones);
  EXPECT_NE(OptionsToYaml(root).find("learning_rate: 0.1\n"), std::string::npos) << OptionsToYaml(root);
  const Json json = OptionsToJson(root);
  EXPECT_DOUBLE_EQ(json["train"]["learning_rate"].get<double>(), 0.1);
  EXPECT_EQ(json["seed"].get<int>(), 9);
}

TEST(Validator, ReportsTheFirstViolation) {
  TrainLike train;
  EXPECT_EQ(train.Validate(), "");
  train.learning_rate = -1;
  train.schedule = "linear";
  EXPECT_EQ(train.Validate(), "learning_rate = -1: must be > 0");
  train.learning_rate = 1;
  EXPECT_EQ(train.Validate(), "schedule = 'linear': must be one of step, cosine");
  EXPECT_EQ(Validator("x").InRange("k", 5, 0, 3).message(), "x.k = 5: must be in [0, 3]");
  EXPECT_EQ(Validator("x").AtLeast("k", 2.0, 2.0).message(), "");
}

// The one prefix rule: bare keys, the holder adds the section (Section, InSection).
TEST(Validator, TheHolderAddsTheSectionsName) {
  TrainLike train;
  train.learning_rate = -1;
  EXPECT_EQ(Validator("").Section("train", train.Validate()).message(), "train.learning_rate = -1: must be > 0");
  EXPECT_EQ(Validator("slam").Section("train", train.Validate()).message(), "slam.train.learning_rate = -1: must be > 0");
  EXPECT_EQ(Validator("").Positive("seed", -2).Section("train", train.Validate()).message(), "seed = -2: must be > 0");
  EXPECT_EQ(Validator("").Section("train", TrainLike().Validate()).message(), "");
  EXPECT_EQ(InSection("data", train.Validate()), "data.learning_rate = -1: must be > 0");
  EXPECT_EQ(InSection("data", ""), "");
}


// Reproducer of fuzz_config's finding: the unknown key echoed in the message held a newline.
TEST(Config, KeysWithControlCharactersGiveOneLine) {
  const std::string message =
      LoadError(WriteConfig("control.yaml", "train:\n  \"epo\\nchs\\u0001\": 1\n"), {});
  EXPECT_NE(message.find("unknown key 'train.epo\\nchs\\x01'"), std::string::npos) << message;
  EXPECT_EQ(message.find('\n'), std::string::npos);
  // fuzz_config's second finding: YAML's complex keys made yaml-cpp's BadConversion escape.
  EXPECT_NE(LoadError(WriteConfig("complex.yaml", "? [a, b]\n: 1\n"), {}).find("complex.yaml:1: keys must be plain names, not a list"),
            std::string::npos);
  EXPECT_NE(LoadError(WriteConfig("complex2.yaml", "train:\n  ? {x: 1}\n  : 2\n"), {}).find("complex2.yaml:2: keys must be plain names, not a map"),
            std::string::npos);
  EXPECT_NE(LoadError(WriteConfig("nullkey.yaml", "train:\n  ? \n  : 2\n"), {}).find("keys must be plain names"),
            std::string::npos);
}

}  // namespace
}  // namespace bbc
