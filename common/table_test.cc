// The one table writer (common/table.h): Markdown rows and rule, CSV quoting, and the errors.

#include "common/table.h"

#include <gtest/gtest.h>

#include <cmath>

#include "tests/support/test_support.h"

namespace bbc {
namespace {

using testing_support::ThrowsErrorWith;

TEST(Table, MarkdownHasTheHeaderTheRuleAndOneLinePerRow) {
  Table t({"stage", "RMSE (m)"});
  t.AddRow({"network fit", Table::Format("%.4f", 0.123456)}).AddRow({"short"});
  EXPECT_EQ(t.rows(), 2u);
  EXPECT_EQ(t.Markdown(), "| stage | RMSE (m) |\n|---|---|\n| network fit | 0.1235 |\n| short |\n");
  EXPECT_EQ(Table::FromRows({{"a", "b"}, {"1", "2"}}).Markdown(), "| a | b |\n|---|---|\n| 1 | 2 |\n");
}

TEST(Table, CsvQuotesCellsWithCommasQuotesAndLineBreaks) {
  Table t({"row", "value"});
  t.AddRow({"+B,C", "1"}).AddRow({"say \"hi\"", "2"}).AddRow({"two\nlines", Table::Format("%g", std::nan(""))});
  EXPECT_EQ(t.Csv(), "row,value\n\"+B,C\",1\n\"say \"\"hi\"\"\",2\n\"two\nlines\",nan\n");
}

TEST(Table, ARowLongerThanTheHeaderAndAnEmptyHeaderAreErrors) {
  Table t({"one"});
  EXPECT_TRUE(ThrowsErrorWith([&] { t.AddRow({"a", "b"}); }, "a row of 2 cells for 1 columns"));
  EXPECT_TRUE(ThrowsErrorWith([] { Table({}); }, "no column"));
  EXPECT_EQ(Table::Format("%s-%03d", "x", 7), "x-007");
  EXPECT_EQ(Table::Format("%s", std::string(600, 'y').c_str()).size(), 600u);
}

}  // namespace
}  // namespace bbc
