#include "runtime/sparse_text.h"

#include <cmath>
#include <fstream>
#include <sstream>

#include "common/check.h"

namespace bbc {

std::vector<SparseDepthPoint> ParseSparseText(const std::string& text, const std::string& source) {
  std::istringstream in(text);
  std::vector<SparseDepthPoint> points;
  std::string line;
  for (int number = 1; std::getline(in, line); ++number) {
    const size_t hash = line.find('#');
    if (hash != std::string::npos) line.resize(hash);
    if (line.find_first_not_of(" \t\r") == std::string::npos) continue;
    std::istringstream s(line);
    SparseDepthPoint p;
    std::string rest;
    if (!(static_cast<bool>(s >> p.u >> p.v >> p.depth) && !(s >> rest)))
      BBC_THROW() << source << ":" << number << ": expected 'u v depth', got '" << line << "'";
    if (!(std::isfinite(p.u) && std::isfinite(p.v) && std::isfinite(p.depth) && p.depth > 0))
      BBC_THROW() << source << ":" << number << ": coordinates must be finite and the depth > 0";
    points.push_back(p);
  }
  return points;
}

std::vector<SparseDepthPoint> ReadSparseText(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in.good()) BBC_THROW() << path << ": cannot open sparse point file";
  std::ostringstream text;
  text << in.rdbuf();
  if (in.bad()) BBC_THROW() << path << ": cannot read sparse point file";
  return ParseSparseText(text.str(), path);
}

}  // namespace bbc
