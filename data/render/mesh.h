#pragma once
// Triangle meshes in their own frame (metres, y up), with a bounding volume hierarchy for ray
// queries. Stored in float: a furnished room holds millions of triangles.
#include <array>
#include <cstdint>
#include <vector>

#include "data/render/scene.h"

namespace camdepth::render {

struct MeshHit {
  double t = -1;  // along the query ray, in the ray's own parameter
  Vec3 normal;    // mesh frame, unit, facing the ray
  int material = -1;
  double u = 0, v = 0;  // texture coordinates, when the mesh has them
  bool has_uv = false;
};

class Mesh {
 public:
  struct Corner {
    int position = 0, normal = -1, uv = -1;  // -1: none
  };
  struct Triangle {
    std::array<Corner, 3> corners;
    int material = 0;
  };

  std::vector<std::array<float, 3>> positions, normals;
  std::vector<std::array<float, 2>> uvs;
  std::vector<Triangle> triangles;
  std::vector<Material> materials;

  // Builds the hierarchy; call after the last change to positions or triangles (it reorders
  // the triangles). Without it, intersect() finds nothing.
  void build();
  // Nearest hit with t in (t_min, t_max) of the ray o + t d (d need not be unit).
  bool intersect(const Vec3& o, const Vec3& d, double t_min, double t_max, MeshHit& hit) const;
  // Whether anything lies on the ray with t in (t_min, t_max): a shadow ray's question, answered
  // at the first triangle found instead of the nearest.
  bool occluded(const Vec3& o, const Vec3& d, double t_min, double t_max) const;
  // Bounds of the positions, valid after build().
  Vec3 lo() const { return lo_; }
  Vec3 hi() const { return hi_; }
  size_t node_count() const { return nodes_.size(); }

 private:
  struct Node {
    float lo[3], hi[3];
    uint32_t start = 0;  // leaf: first triangle; inner: index of the second child
    uint32_t count = 0;  // leaf: triangles; 0 for an inner node (first child follows it)
  };
  struct Edges {  // a, b - a, c - a: what the ray-triangle test reads
    float a[3], e1[3], e2[3];
  };
  struct Builder;
  // The traversal both queries share; kAnyHit stops at the first triangle hit.
  template <bool kAnyHit>
  bool traverse(const Vec3& o, const Vec3& d, double t_min, double t_max, float& t,
                uint32_t& triangle, float& b1, float& b2) const;
  void fill_hit(uint32_t triangle, float b1, float b2, const Vec3& d, MeshHit& hit) const;

  std::vector<Node> nodes_;
  std::vector<Edges> edges_;
  Vec3 lo_, hi_;
};

}  // namespace camdepth::render
