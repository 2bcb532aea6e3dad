#include "unseen/triangle_scene.h"

#include <algorithm>
#include <cmath>

namespace bbc::unseen {
namespace {

constexpr int kLeafSize = 4;

Eigen::Vector3f Centroid(const Triangle& t) { return (t.a + t.b + t.c) / 3.0f; }

// Slab test of a ray against a box; the entry distance in *t_enter.
bool HitsBox(const Eigen::AlignedBox3f& box, const Eigen::Vector3f& origin, const Eigen::Vector3f& inv_direction,
             float t_min, float t_max, float* t_enter) {
  float lo = t_min, hi = t_max;
  for (int a = 0; a < 3; ++a) {
    float t0 = (box.min()[a] - origin[a]) * inv_direction[a];
    float t1 = (box.max()[a] - origin[a]) * inv_direction[a];
    if (t0 > t1) std::swap(t0, t1);
    lo = std::max(lo, t0);
    hi = std::min(hi, t1);
    if (lo > hi) return false;
  }
  *t_enter = lo;
  return true;
}

// Möller–Trumbore; the ray parameter in *t.
bool HitsTriangle(const Triangle& tri, const Eigen::Vector3f& origin, const Eigen::Vector3f& direction, float* t) {
  const Eigen::Vector3f e1 = tri.b - tri.a, e2 = tri.c - tri.a;
  const Eigen::Vector3f p = direction.cross(e2);
  const float det = e1.dot(p);
  if (std::abs(det) < 1e-12f) return false;
  const float inv = 1.0f / det;
  const Eigen::Vector3f s = origin - tri.a;
  const float u = s.dot(p) * inv;
  if (u < 0.0f || u > 1.0f) return false;
  const Eigen::Vector3f q = s.cross(e1);
  const float v = direction.dot(q) * inv;
  if (v < 0.0f || u + v > 1.0f) return false;
  *t = e2.dot(q) * inv;
  return true;
}

}  // namespace

TriangleScene::TriangleScene(std::vector<Triangle> triangles) : triangles_(std::move(triangles)) {
  nodes_.reserve(2 * triangles_.size() / kLeafSize + 2);
  if (!triangles_.empty()) Build(0, static_cast<int>(triangles_.size()));
}

int TriangleScene::Build(int first, int count) {
  Node node;
  Eigen::AlignedBox3f centroids;
  for (int i = first; i < first + count; ++i) {
    const Triangle& t = triangles_[i];
    node.box.extend(t.a).extend(t.b).extend(t.c);
    centroids.extend(Centroid(t));
  }
  const int index = static_cast<int>(nodes_.size());
  nodes_.push_back(node);
  if (count <= kLeafSize) {
    nodes_[index].first = first;
    nodes_[index].count = count;
    return index;
  }
  int axis = 0;
  centroids.sizes().maxCoeff(&axis);
  const int half = count / 2;
  std::nth_element(triangles_.begin() + first, triangles_.begin() + first + half, triangles_.begin() + first + count,
                   [axis](const Triangle& x, const Triangle& y) { return Centroid(x)[axis] < Centroid(y)[axis]; });
  const int left = Build(first, half);
  const int right = Build(first + half, count - half);
  nodes_[index].left = left;
  nodes_[index].right = right;
  return index;
}

template <bool kAny>
bool TriangleScene::Traverse(const Eigen::Vector3f& origin, const Eigen::Vector3f& direction, RayHit* hit, float t_min,
                             float t_max) const {
  if (nodes_.empty()) return false;
  const Eigen::Vector3f inv(1.0f / direction.x(), 1.0f / direction.y(), 1.0f / direction.z());
  int stack[64];
  int top = 0;
  stack[top++] = 0;
  float best = t_max;
  int best_triangle = -1;
  while (top > 0) {
    const Node& node = nodes_[stack[--top]];
    float enter;
    if (!HitsBox(node.box, origin, inv, t_min, best, &enter)) continue;
    if (node.left < 0) {
      for (int i = node.first; i < node.first + node.count; ++i) {
        float t;
        if (HitsTriangle(triangles_[i], origin, direction, &t) && t > t_min && t < best) {
          if (kAny) return true;
          best = t;
          best_triangle = i;
        }
      }
      continue;
    }
    stack[top++] = node.left;
    stack[top++] = node.right;
  }
  if (best_triangle < 0) return false;
  const Triangle& tri = triangles_[best_triangle];
  Eigen::Vector3f n = (tri.b - tri.a).cross(tri.c - tri.a).normalized();
  if (n.dot(direction) > 0) n = -n;
  hit->t = best;
  hit->triangle = best_triangle;
  hit->normal = n;
  return true;
}

bool TriangleScene::Intersect(const Eigen::Vector3f& origin, const Eigen::Vector3f& direction, RayHit* hit,
                              float t_min, float t_max) const {
  return Traverse<false>(origin, direction, hit, t_min, t_max);
}

bool TriangleScene::Occluded(const Eigen::Vector3f& origin, const Eigen::Vector3f& direction, float t_min,
                             float t_max) const {
  RayHit unused;
  return Traverse<true>(origin, direction, &unused, t_min, t_max);
}

}  // namespace bbc::unseen
