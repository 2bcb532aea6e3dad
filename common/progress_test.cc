#include "common/progress.h"

#include <gtest/gtest.h>
#include <unistd.h>

namespace bbc {
namespace {

TEST(ProgressBar, LineShowsPercentRateAndEta) {
  const std::string line = ProgressBar::FormatLine("train", 25, 100, 5.0, "steps");
  EXPECT_NE(line.find("25%"), std::string::npos) << line;
  EXPECT_NE(line.find("25/100 steps"), std::string::npos) << line;
  EXPECT_NE(line.find("5.0 steps/s"), std::string::npos) << line;
  EXPECT_NE(line.find("ETA 0:15"), std::string::npos) << line;  // 75 left at 5/s
  const std::string done = ProgressBar::FormatLine("train", 100, 100, 65.0, "steps");
  EXPECT_NE(done.find("took 1:05"), std::string::npos) << done;
  EXPECT_NE(ProgressBar::FormatLine("x", 0, 10, 0.0, "it").find("ETA ?"), std::string::npos);
}

TEST(ProgressBar, Durations) {
  EXPECT_EQ(ProgressBar::FormatDuration(0), "0:00");
  EXPECT_EQ(ProgressBar::FormatDuration(61.4), "1:01");
  EXPECT_EQ(ProgressBar::FormatDuration(3 * 3600 + 62), "3:01:02");
  EXPECT_EQ(ProgressBar::FormatDuration(-1), "?");
}

TEST(ProgressBar, QuietOrNotATerminalDisables) {
  ProgressBar::SetQuiet(true);
  EXPECT_FALSE(ProgressBar("q", 10).enabled());
  ProgressBar::SetQuiet(false);
  // Under CTest stderr is a pipe, not a terminal.
  if (!::isatty(2)) {
    EXPECT_FALSE(ProgressBar("pipe", 10).enabled());
  }
  ProgressBar bar("count", 3);
  bar.Advance(2);
  bar.Advance();
  bar.Finish();
  bar.Finish();  // idempotent
}

}  // namespace
}  // namespace bbc
