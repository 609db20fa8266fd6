#include "data/render/scene.h"

#include <algorithm>
#include <cmath>
#include <utility>

#include "data/render/mesh.h"
#include "data/render/random.h"
#include "data/render/raytrace.h"

namespace camdepth::render {

double dot(const Vec3& a, const Vec3& b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
double length(const Vec3& v) { return std::sqrt(dot(v, v)); }
Vec3 normalize(const Vec3& v) { return v * (1.0 / std::max(length(v), 1e-12)); }

namespace {

Vec3 hsv(double h, double s, double v) {
  const double c = v * s, x = c * (1 - std::abs(std::fmod(h / 60.0, 2) - 1)), m = v - c;
  Vec3 rgb;
  if (h < 60)
    rgb = {c, x, 0};
  else if (h < 120)
    rgb = {x, c, 0};
  else if (h < 180)
    rgb = {0, c, x};
  else if (h < 240)
    rgb = {0, x, c};
  else if (h < 300)
    rgb = {x, 0, c};
  else
    rgb = {c, 0, x};
  const Vec3 srgb = rgb + Vec3{m, m, m};
  return {std::pow(srgb.x, 2.2), std::pow(srgb.y, 2.2), std::pow(srgb.z, 2.2)};  // to linear
}

}  // namespace

// Interior palettes: muted walls, woods, fabrics, the odd saturated object.
Material random_material(Rng& r, int kind) {
  Material m;
  double h = uniform(r, 0, 360), s = uniform(r, 0.05, 0.35), v = uniform(r, 0.5, 0.95);
  switch (kind) {
    case 0:  // wall or ceiling: pale paint, plaster noise or wallpaper stripes
      m.pattern =
          chance(r, 0.6) ? Pattern::kNoise : (chance(r, 0.5) ? Pattern::kStripes : Pattern::kSolid);
      s = uniform(r, 0, 0.2);
      v = uniform(r, 0.6, 0.95);
      break;
    case 1:  // floor: wood, tiles, carpet
      m.pattern = std::array{Pattern::kWood, Pattern::kTiles, Pattern::kChecker,
                             Pattern::kNoise}[pick(r, 4)];
      h = uniform(r, 15, 45);
      s = uniform(r, 0.2, 0.6);
      v = uniform(r, 0.3, 0.8);
      break;
    case 2:  // wooden furniture
      m.pattern = Pattern::kWood;
      h = uniform(r, 15, 40);
      s = uniform(r, 0.35, 0.7);
      v = uniform(r, 0.25, 0.7);
      break;
    case 4:  // cardboard: brown, matte, fibrous
      m.pattern = Pattern::kNoise;
      h = uniform(r, 24, 40);
      s = uniform(r, 0.35, 0.6);
      v = uniform(r, 0.35, 0.75);
      m.specular = 0.02;
      break;
    case 5:  // sheet metal: grey, faintly blue, with highlights
      m.pattern = chance(r, 0.5) ? Pattern::kNoise : Pattern::kSolid;
      h = uniform(r, 190, 230);
      s = uniform(r, 0, 0.08);
      v = uniform(r, 0.45, 0.85);
      m.specular = uniform(r, 0.3, 0.8);
      m.shininess = uniform(r, 30, 150);
      break;
    default: {  // anything: fabric, plastic, metal; 6, printed packaging: saturated, glossier
      const bool printed = kind == 6;
      m.pattern = std::array{Pattern::kSolid, Pattern::kNoise, Pattern::kStripes,
                             Pattern::kChecker}[pick(r, 4)];
      s = printed ? uniform(r, 0.4, 1.0) : uniform(r, 0.1, 0.9);
      v = printed ? uniform(r, 0.3, 1.0) : uniform(r, 0.2, 0.9);
      const bool shiny = chance(r, printed ? 0.5 : 0.3);
      m.specular = !shiny ? 0.05 : printed ? uniform(r, 0.1, 0.4) : uniform(r, 0.2, 0.6);
      m.shininess = uniform(r, 10, 80);
    }
  }
  m.base = hsv(h, s, v);
  // One draw per statement throughout: the order of draws within an expression is up to the
  // compiler, and a seed must give the same scene whichever compiled it.
  const double darker = uniform(r, 0.55, 0.85);
  const double hue_shift = uniform(r, -20, 20);
  m.second = hsv(std::fmod(h + hue_shift + 360, 360), s, v * darker);
  m.scale = uniform(r, 0.1, 0.8);
  if (kind == 6) m.scale *= 0.2;  // print is finer than furniture's grain
  return m;
}

namespace {

int add_material(Scene& s, const Material& m) {
  s.materials.push_back(m);
  return int(s.materials.size()) - 1;
}

void add_box(Scene& s, Vec3 c, Vec3 half, double yaw, int mat) {
  s.shapes.push_back({ShapeKind::kBox, c, half, yaw, mat});
}

// Floor-standing furniture at (x, z) with footprint radius; returns false if it overlaps.
struct Footprint {
  double x, z, r;
};

bool free_spot(const std::vector<Footprint>& used, const Scene& s, double x, double z, double r) {
  for (const Footprint& f : used)
    if (std::hypot(f.x - x, f.z - z) < f.r + r) return false;
  // Entirely inside the room: all four corners of the footprint's square.
  for (double dx : {-r, r})
    for (double dz : {-r, r})
      if (!inside_room(s, {x + dx, 0.5, z + dz}, 0.05)) return false;
  return true;
}

void add_table(Scene& s, Rng& r, double x, double z, double yaw, int mat) {
  const double w = uniform(r, 0.8, 1.8) / 2, d = uniform(r, 0.5, 1.0) / 2,
               h = uniform(r, 0.68, 0.78);
  const double t = uniform(r, 0.025, 0.05), leg = uniform(r, 0.02, 0.035);
  add_box(s, {x, h - t / 2, z}, {w, t / 2, d}, yaw, mat);
  const double c = std::cos(yaw), sn = std::sin(yaw);
  for (double lx : {-w + 2 * leg, w - 2 * leg})
    for (double lz : {-d + 2 * leg, d - 2 * leg})
      add_box(s, {x + c * lx + sn * lz, (h - t) / 2, z - sn * lx + c * lz}, {leg, (h - t) / 2, leg},
              yaw, mat);
  if (chance(r, 0.5)) {  // something on it
    const int m2 = add_material(s, random_material(r, 3));
    if (chance(r, 0.5)) {
      const double rad = uniform(r, 0.05, 0.15);
      s.shapes.push_back({ShapeKind::kSphere, {x, h + rad, z}, {rad, 0, 0}, 0, m2});
    } else {
      const double rad = uniform(r, 0.04, 0.12), hh = uniform(r, 0.05, 0.2);
      s.shapes.push_back({ShapeKind::kCylinder, {x + 0.2 * w, h + hh, z}, {rad, hh, 0}, 0, m2});
    }
  }
}

void add_shelf(Scene& s, Rng& r, double x, double z, double yaw, int mat) {
  const double w = uniform(r, 0.6, 1.4) / 2, d = uniform(r, 0.25, 0.4) / 2,
               h = uniform(r, 1.0, 2.1);
  const double t = 0.02;
  const double c = std::cos(yaw), sn = std::sin(yaw);
  auto local = [&](double lx, double ly, double lz) {
    return Vec3{x + c * lx + sn * lz, ly, z - sn * lx + c * lz};
  };
  add_box(s, local(-w + t, h / 2, 0), {t, h / 2, d}, yaw, mat);
  add_box(s, local(w - t, h / 2, 0), {t, h / 2, d}, yaw, mat);
  add_box(s, local(0, h / 2, -d + t / 2), {w, h / 2, t / 2}, yaw, mat);  // back panel
  const int boards = 2 + pick(r, 4);
  for (int i = 0; i <= boards; ++i)
    add_box(s, local(0, t + i * (h - 2 * t) / boards, 0), {w, t, d}, yaw, mat);
  const int items = pick(r, 6);
  for (int i = 0; i < items; ++i) {  // books and boxes on the boards
    const int b = pick(r, boards);
    const double bh = uniform(r, 0.1, std::min(0.3, (h - 2 * t) / boards - 0.03)) / 2;
    const double bw = uniform(r, 0.05, 0.25) / 2;
    const int item_material = add_material(s, random_material(r, 3));
    const double along = uniform(r, -w + 0.1, w - 0.1);
    add_box(s, local(along, 2 * t + b * (h - 2 * t) / boards + bh, 0), {bw, bh, d * 0.8}, yaw,
            item_material);
  }
}

void furnish(Scene& s, Rng& r) {
  std::vector<Footprint> used;
  const Box& main = s.room[0];
  const int count = 3 + pick(r, 12);
  for (int i = 0, tries = 0; i < count && tries < 200; ++tries) {
    const double x = uniform(r, main.lo.x + 0.3, main.hi.x - 0.3);
    const double z = uniform(r, main.lo.z + 0.3, main.hi.z - 0.3);
    const int kind = pick(r, 7);
    const double yaw = chance(r, 0.6) ? pick(r, 4) * M_PI / 2 : uniform(r, 0, M_PI);
    const double radius = kind == 0 ? 1.0 : kind == 4 ? 0.35 : 0.7;
    if (!free_spot(used, s, x, z, radius)) continue;
    used.push_back({x, z, radius});
    ++i;
    const int mat = add_material(s, random_material(r, chance(r, 0.5) ? 2 : 3));
    switch (kind) {
      case 0:
        add_table(s, r, x, z, yaw, mat);
        break;
      case 1:
        add_shelf(s, r, x, z, yaw, mat);
        break;
      case 2: {  // cabinet or crate
        const Vec3 half{uniform(r, 0.2, 0.6), uniform(r, 0.2, 0.9), uniform(r, 0.2, 0.4)};
        add_box(s, {x, half.y, z}, half, yaw, mat);
        break;
      }
      case 3: {  // bed or sofa: a low slab with a back
        const Vec3 half{uniform(r, 0.8, 1.0), uniform(r, 0.2, 0.28), uniform(r, 0.45, 0.8)};
        add_box(s, {x, half.y, z}, half, yaw, mat);
        const double c = std::cos(yaw), sn = std::sin(yaw);
        const double back = 0.08;
        add_box(s, {x + sn * (-half.z + back), half.y * 2 + 0.2, z + c * (-half.z + back)},
                {half.x, 0.2 + half.y * 0.2, back}, yaw, mat);
        break;
      }
      case 4: {  // bin, stool, pillar
        const bool pillar = chance(r, 0.2);
        const double rad = pillar ? uniform(r, 0.15, 0.3) : uniform(r, 0.1, 0.3);
        const double hh = pillar ? (main.hi.y - main.lo.y) / 2 : uniform(r, 0.15, 0.6);
        s.shapes.push_back({ShapeKind::kCylinder, {x, hh, z}, {rad, hh, 0}, 0, mat});
        break;
      }
      case 5: {  // ball
        const double rad = uniform(r, 0.1, 0.35);
        s.shapes.push_back({ShapeKind::kSphere, {x, rad, z}, {rad, 0, 0}, 0, mat});
        break;
      }
      default: {  // chair: seat, legs, back
        const double sw = uniform(r, 0.2, 0.25), sh = uniform(r, 0.42, 0.48);
        add_box(s, {x, sh, z}, {sw, 0.025, sw}, yaw, mat);
        const double c = std::cos(yaw), sn = std::sin(yaw);
        for (double lx : {-sw + 0.03, sw - 0.03})
          for (double lz : {-sw + 0.03, sw - 0.03})
            add_box(s, {x + c * lx + sn * lz, sh / 2, z - sn * lx + c * lz}, {0.02, sh / 2, 0.02},
                    yaw, mat);
        add_box(s, {x + sn * (-sw), sh + 0.25, z + c * (-sw)}, {sw, 0.22, 0.02}, yaw, mat);
      }
    }
  }
  // Wall decorations: pictures and doors, thin boxes against the main room's walls.
  const int deco = pick(r, 5);
  for (int i = 0; i < deco; ++i) {
    const bool door = chance(r, 0.3);
    const double w = door ? 0.45 : uniform(r, 0.15, 0.6), h = door ? 1.02 : uniform(r, 0.15, 0.5);
    const double y = door ? h : uniform(r, 1.0, 1.8);
    const int wall = pick(r, 4);
    const int mat = add_material(s, random_material(r, door ? 2 : 3));
    const double t = 0.02;
    if (wall < 2) {
      const double zw = wall == 0 ? main.lo.z + t : main.hi.z - t;
      add_box(s, {uniform(r, main.lo.x + w + 0.1, main.hi.x - w - 0.1), y, zw}, {w, h, t}, 0, mat);
    } else {
      const double xw = wall == 2 ? main.lo.x + t : main.hi.x - t;
      add_box(s, {xw, y, uniform(r, main.lo.z + w + 0.1, main.hi.z - w - 0.1)}, {t, h, w}, 0, mat);
    }
  }
}

}  // namespace

Scene generate_scene(uint64_t seed) {
  Rng r(seed * 0x9E3779B97F4A7C15ull + 1);
  Scene s;
  s.materials.push_back(random_material(r, 1));  // floor
  s.materials.push_back(random_material(r, 0));  // ceiling
  s.materials.back().base = s.materials.back().base * 1.1;
  s.materials.push_back(random_material(r, 0));  // walls
  const double height = uniform(r, 2.4, 3.4);
  const int layout = pick(r, 3);
  if (layout == 2) {  // corridor
    const double w = uniform(r, 1.4, 2.6), l = uniform(r, 6, 15);
    s.room.push_back({{-w / 2, 0, -2}, {w / 2, height, l - 2}});
  } else {
    const double w = uniform(r, 2.5, 8), d = uniform(r, 3, 9);
    s.room.push_back({{-w / 2, 0, -d / 3}, {w / 2, height, 2 * d / 3}});
    if (layout == 1) {  // L-shape: a second wing off one side
      const double ww = uniform(r, 1.5, 4), wd = uniform(r, 1.5, d * 0.8);
      const double side = chance(r, 0.5) ? 1 : -1;
      const double x0 = side > 0 ? w / 2 - 0.01 : -w / 2 - ww + 0.01;
      s.room.push_back({{x0, 0, 2 * d / 3 - wd}, {x0 + ww, height, 2 * d / 3}});
    }
  }
  furnish(s, r);
  const int lights = 1 + pick(r, 4);
  const Box& main = s.room[0];
  const double warmth = uniform(r, -0.15, 0.15);
  for (int i = 0; i < lights; ++i) {
    const double power = uniform(r, 1.5, 6.0);
    s.lights.push_back(
        {{uniform(r, main.lo.x + 0.3, main.hi.x - 0.3), height - uniform(r, 0.1, 0.6),
          uniform(r, main.lo.z + 0.3, main.hi.z - 0.3)},
         Vec3{1 + warmth, 1, 1 - warmth} * power});
  }
  const double amb = uniform(r, 0.03, 0.15);
  s.ambient = {amb * (1 + warmth), amb, amb * (1 - warmth)};
  return s;
}

namespace {

Vec3 forward_of(const Pose& p) {
  return {std::sin(p.yaw) * std::cos(p.pitch), std::sin(p.pitch),
          std::cos(p.yaw) * std::cos(p.pitch)};
}

// A point on the upper part of a piece of furniture, where people put things and look.
Vec3 point_on(const Shape& shape, Rng& rng) {
  const double across = shape.kind == ShapeKind::kBox ? shape.half.x : shape.half.x * 0.7;
  const double c = std::cos(shape.yaw), sn = std::sin(shape.yaw);
  const double lx = uniform(rng, -across, across) * 0.8;
  const double lz =
      shape.kind == ShapeKind::kBox ? uniform(rng, -shape.half.z, shape.half.z) * 0.8 : 0;
  const double up = shape.kind == ShapeKind::kSphere ? shape.half.x : shape.half.y;
  return {shape.center.x + c * lx + sn * lz, shape.center.y + uniform(rng, -0.3, 1.0) * up,
          shape.center.z - sn * lx + c * lz};
}

// A point on the upper part of a placed catalogue piece.
Vec3 point_on(const MeshInstance& m, Rng& rng) {
  const Vec3 lo = m.mesh->lo(), hi = m.mesh->hi();
  const Vec3 local{uniform(rng, lo.x, hi.x) * 0.8, lo.y + (hi.y - lo.y) * uniform(rng, 0.3, 1.0),
                   uniform(rng, lo.z, hi.z) * 0.8};
  const double c = std::cos(m.yaw), sn = std::sin(m.yaw);
  return m.position +
         Vec3{c * local.x + sn * local.z, local.y, -sn * local.x + c * local.z} * m.scale;
}

// How close an arm's-length view may stand: the camera's highest point, its clearance from
// furniture, and the nearest its first surface may be.
struct Reach {
  double highest, clearance, nearest;
};

// Places the camera of `p` (its direction already drawn) `distance` before `target` and says
// whether it stands where such a view can: 0.3 m up at least, inside the room and out of
// furniture, seeing the target's surroundings first rather than a wall in between.
bool aim_at(const Scene& s, const Vec3& target, double distance, const Reach& reach, Pose& p) {
  const Vec3 forward = forward_of(p);
  p.position = target - forward * distance;
  if (p.position.y < 0.3 || p.position.y > reach.highest) return false;
  if (!inside_room(s, p.position, 0.1) || inside_any_shape(s, p.position, reach.clearance))
    return false;
  const double first = trace(s, p.position, forward).t;
  return first > reach.nearest && first < distance + 0.05;
}

// Arm's-length views of furniture, as a hand-held camera or a manipulator sees a table top or
// a shelf: the camera 0.25-1.2 m from a point on a shape, mostly looking down at it.
bool sample_close_pose(const Scene& s, Rng& rng, Pose& p) {
  const int targets = int(s.shapes.size() + s.meshes.size());
  if (targets == 0) return false;
  for (int tries = 0; tries < 100; ++tries) {
    const int t = pick(rng, targets);
    const Vec3 target = t < int(s.shapes.size())
                            ? point_on(s.shapes[size_t(t)], rng)
                            : point_on(s.meshes[size_t(t) - s.shapes.size()], rng);
    const double distance = uniform(rng, 0.25, 1.2);
    p.yaw = uniform(rng, -M_PI, M_PI);
    p.pitch = -uniform(rng, -0.15, 1.1);
    p.roll = uniform(rng, -0.15, 0.15);
    if (aim_at(s, target, distance, {1.8, 0.1, 0.2}, p)) return true;
  }
  return false;
}

// Real table-top cameras look down at a cluster of things from about arm's length; the
// target is a point among the things on one top, so that they fill the view.
bool sample_tabletop_pose(const Scene& s, Rng& rng, Pose& p) {
  std::vector<size_t> items;
  for (size_t i = 0; i < s.meshes.size(); ++i)
    if (s.meshes[i].host >= 0) items.push_back(i);
  if (items.empty()) return false;
  for (int tries = 0; tries < 100; ++tries) {
    const MeshInstance& item = s.meshes[items[size_t(pick(rng, int(items.size())))]];
    const double height = (item.mesh->hi().y - item.mesh->lo().y) * item.scale;
    const Vec3 target =
        item.position +
        Vec3{uniform(rng, -0.15, 0.15), height * uniform(rng, 0.0, 0.6), uniform(rng, -0.15, 0.15)};
    const double distance = uniform(rng, 0.35, 1.2);
    p.yaw = uniform(rng, -M_PI, M_PI);
    p.pitch = -uniform(rng, 0.1, 1.13);
    p.roll = uniform(rng, -0.1, 0.1);
    if (aim_at(s, target, distance, {1.9, 0.05, 0.15}, p)) return true;
  }
  return false;
}

// How far along `facing` the front and the back of a compartment are.
std::pair<double, double> front_and_back(const Compartment& c) {
  const double a = dot(c.inside.lo, c.facing), b = dot(c.inside.hi, c.facing);
  return {std::max(a, b), std::min(a, b)};
}

// A picking robot's or a stock-taking camera looks into one shelf bin from just outside it,
// nearly level, the things in the bin and its walls filling the view (the RealSense F200's
// scene); the target is a point in the back of the compartment, so the bin is seen into.
bool sample_shelf_pose(const Scene& s, Rng& rng, Pose& p) {
  if (s.compartments.empty()) return false;
  for (int tries = 0; tries < 200; ++tries) {
    const Compartment& c = s.compartments[size_t(pick(rng, int(s.compartments.size())))];
    const Box& in = c.inside;
    Vec3 target{uniform(rng, in.lo.x, in.hi.x),
                in.lo.y + (in.hi.y - in.lo.y) * uniform(rng, 0.05, 0.6),
                uniform(rng, in.lo.z, in.hi.z)};
    const auto [front, back] = front_and_back(c);
    const double depth = back + uniform(rng, 0.0, 0.6) * (front - back);  // the back of the bin
    target = target + c.facing * (depth - dot(target, c.facing));
    p.yaw = std::atan2(-c.facing.x, -c.facing.z) + uniform(rng, -0.4, 0.4);
    p.pitch = -uniform(rng, -0.15, 0.55);
    p.roll = uniform(rng, -0.1, 0.1);
    const double distance = uniform(rng, 0.3, 0.8);
    if (!aim_at(s, target, distance, {1.9, 0.05, 0.08}, p) ||
        dot(p.position, c.facing) < front + 0.02)
      continue;
    // Into the bin, not at the edge of a board in front of it.
    if (trace(s, p.position, forward_of(p)).t > 0.7 * distance) return true;
  }
  return false;
}

}  // namespace

Pose sample_pose(const Scene& s, std::mt19937_64& rng, const ViewMix& mix) {
  Pose p;
  // Each kind of view is drawn only when asked for, so that renders without it stay as they
  // were.
  if (mix.shelf > 0 && chance(rng, mix.shelf) && sample_shelf_pose(s, rng, p)) return p;
  if (mix.tabletop > 0 && chance(rng, mix.tabletop) && sample_tabletop_pose(s, rng, p)) return p;
  if (mix.close > 0 && chance(rng, mix.close) && sample_close_pose(s, rng, p)) return p;
  const Box& main = s.room[0];
  const Vec3 centre = (main.lo + main.hi) * 0.5;
  for (int tries = 0; tries < 200; ++tries) {
    p.position = {uniform(rng, main.lo.x + 0.2, main.hi.x - 0.2),
                  uniform(rng, s.camera_low, s.camera_high),
                  uniform(rng, main.lo.z + 0.2, main.hi.z - 0.2)};
    // Mostly towards the room, as people and robots look; sometimes anywhere.
    const double to_centre = std::atan2(centre.x - p.position.x, centre.z - p.position.z);
    p.yaw = chance(rng, 0.75) ? to_centre + uniform(rng, -1.0, 1.0) : uniform(rng, -M_PI, M_PI);
    p.pitch = uniform(rng, -0.6, 0.25);
    p.roll = uniform(rng, -0.12, 0.12);
    if (!inside_room(s, p.position, 0.15) || inside_any_shape(s, p.position, 0.15)) continue;
    const Vec3 forward = forward_of(p);
    // Late tries accept closer views: a small or crowded room has no far ones.
    if (trace(s, p.position, forward).t > (tries < 150 ? 1.5 : 0.8)) return p;
  }
  return p;  // a crowded scene: take the last try
}

}  // namespace camdepth::render
