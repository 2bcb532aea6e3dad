#include "runtime/sparse_text.h"

#include <cmath>
#include <cstdlib>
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
    // strtod reads "nan" and "inf" (a stream does not): they are named as bad values below.
    std::string cells[3];
    if (!(static_cast<bool>(s >> cells[0] >> cells[1] >> cells[2]) && !(s >> rest)))
      BBC_THROW() << source << ":" << number << ": expected 'u v depth', got '" << line << "'";
    double values[3];
    for (int k = 0; k < 3; ++k) {
      char* end = nullptr;
      values[k] = std::strtod(cells[k].c_str(), &end);
      if (end != cells[k].c_str() + cells[k].size() || cells[k].empty())
        BBC_THROW() << source << ":" << number << ": expected 'u v depth', got '" << line << "'";
    }
    p.u = values[0];
    p.v = values[1];
    p.depth = values[2];
    if (!(std::isfinite(p.u) && std::isfinite(p.v) && std::isfinite(p.depth) && p.depth > 0))
      BBC_THROW() << source << ":" << number << ": '" << line << "': coordinates must be finite and the depth > 0";
    // Metres an indoor depth sensor or SLAM map gives: beyond, the fit's numbers lose meaning.
    if (!(values[2] <= 1e4)) {
      BBC_THROW() << source << ":" << number << ": '" << line << "': depth " << values[2] << " m: must be at most 10000 m";
    }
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
