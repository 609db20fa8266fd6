#include "data/render/mesh.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace camdepth::render {
namespace {

constexpr int kBins = 12;
constexpr uint32_t kLeafSize = 4;
constexpr float kMiss = std::numeric_limits<float>::infinity();

struct Bounds {
  float lo[3] = {std::numeric_limits<float>::max(), std::numeric_limits<float>::max(),
                 std::numeric_limits<float>::max()};
  float hi[3] = {-std::numeric_limits<float>::max(), -std::numeric_limits<float>::max(),
                 -std::numeric_limits<float>::max()};
  void grow(const float* p) {
    for (int a = 0; a < 3; ++a) lo[a] = std::min(lo[a], p[a]), hi[a] = std::max(hi[a], p[a]);
  }
  void grow(const Bounds& b) {
    grow(b.lo);
    grow(b.hi);
  }
  float area() const {
    const float x = hi[0] - lo[0], y = hi[1] - lo[1], z = hi[2] - lo[2];
    return x < 0 ? 0 : 2 * (x * y + y * z + z * x);
  }
};

}  // namespace

// Top-down build with binned surface-area splits: a ray visits few nodes even in meshes whose
// triangles differ in size by orders of magnitude (a chair's screws beside its seat).
struct Mesh::Builder {
  Mesh& mesh;
  std::vector<uint32_t> order;
  std::vector<Bounds> box;
  std::vector<std::array<float, 3>> centre;

  explicit Builder(Mesh& m) : mesh(m) {
    const size_t n = m.triangles.size();
    order.resize(n);
    box.resize(n);
    centre.resize(n);
    for (size_t i = 0; i < n; ++i) {
      order[i] = uint32_t(i);
      for (const Corner& c : m.triangles[i].corners)
        box[i].grow(m.positions[size_t(c.position)].data());
      for (int a = 0; a < 3; ++a) centre[i][size_t(a)] = 0.5f * (box[i].lo[a] + box[i].hi[a]);
    }
  }

  uint32_t node(uint32_t start, uint32_t count, int depth) {
    const uint32_t index = uint32_t(mesh.nodes_.size());
    mesh.nodes_.emplace_back();
    Bounds all, centres;
    for (uint32_t i = start; i < start + count; ++i) {
      all.grow(box[order[i]]);
      centres.grow(centre[order[i]].data());
    }
    auto finish_leaf = [&] {
      Node& n = mesh.nodes_[index];
      std::copy(all.lo, all.lo + 3, n.lo);
      std::copy(all.hi, all.hi + 3, n.hi);
      n.start = start;
      n.count = count;
      return index;
    };
    if (count <= kLeafSize || depth > 48) return finish_leaf();
    int best_axis = -1, best_bin = 0;
    float best_cost = float(count) * all.area();
    for (int a = 0; a < 3; ++a) {
      const float extent = centres.hi[a] - centres.lo[a];
      if (extent <= 0) continue;
      Bounds bins[kBins];
      uint32_t counts[kBins] = {};
      for (uint32_t i = start; i < start + count; ++i) {
        const int b = bin_of(centre[order[i]][size_t(a)], centres.lo[a], extent);
        bins[b].grow(box[order[i]]);
        ++counts[b];
      }
      float right_area[kBins];
      uint32_t right_count[kBins];
      Bounds acc;
      uint32_t n = 0;
      for (int b = kBins - 1; b > 0; --b) {
        acc.grow(bins[b]);
        n += counts[b];
        right_area[b] = acc.area();
        right_count[b] = n;
      }
      Bounds left;
      uint32_t m = 0;
      for (int b = 1; b < kBins; ++b) {
        left.grow(bins[b - 1]);
        m += counts[b - 1];
        if (m == 0 || right_count[b] == 0) continue;
        const float cost = float(m) * left.area() + float(right_count[b]) * right_area[b];
        if (cost < best_cost) best_cost = cost, best_axis = a, best_bin = b;
      }
    }
    if (best_axis < 0) {
      if (count <= 32) return finish_leaf();
      // Coincident centres: split in the middle of the list.
      return split(index, start, count, start + count / 2, all, depth);
    }
    const float lo = centres.lo[best_axis], extent = centres.hi[best_axis] - lo;
    uint32_t* middle = std::partition(
        order.data() + start, order.data() + start + count,
        [&](uint32_t t) { return bin_of(centre[t][size_t(best_axis)], lo, extent) < best_bin; });
    return split(index, start, count, uint32_t(middle - order.data()), all, depth);
  }

