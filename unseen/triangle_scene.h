#pragma once

// The geometry of the unseen world (unseen/unseen_world.h): a triangle soup with a material
// per triangle, ray-traced through a bounding-volume hierarchy. Written apart from the
// training world's analytic ray caster (synth/render.h) on purpose: no code of the training
// world's generator or renderer is shared (docs/design.md, "The unseen world").

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <vector>

namespace bbc::unseen {

struct Triangle {
  Eigen::Vector3f a, b, c;
  int material = 0;
};

struct RayHit {
  float t = 0.0f;  // origin + t · direction
  int triangle = -1;
  Eigen::Vector3f normal = Eigen::Vector3f::Zero();  // unit, facing the ray's origin
};

// A BVH over triangles (median split on the longest centroid axis, up to 4 triangles a leaf).
class TriangleScene {
 public:
  explicit TriangleScene(std::vector<Triangle> triangles);
  const std::vector<Triangle>& triangles() const { return triangles_; }
  // Nearest hit with t_min < t < t_max; false when there is none.
  bool Intersect(const Eigen::Vector3f& origin, const Eigen::Vector3f& direction, RayHit* hit,
                 float t_min = 1e-4f, float t_max = 1e30f) const;
  // Whether anything lies on the ray with t_min < t < t_max (shadow rays).
  bool Occluded(const Eigen::Vector3f& origin, const Eigen::Vector3f& direction, float t_min, float t_max) const;

 private:
  struct Node {
    Eigen::AlignedBox3f box;
    int left = -1, right = -1;  // children, or -1 for a leaf
    int first = 0, count = 0;   // leaf: triangles_[first, first + count)
  };
  int Build(int first, int count);
  template <bool kAny>
  bool Traverse(const Eigen::Vector3f& origin, const Eigen::Vector3f& direction, RayHit* hit, float t_min,
                float t_max) const;

  std::vector<Triangle> triangles_;
  std::vector<Node> nodes_;
};

}  // namespace bbc::unseen
