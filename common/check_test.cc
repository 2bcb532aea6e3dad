#include "common/check.h"

#include <gtest/gtest.h>

#include "tests/support/test_support.h"

namespace bbc {
namespace {

using testing_support::ErrorOf;

TEST(Check, PassingChecksDoNotThrow) {
  EXPECT_NO_THROW(BBC_CHECK(1 + 1 == 2) << "never");
  EXPECT_NO_THROW(BBC_CHECK_EQ(3, 3));
  EXPECT_NO_THROW(BBC_CHECK_LT(2, 3));
  EXPECT_NO_THROW(BBC_CHECK_GE(3u, 3));
}

TEST(Check, FailureCarriesExpressionValuesAndUserText) {
  const int bases = 3, num_bases = 4;
  const std::string message = ErrorOf([&] { BBC_CHECK_EQ(bases, num_bases) << "keyframe " << 7; });
  EXPECT_NE(message.find("bases == num_bases"), std::string::npos) << message;
  EXPECT_NE(message.find("(3 vs. 4)"), std::string::npos) << message;
  EXPECT_NE(message.find("keyframe 7"), std::string::npos) << message;
  EXPECT_NE(message.find("check_test.cc"), std::string::npos) << message;
}

TEST(Check, MixedSignComparisonsCompareValues) {
  const int negative = -1;
  const size_t big = 5;
  // A naive int/size_t comparison would convert -1 to a huge unsigned value.
  EXPECT_NO_THROW(BBC_CHECK_LT(negative, big));
  EXPECT_FALSE(ErrorOf([&] { BBC_CHECK_GT(negative, big); }).empty());
  EXPECT_FALSE(ErrorOf([&] { BBC_CHECK_EQ(negative, static_cast<unsigned>(-1)); }).empty());
}

TEST(Check, EveryComparisonFailsWhenItShould) {
  EXPECT_FALSE(ErrorOf([] { BBC_CHECK_NE(2, 2); }).empty());
  EXPECT_FALSE(ErrorOf([] { BBC_CHECK_LE(3, 2); }).empty());
  EXPECT_FALSE(ErrorOf([] { BBC_CHECK_GE(1.0, 2.0); }).empty());
  EXPECT_FALSE(ErrorOf([] { BBC_CHECK(false); }).empty());
}

TEST(Check, ThrowMacroGivesTheBareMessage) {
  EXPECT_EQ(ErrorOf([] { BBC_THROW() << "file.h5: missing dataset 'rgb'"; }), "file.h5: missing dataset 'rgb'");
}


// Found by fuzz_config (docs/reliability.md): a YAML key with a newline in it made a two-line
// error. Every Error is one line now, whatever the caller streamed into it.
TEST(Error, IsAlwaysOneLine) {
  EXPECT_STREQ(Error("a\nb\rc").what(), "a\\nb\\rc");
  EXPECT_STREQ(Error(std::string("x\0y", 3)).what(), "x\\x00y");
  EXPECT_STREQ(Error("tab\tkept").what(), "tab\tkept");
  const std::string long_text(5000, 'z');
  const std::string cut = Error(long_text).what();
  EXPECT_LT(cut.size(), 2100u);
  EXPECT_EQ(cut.substr(cut.size() - 3), "…");
  try {
    BBC_THROW() << "file.txt: got '" << "line one\nline two" << "'";
  } catch (const Error& e) {
    EXPECT_STREQ(e.what(), "file.txt: got 'line one\\nline two'");
  }
}

}  // namespace
}  // namespace bbc
