#pragma once
// Procedural indoor scenes, independent of any camera: rooms (a box, an L-shape or a
// corridor, as unions of boxes seen from inside), furniture built from boxes, cylinders and
// spheres with real-world sizes, procedural materials and point lights. World frame: x right,
// y up, z forward, metres.
#include <algorithm>
#include <array>
#include <cstdint>
#include <memory>
#include <opencv2/core.hpp>
#include <random>
#include <vector>

namespace camdepth::render {

struct Vec3 {
  double x = 0, y = 0, z = 0;
  Vec3 operator+(const Vec3& o) const { return {x + o.x, y + o.y, z + o.z}; }
  Vec3 operator-(const Vec3& o) const { return {x - o.x, y - o.y, z - o.z}; }
  Vec3 operator*(double s) const { return {x * s, y * s, z * s}; }
  Vec3 operator*(const Vec3& o) const { return {x * o.x, y * o.y, z * o.z}; }
  double operator[](int a) const { return a == 0 ? x : a == 1 ? y : z; }
};
double dot(const Vec3& a, const Vec3& b);
Vec3 normalize(const Vec3& v);
double length(const Vec3& v);

enum class Pattern { kSolid, kChecker, kStripes, kTiles, kNoise, kWood, kImage };

struct Material {
  Vec3 base, second;  // linear RGB albedo
  Pattern pattern = Pattern::kSolid;
  double scale = 0.5;  // metres per pattern period (an image: its width on the surface)
  double scale_v = 0;  // an image's height on the surface; 0: as scale
  double specular = 0.05, shininess = 20;
  double opacity = 1;                    // meshes' glass: below 0.5 it is left out of the geometry
  std::shared_ptr<const cv::Mat> image;  // kImage: 8-bit sRGB, RGB order, tiled
};

enum class ShapeKind { kBox, kCylinder, kSphere };

struct Shape {
  ShapeKind kind = ShapeKind::kBox;
  Vec3 center;
  Vec3 half;       // box: half extents; cylinder: (radius, half height, -); sphere: (radius, -, -)
  double yaw = 0;  // rotation about the vertical axis (boxes)
  int material = 0;
  // Boxes: a tilt about the box's own x axis before the yaw, as a book leans against a wall;
  // > 0 tips its top towards its +z.
  double lean = 0;
};
// A point given in a box's own frame (centred, before lean and yaw), in the world.
Vec3 box_to_world(const Shape& box, const Vec3& local);

struct Light {
  Vec3 position;
  Vec3 colour;  // linear RGB power (intensity at 1 m)
};

struct Box {
  Vec3 lo, hi;
};
// The smallest box holding b and p.
inline Box enclosing(const Box& b, const Vec3& p) {
  return {{std::min(b.lo.x, p.x), std::min(b.lo.y, p.y), std::min(b.lo.z, p.z)},
          {std::max(b.hi.x, p.x), std::max(b.hi.y, p.y), std::max(b.hi.z, p.z)}};
}

// The smallest axis-aligned box holding a shape.
Box world_bounds(const Shape& shape);

// The open inside of a shelf's compartment (axis-aligned, as the walls it stands against),
// and the direction its open side faces.
struct Compartment {
  Box inside;
  Vec3 facing;
};

class Mesh;
// A catalogue piece standing in the room: its mesh (bottom centre at the origin) placed at
// `position`, turned by `yaw` about the vertical and scaled by `scale`.
struct MeshInstance {
  std::shared_ptr<const Mesh> mesh;
  Vec3 position;
  double yaw = 0, scale = 1;
  int piece = -1;  // index in the catalogue
  int host = -1;   // the instance it stands on (a table, a counter, a shelf), or -1
};

struct Scene {
  std::vector<Box> room;  // interior is the union of these boxes
  int floor_material = 0, ceiling_material = 1, wall_material = 2;
  std::vector<Material> materials;
  std::vector<Shape> shapes;
  std::vector<MeshInstance> meshes;
  std::vector<Box> openings;  // windows: a ray leaving the room through one sees the sky
  std::vector<Compartment> compartments;  // shelves' compartments, for views into them
  std::vector<Light> lights;
  Vec3 ambient;
  Vec3 sky;  // radiance where no surface is hit (times sky_image's colour there, if any)
  std::shared_ptr<const cv::Mat> sky_image;  // 8-bit sRGB, the upper hemisphere all round
  bool mesh_images = true;  // false: meshes show their materials' colours, not their images
  double camera_low = 0.4, camera_high = 2.0;  // heights of the views across the room, metres
};

Scene generate_scene(uint64_t seed);

// A procedural material: kind 0 paint (walls, ceilings), 1 flooring, 2 wood, 3 anything,
// 4 cardboard, 5 sheet metal, 6 printed packaging (book covers, boxes, cans).
Material random_material(std::mt19937_64& r, int kind);

// Camera pose: position, and yaw / pitch / roll in radians (pitch > 0 looks up).
struct Pose {
  Vec3 position;
  double yaw = 0, pitch = 0, roll = 0;
};

// What share of the views are each kind of close view; the rest look across the room.
struct ViewMix {
  double close = 0, tabletop = 0, shelf = 0;
};

// A plausible hand-held or robot-mounted viewpoint: inside the room, outside furniture,
// the scene's camera heights (0.4-2 m; furnished rooms 0.3-1.8 m), not staring into a wall at
// arm's length. Of the kinds of `mix`, each drawn only when above 0 and in this order:
// - shelf: a view into one of the scene's shelf compartments from just outside it, the
//   camera 0.3-0.8 m from the things inside, nearly level, as a picking robot's camera sees a
//   shelf bin;
// - tabletop: the camera 0.35-1.2 m from the things standing on a table, counter or shelf,
//   looking down at them (6-65 degrees) as a manipulator's or a hand-held camera does;
// - close: a close view of a piece of furniture (its first surface 0.2-1.25 m away, the camera
//   0.3-1.8 m high), as table-top and shelf cameras see.
// Scenes without what a kind looks at get one of the other views.
Pose sample_pose(const Scene& s, std::mt19937_64& rng, const ViewMix& mix = {});

}  // namespace camdepth::render
