#include "common/depth_fill.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <opencv2/imgproc.hpp>
#include <vector>

#include "common/check.h"

namespace bbc {

FillKind ParseFillKind(const std::string& name, const std::string& what) {
  if (name == "nearest") return FillKind::kNearest;
  if (name == "linear") return FillKind::kLinear;
  BBC_THROW() << what << " = '" << name << "': must be nearest or linear";
}

const char* FillKindName(FillKind kind) { return kind == FillKind::kNearest ? "nearest" : "linear"; }

namespace {

struct Point {
  int x, y;
  float depth;
};

std::vector<Point> CollectPoints(const cv::Mat& sparse) {
  if (sparse.type() != CV_32FC1) BBC_THROW() << "sparse depth fill: expected a CV_32FC1 map";
  std::vector<Point> points;
  for (int y = 0; y < sparse.rows; ++y) {
    const float* row = sparse.ptr<float>(y);
    for (int x = 0; x < sparse.cols; ++x) {
      if (row[x] > 0) points.push_back({x, y, row[x]});
    }
  }
  if (points.empty()) BBC_THROW() << "sparse depth fill: the " << sparse.cols << "×" << sparse.rows << " map has no point";
  return points;
}

// Exact nearest point of every pixel: points bucketed in a grid of ~1 point per cell, each
// pixel searches rings of cells outwards until no unvisited cell can hold a closer point.
// Calls visit(x, y, index of the nearest point, squared distance).
template <class Visit>
void ForEachNearest(const std::vector<Point>& points, cv::Size size, Visit&& visit) {
  const double area = static_cast<double>(size.width) * size.height;
  const int cell = std::max(2, static_cast<int>(std::sqrt(area / points.size())));
  const int gw = (size.width + cell - 1) / cell, gh = (size.height + cell - 1) / cell;
  std::vector<std::vector<int>> grid(static_cast<size_t>(gw) * gh);
  for (size_t i = 0; i < points.size(); ++i) {
    grid[static_cast<size_t>(points[i].y / cell) * gw + points[i].x / cell].push_back(static_cast<int>(i));
  }
  const int max_ring = std::max(gw, gh);
  for (int y = 0; y < size.height; ++y) {
    for (int x = 0; x < size.width; ++x) {
      const int cx = x / cell, cy = y / cell;
      int best = -1;
      int64_t best_d2 = std::numeric_limits<int64_t>::max();
      for (int r = 0; r <= max_ring; ++r) {
        for (int gy = cy - r; gy <= cy + r; ++gy) {
          if (gy < 0 || gy >= gh) continue;
          const bool edge_row = gy == cy - r || gy == cy + r;
          for (int gx = cx - r; gx <= cx + r; gx += (edge_row || r == 0) ? 1 : 2 * r) {
            if (gx < 0 || gx >= gw) continue;
            for (int i : grid[static_cast<size_t>(gy) * gw + gx]) {
              const int64_t dx = points[i].x - x, dy = points[i].y - y;
              const int64_t d2 = dx * dx + dy * dy;
              if (d2 < best_d2 || (d2 == best_d2 && i < best)) {
                best_d2 = d2;
                best = i;
              }
            }
          }
        }
        // Every cell of ring r + 1 or beyond is at least r · cell away from this pixel.
        const int64_t reach = static_cast<int64_t>(r) * cell;
        if (best >= 0 && best_d2 <= reach * reach) break;
      }
      visit(x, y, best, best_d2);
    }
  }
}

cv::Mat NearestFill(const std::vector<Point>& points, cv::Size size) {
  cv::Mat out(size, CV_32F);
  ForEachNearest(points, size, [&](int x, int y, int i, int64_t) { out.at<float>(y, x) = points[i].depth; });
  return out;
}

// Barycentric interpolation over the Delaunay triangles (OpenCV's Subdiv2D); pixels outside
// every triangle keep the nearest fill.
cv::Mat LinearFill(const std::vector<Point>& points, cv::Size size) {
  cv::Mat out = NearestFill(points, size);
  if (points.size() < 3) return out;
  // Subdiv2D starts from a triangle of three virtual vertices at about 3× its rectangle; at a
  // finite distance they break thin Delaunay triangles along the hull of the points (seen:
  // the triangles on a hull edge along the image border go missing). A rectangle 100× the
  // image puts them far enough out.
  cv::Subdiv2D subdiv(cv::Rect(-50 * size.width, -50 * size.height, 101 * size.width, 101 * size.height));
  for (const Point& p : points) subdiv.insert(cv::Point2f(static_cast<float>(p.x), static_cast<float>(p.y)));
  std::vector<cv::Vec6f> triangles;
  subdiv.getTriangleList(triangles);
  // Subdiv2D's outer (virtual) vertices lie far outside the image; real ones are pixels.
  const auto real_vertex = [&](float u, float v) {
    const int x = static_cast<int>(std::lround(u)), y = static_cast<int>(std::lround(v));
    return x >= 0 && y >= 0 && x < size.width && y < size.height && std::abs(u - x) < 1e-3f && std::abs(v - y) < 1e-3f;
  };
  cv::Mat sparse(size, CV_32F, cv::Scalar(0));
  for (const Point& p : points) sparse.at<float>(p.y, p.x) = p.depth;
  for (const cv::Vec6f& t : triangles) {
    if (!real_vertex(t[0], t[1]) || !real_vertex(t[2], t[3]) || !real_vertex(t[4], t[5])) continue;
    const double x0 = t[0], y0 = t[1], x1 = t[2], y1 = t[3], x2 = t[4], y2 = t[5];
    const double d0 = sparse.at<float>(std::lround(y0), std::lround(x0));
    const double d1 = sparse.at<float>(std::lround(y1), std::lround(x1));
    const double d2 = sparse.at<float>(std::lround(y2), std::lround(x2));
    const double area = (x1 - x0) * (y2 - y0) - (x2 - x0) * (y1 - y0);
    if (std::abs(area) < 1e-9) continue;
    const int xmin = static_cast<int>(std::lround(std::min({x0, x1, x2})));
    const int xmax = static_cast<int>(std::lround(std::max({x0, x1, x2})));
    const int ymin = static_cast<int>(std::lround(std::min({y0, y1, y2})));
    const int ymax = static_cast<int>(std::lround(std::max({y0, y1, y2})));
    const double eps = 1e-9 * std::abs(area);
    for (int y = ymin; y <= ymax; ++y) {
      float* row = out.ptr<float>(y);
      for (int x = xmin; x <= xmax; ++x) {
        // Barycentric coordinates of the pixel centre.
        const double l1 = ((x - x0) * (y2 - y0) - (x2 - x0) * (y - y0)) / area;
        const double l2 = ((x1 - x0) * (y - y0) - (x - x0) * (y1 - y0)) / area;
        const double l0 = 1.0 - l1 - l2;
        if (l0 < -eps || l1 < -eps || l2 < -eps) continue;
        row[x] = static_cast<float>(l0 * d0 + l1 * d1 + l2 * d2);
      }
    }
  }
  return out;
}

}  // namespace

cv::Mat FillSparseDepth(const cv::Mat& sparse, FillKind kind) {
  const std::vector<Point> points = CollectPoints(sparse);
  return kind == FillKind::kNearest ? NearestFill(points, sparse.size()) : LinearFill(points, sparse.size());
}

cv::Mat DistanceToPoints(const cv::Mat& sparse) {
  const std::vector<Point> points = CollectPoints(sparse);
  cv::Mat out(sparse.size(), CV_32F);
  ForEachNearest(points, sparse.size(), [&](int x, int y, int, int64_t d2) {
    out.at<float>(y, x) = static_cast<float>(std::sqrt(static_cast<double>(d2)));
  });
  return out;
}

}  // namespace bbc