  uint32_t split(uint32_t index, uint32_t start, uint32_t count, uint32_t middle, const Bounds& all,
                 int depth) {
    node(start, middle - start, depth + 1);
    const uint32_t second = node(middle, start + count - middle, depth + 1);
    Node& n = mesh.nodes_[index];
    std::copy(all.lo, all.lo + 3, n.lo);
    std::copy(all.hi, all.hi + 3, n.hi);
    n.start = second;
    n.count = 0;
    return index;
  }

  static int bin_of(float c, float lo, float extent) {
    return std::min(kBins - 1, int(float(kBins) * (c - lo) / extent));
  }
};

void Mesh::build() {
  nodes_.clear();
  edges_.clear();
  if (triangles.empty()) return;
  Builder b(*this);
  nodes_.reserve(2 * triangles.size() / kLeafSize + 1);
  b.node(0, uint32_t(triangles.size()), 0);
  std::vector<Triangle> sorted(triangles.size());
  for (size_t i = 0; i < sorted.size(); ++i) sorted[i] = triangles[b.order[i]];
  triangles = std::move(sorted);
  edges_.resize(triangles.size());
  for (size_t i = 0; i < triangles.size(); ++i) {
    const auto& p0 = positions[size_t(triangles[i].corners[0].position)];
    const auto& p1 = positions[size_t(triangles[i].corners[1].position)];
    const auto& p2 = positions[size_t(triangles[i].corners[2].position)];
    for (size_t a = 0; a < 3; ++a) {
      edges_[i].a[a] = p0[a];
      edges_[i].e1[a] = p1[a] - p0[a];
      edges_[i].e2[a] = p2[a] - p0[a];
    }
  }
  const Node& root = nodes_[0];
  lo_ = {root.lo[0], root.lo[1], root.lo[2]};
  hi_ = {root.hi[0], root.hi[1], root.hi[2]};
}

namespace {

// Entry distance of the ray into a node's box, or +inf when it misses within (t_min, t_max).
float enter(const float* lo, const float* hi, const float* o, const float* inv, float t_min,
            float t_max) {
  for (int a = 0; a < 3; ++a) {
    const float t0 = (lo[a] - o[a]) * inv[a], t1 = (hi[a] - o[a]) * inv[a];
    t_min = std::max(t_min, std::min(t0, t1));
    t_max = std::min(t_max, std::max(t0, t1));
  }
  return t_min <= t_max ? t_min : kMiss;
}

}  // namespace

