#pragma once

// One writer for every table the programs print or write: Markdown for people (metrics.md,
// the evaluation and ablation tables, the benchmark summaries) and CSV for tools (RFC 4180:
// a cell with a comma, a quote or a line break is quoted, its quotes doubled).
//
//   Table t({"stage", "RMSE (m)"});
//   t.AddRow({"network fit", Table::Format("%.4f", rmse)});
//   std::string md = t.Markdown(), csv = t.Csv();

#include <string>
#include <vector>

namespace bbc {

class Table {
 public:
  explicit Table(std::vector<std::string> header);
  // rows[0] is the header.
  static Table FromRows(const std::vector<std::vector<std::string>>& rows);

  // A row of at most as many cells as the header has (a shorter row is written short); more
  // throws bbc::Error.
  Table& AddRow(std::vector<std::string> cells);

  // "| a | b |\n|---|---|\n| … |\n", one line per row.
  std::string Markdown() const;
  // "a,b\n…", one line per row.
  std::string Csv() const;

  size_t rows() const { return rows_.size(); }

  // printf-style formatting of one cell.
  static std::string Format(const char* format, ...) __attribute__((format(printf, 1, 2)));

 private:
  std::vector<std::string> header_;
  std::vector<std::vector<std::string>> rows_;
};

}  // namespace bbc
