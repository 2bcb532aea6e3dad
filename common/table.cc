#include "common/table.h"

#include <cstdarg>
#include <cstdio>

#include "common/check.h"

namespace bbc {
namespace {

std::string CsvCell(const std::string& cell) {
  if (cell.find_first_of(",\"\n\r") == std::string::npos) return cell;
  std::string quoted = "\"";
  for (const char c : cell) quoted += c == '"' ? std::string("\"\"") : std::string(1, c);
  return quoted + "\"";
}

}  // namespace

Table::Table(std::vector<std::string> header) : header_(std::move(header)) {
  BBC_CHECK(!header_.empty()) << "Table: no column";
}

Table Table::FromRows(const std::vector<std::vector<std::string>>& rows) {
  BBC_CHECK(!rows.empty()) << "Table: no header";
  Table table(rows[0]);
  for (size_t r = 1; r < rows.size(); ++r) table.AddRow(rows[r]);
  return table;
}

Table& Table::AddRow(std::vector<std::string> cells) {
  BBC_CHECK(cells.size() <= header_.size()) << "Table: a row of " << cells.size() << " cells for " << header_.size() << " columns";
  rows_.push_back(std::move(cells));
  return *this;
}

std::string Table::Markdown() const {
  const auto line = [](const std::vector<std::string>& cells) {
    std::string out = "|";
    for (const std::string& cell : cells) out += " " + cell + " |";
    return out + "\n";
  };
  std::string out = line(header_) + "|";
  for (size_t c = 0; c < header_.size(); ++c) out += "---|";
  out += "\n";
  for (const auto& row : rows_) out += line(row);
  return out;
}

std::string Table::Csv() const {
  const auto line = [](const std::vector<std::string>& cells) {
    std::string out;
    for (size_t c = 0; c < cells.size(); ++c) out += (c ? "," : "") + CsvCell(cells[c]);
    return out + "\n";
  };
  std::string out = line(header_);
  for (const auto& row : rows_) out += line(row);
  return out;
}

std::string Table::Format(const char* format, ...) {
  va_list args;
  va_start(args, format);
  va_list copy;
  va_copy(copy, args);
  const int n = std::vsnprintf(nullptr, 0, format, copy);
  va_end(copy);
  std::string out(n > 0 ? static_cast<size_t>(n) : 0, '\0');
  if (n > 0) std::vsnprintf(out.data(), out.size() + 1, format, args);
  va_end(args);
  return out;
}

}  // namespace bbc
