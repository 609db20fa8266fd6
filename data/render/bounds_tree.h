#pragma once
// A bounding-volume hierarchy over the world bounds of a room's boxes and pieces, built once per
// image. A furnished room has some 80 pieces and most rays meet a handful of their bounds;
// testing every piece's bounds for every camera and shadow ray was a quarter of the renderer's
// time.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>

#include "data/render/scene.h"

namespace camdepth::render {

// Far more than a float mesh's or a double shape's own test can round by: the pieces' world
// bounds are grown by it, and a ray's reach is allowed it again.
constexpr double kBoundsMargin = 1e-3;

// 1 / v, kept finite for a ray parallel to an axis.
inline double guarded_inverse(double v) { return 1.0 / (std::abs(v) > 1e-15 ? v : 1e-15); }

// A ray with the inverse of its direction, for many box tests.
struct Ray {
  Vec3 o, d, inv;
  Ray(const Vec3& origin, const Vec3& dir)
      : o(origin),
        d(dir),
        inv{guarded_inverse(dir.x), guarded_inverse(dir.y), guarded_inverse(dir.z)} {}
};

// Whether the ray may meet the box at a t in (0, t_max], with a little to spare beyond t_max
// so that rounding never drops a box the ray reaches. Inline: every ray makes dozens of these.
inline bool may_hit(const Box& b, const Ray& r, double t_max) {
  double t0 = 0, t1 = t_max * (1 + 1e-9) + kBoundsMargin;
  for (int a = 0; a < 3; ++a) {
    double ta = (b.lo[a] - r.o[a]) * r.inv[a], tb = (b.hi[a] - r.o[a]) * r.inv[a];
    if (ta > tb) std::swap(ta, tb);
    t0 = std::max(t0, ta);
    t1 = std::min(t1, tb);
  }
  return t0 <= t1;
}

class BoundsTree {
 public:
  BoundsTree() = default;  // of no boxes
  explicit BoundsTree(const std::vector<Box>& boxes);

  // The boxes that may_hit(box, r, t_max) accepts, in increasing index order: exactly those
  // a loop over every box would accept, because each node holds its children.
  void candidates(const Ray& r, double t_max, std::vector<uint32_t>& out) const;

  // Whether `hits(i)` holds for one of the boxes that may_hit(box, r, t_max) accepts, in no
  // particular order, stopping at the first.
  template <typename F>
  bool any(const Ray& r, double t_max, F&& hits) const {
    if (nodes_.empty()) return false;
    uint32_t stack[kMaxDepth];
    int top = 0;
    stack[top++] = 0;
    while (top > 0) {
      const uint32_t index = stack[--top];
      const Node& n = nodes_[index];
      if (!may_hit(n.bounds, r, t_max)) continue;
      if (n.leaf) {
        if (hits(n.item)) return true;
        continue;
      }
      stack[top++] = n.item;
      stack[top++] = index + 1;
    }
    return false;
  }

  size_t node_count() const { return nodes_.size(); }

 private:
  // A median split halves every level, so 64 levels hold any room.
  static constexpr int kMaxDepth = 64;
  struct Node {
    Box bounds;
    uint32_t item = 0;  // leaf: the box's index; inner: the second child (the first follows)
    bool leaf = false;
  };
  void build(const std::vector<Box>& boxes, std::vector<uint32_t>& order, size_t begin, size_t end);
  std::vector<Node> nodes_;
};

}  // namespace camdepth::render