template <bool kAnyHit>
bool Mesh::traverse(const Vec3& o, const Vec3& d, double t_min, double t_max, float& t_hit,
                    uint32_t& triangle, float& b1_hit, float& b2_hit) const {
  if (nodes_.empty()) return false;
  const float of[3] = {float(o.x), float(o.y), float(o.z)};
  const float df[3] = {float(d.x), float(d.y), float(d.z)};
  float inv[3];
  for (int a = 0; a < 3; ++a)
    inv[a] = 1.0f / (std::abs(df[a]) > 1e-20f ? df[a] : std::copysign(1e-20f, df[a]));
  float best = float(t_max), best_b1 = 0, best_b2 = 0;
  uint32_t best_triangle = UINT32_MAX;
  const float near = float(t_min);
  // A pushed node keeps its entry distance: whether the ray still reaches it before the best
  // hit so far is then one comparison (the best only shrinks), not a second box test.
  uint32_t stack[64];
  float stack_entry[64];
  int top = 0;
  uint32_t current = 0;
  if (enter(nodes_[0].lo, nodes_[0].hi, of, inv, near, best) == kMiss) return false;
  for (;;) {
    const Node& n = nodes_[current];
    if (n.count > 0) {
      for (uint32_t i = n.start; i < n.start + n.count; ++i) {
        // Moller-Trumbore.
        const Edges& e = edges_[i];
        const float p[3] = {df[1] * e.e2[2] - df[2] * e.e2[1], df[2] * e.e2[0] - df[0] * e.e2[2],
                            df[0] * e.e2[1] - df[1] * e.e2[0]};
        const float det = e.e1[0] * p[0] + e.e1[1] * p[1] + e.e1[2] * p[2];
        if (std::abs(det) < 1e-12f) continue;
        const float inv_det = 1.0f / det;
        const float s[3] = {of[0] - e.a[0], of[1] - e.a[1], of[2] - e.a[2]};
        const float b1 = (s[0] * p[0] + s[1] * p[1] + s[2] * p[2]) * inv_det;
        if (b1 < 0 || b1 > 1) continue;
        const float q[3] = {s[1] * e.e1[2] - s[2] * e.e1[1], s[2] * e.e1[0] - s[0] * e.e1[2],
                            s[0] * e.e1[1] - s[1] * e.e1[0]};
        const float b2 = (df[0] * q[0] + df[1] * q[1] + df[2] * q[2]) * inv_det;
        if (b2 < 0 || b1 + b2 > 1) continue;
        const float t = (e.e2[0] * q[0] + e.e2[1] * q[1] + e.e2[2] * q[2]) * inv_det;
        if (t > near && t < best) {
          best = t, best_b1 = b1, best_b2 = b2, best_triangle = i;
          if (kAnyHit) break;
        }
      }
      if (kAnyHit && best_triangle != UINT32_MAX) break;
    } else {
      uint32_t first = current + 1, second = n.start;
      float t_first = enter(nodes_[first].lo, nodes_[first].hi, of, inv, near, best);
      float t_second = enter(nodes_[second].lo, nodes_[second].hi, of, inv, near, best);
      if (t_second < t_first) std::swap(first, second), std::swap(t_first, t_second);
      if (t_first < kMiss) {
        if (t_second < kMiss && top < 64) stack[top] = second, stack_entry[top++] = t_second;
        current = first;
        continue;
      }
    }
    // Next: the nearest pushed node the ray still enters before the best hit so far.
    bool found = false;
    while (top > 0 && !found) {
      --top;
      current = stack[top];
      found = stack_entry[top] <= best;
    }
    if (!found) break;
  }
  if (best_triangle == UINT32_MAX) return false;
  t_hit = best, triangle = best_triangle, b1_hit = best_b1, b2_hit = best_b2;
  return true;
}

bool Mesh::intersect(const Vec3& o, const Vec3& d, double t_min, double t_max, MeshHit& hit) const {
  float t = 0, b1 = 0, b2 = 0;
  uint32_t triangle = 0;
  if (!traverse<false>(o, d, t_min, t_max, t, triangle, b1, b2)) return false;
  hit.t = t;
  fill_hit(triangle, b1, b2, d, hit);
  return true;
}

bool Mesh::occluded(const Vec3& o, const Vec3& d, double t_min, double t_max) const {
  float t = 0, b1 = 0, b2 = 0;
  uint32_t triangle = 0;
  return traverse<true>(o, d, t_min, t_max, t, triangle, b1, b2);
}

void Mesh::fill_hit(uint32_t index, float b1, float b2, const Vec3& d, MeshHit& hit) const {
  const Triangle& tri = triangles[index];
  const Edges& e = edges_[index];
  const Vec3 e1{e.e1[0], e.e1[1], e.e1[2]}, e2{e.e2[0], e.e2[1], e.e2[2]};
  const Vec3 face = normalize(
      Vec3{e1.y * e2.z - e1.z * e2.y, e1.z * e2.x - e1.x * e2.z, e1.x * e2.y - e1.y * e2.x});
  const double w[3] = {1.0 - b1 - b2, b1, b2};
  Vec3 n = dot(face, d) > 0 ? face * -1.0 : face;
  if (tri.corners[0].normal >= 0 && tri.corners[1].normal >= 0 && tri.corners[2].normal >= 0) {
    Vec3 smooth;
    for (int c = 0; c < 3; ++c) {
      const auto& nc = normals[size_t(tri.corners[size_t(c)].normal)];
      smooth = smooth + Vec3{nc[0], nc[1], nc[2]} * w[c];
    }
    // Exports often wind faces against their normals: keep the side the ray sees.
    if (length(smooth) > 1e-6) n = normalize(dot(smooth, n) < 0 ? smooth * -1.0 : smooth);
  }
  hit.normal = n;
  hit.material = tri.material;
  hit.has_uv = tri.corners[0].uv >= 0 && tri.corners[1].uv >= 0 && tri.corners[2].uv >= 0;
  if (hit.has_uv) {
    hit.u = hit.v = 0;
    for (int c = 0; c < 3; ++c) {
      const auto& t = uvs[size_t(tri.corners[size_t(c)].uv)];
      hit.u += t[0] * w[c];
      hit.v += t[1] * w[c];
    }
  }
}

}  // namespace camdepth::render
