#include "data/render/raytrace.h"

#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>
#include <thread>

#include "data/render/bounds_tree.h"
#include "data/render/mesh.h"
#include "data/render/texture.h"

namespace camdepth::render {
namespace {

constexpr double kEps = 1e-6;

// Slab test of an axis-aligned box: entry/exit distances and the axes hit.
bool slabs(const Vec3& o, const Vec3& d, const Vec3& lo, const Vec3& hi, double& t0, double& t1,
           int& a0, int& a1) {
  t0 = -1e30;
  t1 = 1e30;
  for (int a = 0; a < 3; ++a) {
    const double inv = guarded_inverse(d[a]);
    double ta = (lo[a] - o[a]) * inv, tb = (hi[a] - o[a]) * inv;
    if (ta > tb) std::swap(ta, tb);
    if (ta > t0) t0 = ta, a0 = a;
    if (tb < t1) t1 = tb, a1 = a;
  }
  return t0 <= t1;
}

Vec3 axis(int a, double sign) {
  return {a == 0 ? sign : 0.0, a == 1 ? sign : 0.0, a == 2 ? sign : 0.0};
}

Vec3 rotate_y(const Vec3& v, double yaw) {
  const double c = std::cos(yaw), s = std::sin(yaw);
  return {c * v.x + s * v.z, v.y, -s * v.x + c * v.z};
}

// A turn about the vertical (after a box's lean, if it has one) with its cosines and sines
// worked out once: every ray of an image visits every box and piece, and computing them per
// ray was a sixth of the renderer's time. Upright frames skip the lean, so that their
// arithmetic is what it was before boxes could lean.
struct Turn {
  double c = 1, s = 0, lean_c = 1, lean_s = 0;
  bool leans = false;
  explicit Turn(double yaw, double lean = 0)
      : c(std::cos(yaw)),
        s(std::sin(yaw)),
        lean_c(std::cos(lean)),
        lean_s(std::sin(lean)),
        leans(lean != 0) {}
  Vec3 forward(Vec3 v) const {
    if (leans) v = {v.x, lean_c * v.y - lean_s * v.z, lean_s * v.y + lean_c * v.z};
    return {c * v.x + s * v.z, v.y, -s * v.x + c * v.z};
  }
  Vec3 back(const Vec3& w) const {
    const Vec3 v{c * w.x - s * w.z, w.y, s * w.x + c * w.z};
    if (!leans) return v;
    return {v.x, lean_c * v.y + lean_s * v.z, -lean_s * v.y + lean_c * v.z};
  }
};

// The world bounds of the box lo..hi of a frame at `centre`, turned and scaled, with the margin.
Box turned_bounds(const Vec3& centre, const Vec3& lo, const Vec3& hi, const Turn& turn,
                  double scale) {
  Box b{{1e30, 1e30, 1e30}, {-1e30, -1e30, -1e30}};
  for (int corner = 0; corner < 8; ++corner) {
    const Vec3 local{corner & 1 ? hi.x : lo.x, corner & 2 ? hi.y : lo.y, corner & 4 ? hi.z : lo.z};
    b = enclosing(b, centre + turn.forward(local * scale));
  }
  const Vec3 m{kBoundsMargin, kBoundsMargin, kBoundsMargin};
  b.lo = b.lo - m;
  b.hi = b.hi + m;
  return b;
}

// A shape's world bounds with the margin.
Box bounds_of(const Shape& sh) {
  Box b = world_bounds(sh);
  const Vec3 m{kBoundsMargin, kBoundsMargin, kBoundsMargin};
  return {b.lo - m, b.hi + m};
}

// What a scene's boxes and pieces need per ray, worked out once per image: their turns, and a
// hierarchy of their world bounds (the shapes' indices first, then the meshes'). A ray finds
// the pieces whose bounds it meets before it changes into a piece's frame and enters its
// hierarchy: most rays miss most pieces, and those frame changes and root tests were half of
// the shadow rays' time. The bounds are conservative, so every hit is the one found without
// them.
struct PieceIndex {
  std::vector<Turn> shapes, meshes;
  std::vector<Box> bounds;
  BoundsTree tree;
  explicit PieceIndex(const Scene& s) {
    shapes.reserve(s.shapes.size());
    meshes.reserve(s.meshes.size());
    for (const Shape& sh : s.shapes) {
      shapes.emplace_back(sh.yaw, sh.lean);
      bounds.push_back(bounds_of(sh));
    }
    for (const MeshInstance& m : s.meshes) {
      meshes.emplace_back(m.yaw);
      bounds.push_back(
          turned_bounds(m.position, m.mesh->lo(), m.mesh->hi(), meshes.back(), m.scale));
    }
    tree = BoundsTree(bounds);
  }
};

// Nearest hit of one shape after t_min, in world terms.
void hit_shape(const Shape& sh, const Turn& turn, const Vec3& o, const Vec3& d, Hit& best) {
  if (sh.kind == ShapeKind::kSphere) {
    const Vec3 oc = o - sh.center;
    const double b = dot(oc, d), c = dot(oc, oc) - sh.half.x * sh.half.x, disc = b * b - c;
    if (disc < 0) return;
    const double t = -b - std::sqrt(disc);
    if (t > kEps && (best.t < 0 || t < best.t)) {
      best.t = t;
      best.normal = normalize(o + d * t - sh.center);
      best.material = sh.material;
      best.surface = nullptr;
    }
    return;
  }
  if (sh.kind == ShapeKind::kCylinder) {  // vertical, capped
    const double r = sh.half.x, hh = sh.half.y;
    const double ox = o.x - sh.center.x, oz = o.z - sh.center.z;
    const double a = d.x * d.x + d.z * d.z, b = ox * d.x + oz * d.z, c = ox * ox + oz * oz - r * r;
    if (a > 1e-12) {
      const double disc = b * b - a * c;
      if (disc >= 0) {
        const double t = (-b - std::sqrt(disc)) / a;
        const double y = o.y + d.y * t - sh.center.y;
        if (t > kEps && std::abs(y) <= hh && (best.t < 0 || t < best.t)) {
          best.t = t;
          best.normal = normalize(Vec3{ox + d.x * t, 0, oz + d.z * t});
          best.material = sh.material;
          best.surface = nullptr;
        }
      }
    }
    for (double side : {-1.0, 1.0}) {
      if (std::abs(d.y) < 1e-12) break;
      const double t = (sh.center.y + side * hh - o.y) / d.y;
      const double px = ox + d.x * t, pz = oz + d.z * t;
      if (t > kEps && px * px + pz * pz <= r * r && (best.t < 0 || t < best.t)) {
        best.t = t;
        best.normal = {0, side, 0};
        best.material = sh.material;
        best.surface = nullptr;
      }
    }
    return;
  }
  // Box rotated by yaw: trace in its local frame.
  const Vec3 lo_ = turn.back(o - sh.center), ld = turn.back(d);
  double t0, t1;
  int a0 = 0, a1 = 0;
  if (!slabs(lo_, ld, sh.half * -1.0, sh.half, t0, t1, a0, a1) || t0 <= kEps) return;
  if (best.t < 0 || t0 < best.t) {
    best.t = t0;
    best.normal = turn.forward(axis(a0, ld[a0] > 0 ? -1 : 1));
    best.material = sh.material;
    best.surface = nullptr;
  }
}

// Exit of the room (a union of boxes) for a ray starting inside it: merge the boxes' inside
// intervals into the chain that contains t = 0.
void hit_room(const Scene& s, const Vec3& o, const Vec3& d, Hit& best) {
  double reach = 0;
  int exit_axis = -1, exit_box = -1;
  for (bool grew = true; grew;) {
    grew = false;
    for (size_t b = 0; b < s.room.size(); ++b) {
      double t0, t1;
      int a0 = 0, a1 = 0;
      if (!slabs(o, d, s.room[b].lo, s.room[b].hi, t0, t1, a0, a1)) continue;
      if (t0 <= reach + 1e-9 && t1 > reach + 1e-9) {
        reach = t1;
        exit_axis = a1;
        exit_box = int(b);
        grew = true;
      }
    }
  }
  if (exit_box < 0 || reach <= kEps || (best.t >= 0 && best.t < reach)) return;
  const Vec3 exit = o + d * reach;
  for (const Box& w : s.openings)
    if (exit.x >= w.lo.x && exit.x <= w.hi.x && exit.y >= w.lo.y && exit.y <= w.hi.y &&
        exit.z >= w.lo.z && exit.z <= w.hi.z)
      return;  // out of a window: nothing near
  best.t = reach;
  best.normal = axis(exit_axis, d[exit_axis] > 0 ? -1 : 1);
  best.material =
      exit_axis == 1 ? (d.y < 0 ? s.floor_material : s.ceiling_material) : s.wall_material;
}

// The ray in a piece's own frame, where it keeps its parameter: t is the same distance in the
// world.
void to_mesh_frame(const MeshInstance& m, const Turn& turn, const Vec3& o, const Vec3& d,
                   Vec3& local_o, Vec3& local_d) {
  const double inv = 1.0 / m.scale;
  local_o = turn.back(o - m.position) * inv;
  local_d = turn.back(d) * inv;
}

void hit_mesh(const MeshInstance& m, const Turn& turn, const Vec3& o, const Vec3& d, Hit& best) {
  Vec3 lo_, ld;
  to_mesh_frame(m, turn, o, d, lo_, ld);
  MeshHit h;
  if (!m.mesh->intersect(lo_, ld, kEps, best.t > 0 ? best.t : 1e30, h)) return;
  best.t = h.t;
  best.normal = turn.forward(h.normal);
  best.surface = &m.mesh->materials[size_t(h.material)];
  best.has_uv = h.has_uv;
  best.u = h.u;
  best.v = h.v;
}

Hit nearest_hit(const Scene& s, const PieceIndex& pieces, const Vec3& o, const Vec3& d) {
  Hit best;
  hit_room(s, o, d, best);
  const Ray ray(o, d);
  auto reach = [&] { return best.t > 0 ? best.t : 1e30; };
  // In index order, as a loop over every piece would meet them: of two hits at the same
  // distance the first piece's is kept, whatever the hierarchy's order.
  thread_local std::vector<uint32_t> candidates;
  pieces.tree.candidates(ray, reach(), candidates);
  const size_t shapes = s.shapes.size();
  for (const uint32_t i : candidates) {
    if (!may_hit(pieces.bounds[i], ray, reach())) continue;
    if (i < shapes)
      hit_shape(s.shapes[i], pieces.shapes[i], o, d, best);
    else
      hit_mesh(s.meshes[i - shapes], pieces.meshes[i - shapes], o, d, best);
  }
  if (best.t > 0) best.position = o + d * best.t;
  return best;
}

// Whether a surface lies on the ray with t in (kEps, t_max): the same answer as asking whether
// the nearest hit is nearer than t_max, without finding the nearest or describing it.
bool occluded(const Scene& s, const PieceIndex& pieces, const Vec3& o, const Vec3& d,
              double t_max) {
  const Ray ray(o, d);
  const size_t shapes = s.shapes.size();
  const bool blocked = pieces.tree.any(ray, t_max, [&](uint32_t i) {
    if (i < shapes) {
      Hit h;
      hit_shape(s.shapes[i], pieces.shapes[i], o, d, h);
      return h.t > 0 && h.t < t_max;
    }
    const MeshInstance& m = s.meshes[i - shapes];
    Vec3 lo_, ld;
    to_mesh_frame(m, pieces.meshes[i - shapes], o, d, lo_, ld);
    return m.mesh->occluded(lo_, ld, kEps, t_max);
  });
  if (blocked) return true;
  Hit wall;  // a corner of an L-shaped room between the point and the light
  hit_room(s, o, d, wall);
  return wall.t > 0 && wall.t < t_max;
}

Vec3 shade_hit(const Scene& s, const PieceIndex& pieces, const Hit& hit, const Vec3& dir) {
  const Material& m = hit.surface ? *hit.surface : s.materials[size_t(hit.material)];
  const double uv[2] = {hit.u, hit.v};
  const bool plain = hit.surface && !s.mesh_images && m.pattern == Pattern::kImage;
  const Vec3 albedo =
      plain ? m.base : texture(m, hit.position, hit.normal, hit.has_uv ? uv : nullptr);
  Vec3 out = albedo * s.ambient;
  const Vec3 p = hit.position + hit.normal * 1e-4;
  for (const Light& l : s.lights) {
    const Vec3 to = l.position - p;
    const double dist = length(to);
    const Vec3 ld = to * (1.0 / dist);
    const double ndl = dot(hit.normal, ld);
    if (ndl <= 0) continue;
    if (occluded(s, pieces, p, ld, dist - 1e-3)) continue;  // in shadow
    const double falloff = 1.0 / (dist * dist + 0.3);
    const Vec3 h = normalize(ld - dir);
    const double spec = m.specular * std::pow(std::max(0.0, dot(hit.normal, h)), m.shininess);
    out = out + l.colour * ((albedo * ndl + Vec3{spec, spec, spec}) * falloff);
  }
  return out;
}

}  // namespace

Vec3 box_to_world(const Shape& box, const Vec3& local) {
  return box.center + Turn(box.yaw, box.lean).forward(local);
}

Box world_bounds(const Shape& sh) {
  if (sh.kind != ShapeKind::kBox) {  // upright cylinders and spheres
    const double r = sh.half.x, up = sh.kind == ShapeKind::kSphere ? r : sh.half.y;
    return {sh.center - Vec3{r, up, r}, sh.center + Vec3{r, up, r}};
  }
  Box b{{1e30, 1e30, 1e30}, {-1e30, -1e30, -1e30}};
  for (int corner = 0; corner < 8; ++corner)
    b = enclosing(b, box_to_world(sh, {corner & 1 ? sh.half.x : -sh.half.x,
                                       corner & 2 ? sh.half.y : -sh.half.y,
                                       corner & 4 ? sh.half.z : -sh.half.z}));
  return b;
}

Hit trace(const Scene& s, const Vec3& o, const Vec3& d) {
  return nearest_hit(s, PieceIndex(s), o, d);
}

struct SceneTracer::Index : PieceIndex {
  using PieceIndex::PieceIndex;
};
SceneTracer::SceneTracer(const Scene& s) : scene_(s), index_(std::make_unique<const Index>(s)) {}
SceneTracer::~SceneTracer() = default;
Hit SceneTracer::trace(const Vec3& o, const Vec3& d) const {
  return nearest_hit(scene_, *index_, o, d);
}

bool inside_room(const Scene& s, const Vec3& p, double m) {
  for (const Box& b : s.room)
    if (p.x > b.lo.x + m && p.x < b.hi.x - m && p.y > b.lo.y + m && p.y < b.hi.y - m &&
        p.z > b.lo.z + m && p.z < b.hi.z - m)
      return true;
  return false;
}

bool inside_any_shape(const Scene& s, const Vec3& p, double m) {
  for (const MeshInstance& mi : s.meshes) {
    const Vec3 q = rotate_y(p - mi.position, -mi.yaw) * (1.0 / mi.scale);
    const Vec3 lo = mi.mesh->lo(), hi = mi.mesh->hi();
    const double mm = m / mi.scale;
    if (q.x > lo.x - mm && q.x < hi.x + mm && q.y > lo.y - mm && q.y < hi.y + mm &&
        q.z > lo.z - mm && q.z < hi.z + mm)
      return true;
  }
  for (const Shape& sh : s.shapes) {
    const Vec3 q = Turn(sh.yaw, sh.lean).back(p - sh.center);
    if (sh.kind == ShapeKind::kSphere && length(q) < sh.half.x + m) return true;
    if (sh.kind == ShapeKind::kCylinder && std::hypot(q.x, q.z) < sh.half.x + m &&
        std::abs(q.y) < sh.half.y + m)
      return true;
    if (sh.kind == ShapeKind::kBox && std::abs(q.x) < sh.half.x + m &&
        std::abs(q.y) < sh.half.y + m && std::abs(q.z) < sh.half.z + m)
      return true;
  }
  return false;
}

Vec3 sky_radiance(const Scene& s, const Vec3& d) {
  if (!s.sky_image) return s.sky;
  // Longitude round the image, elevation up it; below the horizon its lowest row, darker.
  const double u = std::atan2(d.x, d.z) / (2 * M_PI) + 0.5;
  const double v = std::clamp(std::asin(std::clamp(d.y, -1.0, 1.0)) / (M_PI / 2), 0.01, 0.99);
  return s.sky * sample_image(*s.sky_image, u, v) * (d.y < 0 ? 0.5 : 1.0);
}

Vec3 shade(const Scene& s, const Hit& hit, const Vec3& dir) {
  return shade_hit(s, PieceIndex(s), hit, dir);
}

Vec3 camera_to_world(const Pose& p, const Vec3& c) {
  // Camera y points down; world y up. Roll about z, pitch about x, then yaw about y.
  Vec3 v{c.x, -c.y, c.z};
  const double cr = std::cos(p.roll), sr = std::sin(p.roll);
  v = {cr * v.x - sr * v.y, sr * v.x + cr * v.y, v.z};
  const double cp = std::cos(p.pitch), sp = std::sin(p.pitch);
  v = {v.x, cp * v.y + sp * v.z, -sp * v.y + cp * v.z};
  return rotate_y(v, p.yaw);
}

Vec3 world_to_camera(const Pose& p, const Vec3& w) {
  Vec3 v = rotate_y(w, -p.yaw);
  const double cp = std::cos(p.pitch), sp = std::sin(p.pitch);
  v = {v.x, cp * v.y - sp * v.z, sp * v.y + cp * v.z};
  const double cr = std::cos(p.roll), sr = std::sin(p.roll);
  v = {cr * v.x + sr * v.y, -sr * v.x + cr * v.y, v.z};
  return {v.x, -v.y, v.z};
}

Vec3 camera_ray(const CameraView& cam, double u, double v, double* z_per_t) {
  const Vec3 c{(u - cam.k.cx) / cam.k.fx, (v - cam.k.cy) / cam.k.fy, 1.0};
  const double len = length(c);
  if (z_per_t) *z_per_t = 1.0 / len;
  return camera_to_world(cam.pose, c * (1.0 / len));
}

namespace {

template <typename F>
void parallel_rows(int rows, int threads, F&& f) {
  const int n = threads > 0 ? threads : std::max(1u, std::thread::hardware_concurrency());
  std::vector<std::thread> pool;
  for (int t = 0; t < n; ++t)
    pool.emplace_back([&, t] {
      for (int y = t; y < rows; y += n) f(y);
    });
  for (auto& th : pool) th.join();
}

}  // namespace

Rendered render_view(const Scene& s, const CameraView& cam, const RenderOptions& o) {
  Rendered r;
  r.radiance.create(cam.height, cam.width, CV_32FC3);
  r.depth.create(cam.height, cam.width, CV_32F);
  r.normals.create(cam.height, cam.width, CV_32FC3);
  const int n = std::max(1, o.samples_per_axis);
  const PieceIndex pieces(s);
  parallel_rows(cam.height, o.threads, [&](int v) {
    for (int u = 0; u < cam.width; ++u) {
      double zpt;
      const Vec3 centre = camera_ray(cam, u + 0.5, v + 0.5, &zpt);
      const Hit h = nearest_hit(s, pieces, cam.pose.position, centre);
      const double z = h.t > 0 ? h.t * zpt : 0;
      r.depth.at<float>(v, u) = (z > 0 && z < o.max_depth) ? float(z) : 0.f;
      const Vec3 nc = h.t > 0 ? world_to_camera(cam.pose, h.normal) : Vec3{};
      r.normals.at<cv::Vec3f>(v, u) = {float(nc.x), float(nc.y), float(nc.z)};
      Vec3 sum;
      for (int sy = 0; sy < n; ++sy)
        for (int sx = 0; sx < n; ++sx) {
          const Vec3 d = camera_ray(cam, u + (sx + 0.5) / n, v + (sy + 0.5) / n, nullptr);
          const Hit hs = (n == 1) ? h : nearest_hit(s, pieces, cam.pose.position, d);
          sum = sum + (hs.t > 0 ? shade_hit(s, pieces, hs, d) : sky_radiance(s, d));
        }
      sum = sum * (1.0 / (n * n));
      r.radiance.at<cv::Vec3f>(v, u) = {float(sum.x), float(sum.y), float(sum.z)};
    }
  });
  return r;
}

Panorama render_panorama(const Scene& s, const Vec3& position, int width, const RenderOptions& o) {
  const int height = width / 2;
  Panorama p;
  p.radiance.create(height, width, CV_32FC3);
  p.distance.create(height, width, CV_32F);
  const PieceIndex pieces(s);
  parallel_rows(height, o.threads, [&](int v) {
    const double lat = M_PI / 2 - (v + 0.5) / height * M_PI;
    for (int u = 0; u < width; ++u) {
      const double lon = (u + 0.5) / width * 2 * M_PI - M_PI;
      const Vec3 d{std::cos(lat) * std::sin(lon), std::sin(lat), std::cos(lat) * std::cos(lon)};
      const Hit h = nearest_hit(s, pieces, position, d);
      p.distance.at<float>(v, u) = h.t > 0 && h.t < o.max_depth ? float(h.t) : 0.f;
      const Vec3 c = h.t > 0 ? shade_hit(s, pieces, h, d) : sky_radiance(s, d);
      p.radiance.at<cv::Vec3f>(v, u) = {float(c.x), float(c.y), float(c.z)};
    }
  });
  return p;
}

PerspectiveSample sample_perspective(const Panorama& pano, int width, int height,
                                     const Intrinsics& k, double yaw, double pitch, double roll) {
  CameraView cam;
  cam.width = width;
  cam.height = height;
  cam.k = k;
  cam.pose.yaw = yaw;
  cam.pose.pitch = pitch;
  cam.pose.roll = roll;
  cv::Mat mapx(height, width, CV_32F), mapy(height, width, CV_32F), zscale(height, width, CV_32F);
  const int pw = pano.distance.cols, ph = pano.distance.rows;
  for (int v = 0; v < height; ++v)
    for (int u = 0; u < width; ++u) {
      double zpt;
      const Vec3 d = camera_ray(cam, u + 0.5, v + 0.5, &zpt);
      const double lon = std::atan2(d.x, d.z), lat = std::asin(std::clamp(d.y, -1.0, 1.0));
      mapx.at<float>(v, u) = float((lon + M_PI) / (2 * M_PI) * pw - 0.5);
      mapy.at<float>(v, u) = float((M_PI / 2 - lat) / M_PI * ph - 0.5);
      zscale.at<float>(v, u) = float(zpt);
    }
  PerspectiveSample out;
  cv::remap(pano.radiance, out.rgb, mapx, mapy, cv::INTER_LINEAR, cv::BORDER_WRAP);
  // Nearest for distance: interpolating across a depth edge would invent surfaces.
  cv::Mat dist;
  cv::remap(pano.distance, dist, mapx, mapy, cv::INTER_NEAREST, cv::BORDER_WRAP);
  out.depth = dist.mul(zscale);
  return out;
}

}  // namespace camdepth::render
