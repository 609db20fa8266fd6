#include "data/render/furnish.h"

#include <algorithm>
#include <cctype>
#include <cmath>

#include "data/render/random.h"
#include "data/render/raytrace.h"

namespace camdepth::render {
namespace {

// Floor plans in metres (width, depth ranges), in the order of RoomKind.
struct RoomSize {
  double width[2], depth[2];
};
constexpr RoomSize kRoomSizes[] = {{{2.4, 5}, {2.4, 5}},     {{3.5, 7}, {3.5, 7}},
                                   {{2.8, 5}, {3, 5}},       {{2.8, 6}, {3, 6}},
                                   {{1.8, 3.5}, {1.8, 3.5}}, {{1.2, 2.2}, {4, 10}}};

constexpr const char* kKindNames[] = {"kitchen", "living-room", "bedroom",
                                      "office",  "bathroom",    "corridor"};

enum class Role { kNone, kFloor, kTable, kChair, kWallMounted, kSmall, kDoor, kWindow, kCount };

std::string lower(std::string s) {
  for (char& c : s) c = char(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

bool has(const std::string& haystack, std::initializer_list<const char*> needles) {
  for (const char* n : needles)
    if (haystack.find(n) != std::string::npos) return true;
  return false;
}

// What a piece can be in a room, from its category, size and name.
Role role_of(const FurniturePiece& p) {
  const std::string name = lower(p.name);
  if (p.door_or_window || p.category == "Doors and windows") {
    if (has(name, {"garage", "elevator", "shutter", "screen"})) return Role::kNone;
    if (has(name, {"window"})) return Role::kWindow;
    if (has(name, {"door"})) return Role::kDoor;
    return Role::kNone;
  }
  if (has(p.category, {"Characters", "Vehicles", "Exterior", "Staircases", "Lights"}))
    return Role::kNone;
  // Cooktops, trays and sinks to build in are flat: they belong on counters, not the floor.
  const bool flat = p.height < 0.15 && std::max(p.width, p.depth) <= 1.0 && p.category == "Kitchen";
  if (flat || (std::max(p.width, p.depth) <= 0.5 && p.height <= 0.6 && p.elevation < 0.3))
    return has(name, {"plug", "switch", "socket"}) ? Role::kNone : Role::kSmall;
  if (p.elevation >= 0.3) return Role::kWallMounted;
  if (has(name, {"chair", "stool"}) && !has(name, {"armchair", "deck", "relax"}))
    return Role::kChair;
  if (has(name, {"table", "desk"}) && !has(name, {"bedside", "pool", "football"}))
    return Role::kTable;
  return Role::kFloor;
}

// Pieces that hold things on top at a height people use.
bool holds_things(const FurniturePiece& p, double top) {
  if (top < 0.35 || top > 1.3 || p.width * p.depth < 0.15) return false;
  return !has(lower(p.name), {"bed", "sofa", "couch", "armchair", "toilet", "bath", "shower",
                              "piano", "guitar", "plant", "lamp", "chair", "stool", "bench"});
}

struct Categories {
  std::vector<const char*> main, small;
};

Categories categories_of(RoomKind k) {
  switch (k) {
    case RoomKind::kKitchen:
      return {{"Kitchen"}, {"Kitchen", "Miscellaneous"}};
    case RoomKind::kLivingRoom:
      return {{"Living room"}, {"Living room", "Miscellaneous"}};
    case RoomKind::kBedroom:
      return {{"Bedroom"}, {"Bedroom", "Living room", "Miscellaneous"}};
    case RoomKind::kOffice:
      return {{"Office"}, {"Office", "Miscellaneous"}};
    case RoomKind::kBathroom:
      return {{"Bathroom"}, {"Bathroom"}};
    default:
      return {{"Living room", "Miscellaneous"}, {"Miscellaneous"}};
  }
}

struct Aabb {
  Vec3 lo, hi;
  bool overlaps(const Aabb& o, double margin) const {
    return lo.x < o.hi.x - margin && o.lo.x < hi.x - margin && lo.y < o.hi.y - margin &&
           o.lo.y < hi.y - margin && lo.z < o.hi.z - margin && o.lo.z < hi.z - margin;
  }
  bool within(const Aabb& o, double margin) const {
    return lo.x >= o.lo.x - margin && hi.x <= o.hi.x + margin && lo.y >= o.lo.y - margin &&
           hi.y <= o.hi.y + margin && lo.z >= o.lo.z - margin && hi.z <= o.hi.z + margin;
  }
};

Aabb spanning(const Vec3& a, const Vec3& b) {
  return {{std::min(a.x, b.x), std::min(a.y, b.y), std::min(a.z, b.z)},
          {std::max(a.x, b.x), std::max(a.y, b.y), std::max(a.z, b.z)}};
}

// A wall of the room seen from inside: it starts at `origin`, runs along `along` for
// `length` metres, and `inward` points into the room.
struct Wall {
  Vec3 origin, along, inward;
  double length;
  double yaw() const { return std::atan2(inward.x, inward.z); }  // a piece's front faces inward
};

// The scene's materials of shelving units (FurnishOptions::shelving) and of picking bins
// (FurnishOptions::bins); -1 where the room has none.
struct UnitMaterials {
  int shelf = -1, cardboard = -1, metal = -1;
};

class Planner {
 public:
  Planner(Scene& scene, const FurnitureCatalog& catalog, Rng& rng, RoomKind kind,
          const FurnishOptions& options, const UnitMaterials& unit_materials)
      : scene_(scene),
        catalog_(catalog),
        rng_(rng),
        kind_(kind),
        options_(options),
        unit_materials_(unit_materials) {
    const Categories c = categories_of(kind);
    const auto& pieces = catalog.pieces();
    for (size_t i = 0; i < pieces.size(); ++i) {
      const Role role = role_of(pieces[i]);
      const bool main = in(pieces[i].category, c.main), small = in(pieces[i].category, c.small);
      if (role == Role::kDoor || role == Role::kWindow || (role == Role::kSmall ? small : main))
        pools_[int(role)].push_back(i);
      // Chairs come from every room: a kitchen table takes dining chairs.
      if (role == Role::kChair && !main) pools_[int(Role::kChair)].push_back(i);
    }
    const Box& r = scene.room[0];
    walls_ = {Wall{{r.lo.x, 0, r.lo.z}, {1, 0, 0}, {0, 0, 1}, r.hi.x - r.lo.x},
              Wall{{r.hi.x, 0, r.hi.z}, {-1, 0, 0}, {0, 0, -1}, r.hi.x - r.lo.x},
              Wall{{r.lo.x, 0, r.hi.z}, {0, 0, -1}, {1, 0, 0}, r.hi.z - r.lo.z},
              Wall{{r.hi.x, 0, r.lo.z}, {0, 0, 1}, {-1, 0, 0}, r.hi.z - r.lo.z}};
  }

  void furnish() {
    const bool corridor = kind_ == RoomKind::kCorridor;
    const int doors = corridor ? 2 + pick(rng_, 2) : 1 + (chance(rng_, 0.25) ? 1 : 0);
    for (int i = 0; i < doors; ++i) openings_in_walls(Role::kDoor);
    const int windows = kind_ == RoomKind::kBathroom || corridor ? pick(rng_, 2) : pick(rng_, 3);
    for (int i = 0; i < windows; ++i) openings_in_walls(Role::kWindow);
    if (kind_ == RoomKind::kKitchen || chance(rng_, 0.3)) {
      const int mounted = kind_ == RoomKind::kKitchen ? 2 + pick(rng_, 5) : 1 + pick(rng_, 2);
      for (int i = 0; i < mounted; ++i) against_wall(Role::kWallMounted, pick_wall(), -1);
    }
    if (options_.shelving) {
      const int units = 1 + pick(rng_, 2);
      // A small room may refuse a unit on one wall and take it on another.
      for (int i = 0, tries = 0; i < units && tries < 4 * units; ++tries)
        if (shelving_unit(pick_wall())) ++i;
    }
    std::vector<int> order{0, 1, 2, 3};
    std::shuffle(order.begin(), order.end(), rng_);
    for (int w : order) line_wall(walls_[size_t(w)]);
    if (!corridor) centre_pieces();
    put_things_on_tops();
  }

 private:
  static bool in(const std::string& category, const std::vector<const char*>& list) {
    for (const char* c : list)
      if (category == c) return true;
    return false;
  }

  const Wall& pick_wall() { return walls_[size_t(pick(rng_, 4))]; }

  int pick_piece(Role role) {
    const auto& pool = pools_[int(role)];
    return pool.empty() ? -1 : int(pool[size_t(pick(rng_, int(pool.size())))]);
  }

  // World box of piece `i` standing at `position` turned by `yaw`.
  Aabb box_of(size_t i, const Vec3& position, double yaw) const {
    const FurniturePiece& p = catalog_.pieces()[i];
    const double c = std::abs(std::cos(yaw)), s = std::abs(std::sin(yaw));
    const double hx = 0.5 * (c * p.width + s * p.depth), hz = 0.5 * (s * p.width + c * p.depth);
    return {{position.x - hx, position.y, position.z - hz},
            {position.x + hx, position.y + p.height, position.z + hz}};
  }

  bool inside_room(const Aabb& b, double margin) const {
    const Box& r = scene_.room[0];
    return b.lo.x >= r.lo.x - margin && b.hi.x <= r.hi.x + margin && b.lo.z >= r.lo.z - margin &&
           b.hi.z <= r.hi.z + margin && b.hi.y <= r.hi.y;
  }

  // Places piece `i` if it fits: inside the room, clear of everything placed (but `host`, the
  // piece it stands on, and `unit`, the shelving unit it stands in). Returns the instance's
  // index or -1.
  int place(size_t i, const Vec3& position, double yaw, double wall_margin, int host = -1,
            int unit = -1) {
    const Aabb box = box_of(i, position, yaw);
    if (!inside_room(box, wall_margin) || !clear_of_pieces(box, 0.005, host, unit)) return -1;
    std::shared_ptr<const Mesh> mesh;
    try {
      mesh = catalog_.mesh(i);
    } catch (const std::exception&) {
      return -1;  // a model that cannot be read: the room does without it
    }
    scene_.meshes.push_back({mesh, position, yaw, 1.0, int(i), host});
    placed_.push_back(box);
    return int(scene_.meshes.size()) - 1;
  }

  // Whether `box` is clear, by more than `margin`, of every piece placed but `host` and of every
  // shelving unit but `unit`.
  bool clear_of_pieces(const Aabb& box, double margin, int host = -1, int unit = -1) const {
    for (size_t k = 0; k < placed_.size(); ++k)
      if (int(k) != host && box.overlaps(placed_[k], margin)) return false;
    for (size_t k = 0; k < units_.size(); ++k)
      if (int(k) != unit && box.overlaps(units_[k], margin)) return false;
    return true;
  }

  // A piece with its back against `wall`, centred `at` metres along it (< 0: anywhere).
  int against_wall(Role role, const Wall& wall, double at) {
    const int i = pick_piece(role);
    if (i < 0) return -1;
    const FurniturePiece& p = catalog_.pieces()[size_t(i)];
    if (p.width + 0.1 > wall.length) return -1;
    if (at < 0) at = uniform(rng_, 0.05 + p.width / 2, wall.length - 0.05 - p.width / 2);
    const Vec3 position = wall.origin + wall.along * at + wall.inward * (p.depth / 2 + 0.01) +
                          Vec3{0, p.elevation, 0};
    return place(size_t(i), position, wall.yaw(), 0.0);
  }

  // A door or window set into a wall (half its depth in the wall); a window opens the wall
  // to the sky and lets daylight in.
  void openings_in_walls(Role role) {
    const int i = pick_piece(role);
    if (i < 0) return;
    const FurniturePiece& p = catalog_.pieces()[size_t(i)];
    const Wall& wall = pick_wall();
    if (p.width + 0.3 > wall.length || p.elevation + p.height > scene_.room[0].hi.y) return;
    const double at = uniform(rng_, 0.15 + p.width / 2, wall.length - 0.15 - p.width / 2);
    const Vec3 centre = wall.origin + wall.along * at + Vec3{0, p.elevation, 0};
    if (place(size_t(i), centre, wall.yaw(), p.depth) < 0 || role != Role::kWindow) return;
    const Vec3 a =
        centre - wall.along * (0.4 * p.width) + Vec3{0, 0.1 * p.height, 0} - wall.inward * 0.05;
    const Vec3 b =
        centre + wall.along * (0.4 * p.width) + Vec3{0, 0.9 * p.height, 0} + wall.inward * 0.05;
    scene_.openings.push_back({{std::min(a.x, b.x), std::min(a.y, b.y), std::min(a.z, b.z)},
                               {std::max(a.x, b.x), std::max(a.y, b.y), std::max(a.z, b.z)}});
    const double sun = uniform(rng_, 6, 25);
    const double up = uniform(rng_, 0.8, 1.6);  // one draw per statement: a fixed order
    const double outside = uniform(rng_, 1.0, 2.5);
    scene_.lights.push_back(
        {centre - wall.inward * outside + Vec3{0, p.height * up, 0}, Vec3{1.0, 0.97, 0.92} * sun});
  }

  // Pieces side by side along a wall, as kitchens and living rooms are lined; a wall is
  // mostly full, with gaps where doors and mounted pieces are.
  void line_wall(const Wall& wall) {
    const bool kitchen = kind_ == RoomKind::kKitchen;
    double cursor = uniform(rng_, 0.02, kitchen ? 0.2 : 0.6);
    for (int tries = 0; tries < 40 && cursor < wall.length - 0.25; ++tries) {
      const int i = fitting_piece(chance(rng_, 0.15) ? Role::kTable : Role::kFloor,
                                  wall.length - 0.02 - cursor);
      if (i < 0) break;
      const FurniturePiece& p = catalog_.pieces()[size_t(i)];
      const Vec3 position =
          wall.origin + wall.along * (cursor + p.width / 2) + wall.inward * (p.depth / 2 + 0.01);
      if (place(size_t(i), position, wall.yaw(), 0.0) >= 0) {
        cursor += p.width + (kitchen && chance(rng_, 0.7) ? 0.0 : uniform(rng_, 0.02, 0.5));
      } else {
        cursor += uniform(rng_, 0.1, 0.3);  // a door or a mounted piece: move past it
      }
    }
  }

  // A piece of `role` at most `width` wide, or -1 when a few draws find none.
  int fitting_piece(Role role, double width) {
    for (int draw = 0; draw < 8; ++draw) {
      const int i = pick_piece(role);
      if (i >= 0 && catalog_.pieces()[size_t(i)].width <= width) return i;
    }
    return -1;
  }

  // What a cluttered top holds: things a hand picks up (cups, bottles, books, boxes), about
  // 30 cm across at most, so that many fit; the last draw is taken whatever its size.
  int hand_sized_piece() {
    int i = -1;
    for (int draw = 0; draw < 6; ++draw) {
      i = pick_piece(Role::kSmall);
      if (i < 0) return i;
      const FurniturePiece& p = catalog_.pieces()[size_t(i)];
      if (std::max(p.width, p.depth) <= 0.3) return i;
    }
    return i;
  }

  // A shelving unit of open compartments (1-4 across, 2-5 high) with its back against `wall`,
  // built of boards, a few things in each compartment; or a unit of picking bins
  // (FurnishOptions::bins).
  bool shelving_unit(const Wall& wall) {
    // Drawn only when asked for, so that units without bins stay as they were.
    const bool bins = options_.bins > 0 && chance(rng_, options_.bins);
    const int columns = 1 + pick(rng_, 4), rows = 2 + pick(rng_, 4);
    const double cell_w = uniform(rng_, 0.25, 0.5), cell_h = uniform(rng_, 0.22, 0.45);
    const double depth = uniform(rng_, 0.28, 0.45);
    double board = uniform(rng_, 0.012, 0.03);
    const double plinth = uniform(rng_, 0.0, 0.35);
    if (bins) board = uniform(rng_, 0.004, 0.015);             // sheet metal and cardboard
    const double lip = bins ? uniform(rng_, 0.008, 0.03) : 0;  // a bin floor's front edge
    const double width = columns * (cell_w + board) + board;
    const double height = plinth + rows * (cell_h + board) + board;
    if (width + 0.1 > wall.length || height > scene_.room[0].hi.y - 0.05) return false;
    const double at = uniform(rng_, 0.05 + width / 2, wall.length - 0.05 - width / 2);
    // The unit's frame: x along the wall from its centre, y up, z out of the wall.
    const Vec3 origin = wall.origin + wall.along * at + wall.inward * 0.01;
    auto world = [&](double x, double y, double z) {
      return origin + wall.along * x + Vec3{0, y, 0} + wall.inward * z;
    };
    // People and robots reach into shelves: the floor before the unit stays clear.
    const Aabb extent = spanning(world(-width / 2, 0, 0), world(width / 2, height, depth + 0.5));
    if (!inside_room(extent, 0.0)) return false;
    for (const Aabb& other : placed_)
      if (extent.overlaps(other, 0.005)) return false;
    for (const Aabb& other : units_)
      if (extent.overlaps(other, 0.005)) return false;
    units_.push_back(extent);
    const int unit = int(units_.size()) - 1;
    const int walls = bins ? unit_materials_.cardboard : unit_materials_.shelf;
    const int floors = bins ? unit_materials_.metal : unit_materials_.shelf;
    auto panel = [&](double x0, double x1, double y0, double y1, double z0, double z1,
                     int material) {
      scene_.shapes.push_back({ShapeKind::kBox,
                               world((x0 + x1) / 2, (y0 + y1) / 2, (z0 + z1) / 2),
                               {(x1 - x0) / 2, (y1 - y0) / 2, (z1 - z0) / 2},
                               wall.yaw(),
                               material});
    };
    panel(-width / 2, width / 2, 0, height, 0, board, walls);  // the back
    for (int c = 0; c <= columns; ++c) {
      const double x = -width / 2 + c * (cell_w + board);
      panel(x, x + board, 0, height, board, depth, walls);
    }
    for (int r = 0; r <= rows; ++r) {
      const double y = plinth + r * (cell_h + board);
      panel(-width / 2, width / 2, y, y + board, board, depth, floors);
    }
    if (plinth > 0.02) panel(-width / 2, width / 2, 0, plinth, depth - board, depth, floors);
    for (int r = 0; r < rows; ++r)
      for (int c = 0; c < columns; ++c) {
        const double x = -width / 2 + board + c * (cell_w + board);
        const double y = plinth + board + r * (cell_h + board);
        const Aabb inside = spanning(world(x, y, board), world(x + cell_w, y + cell_h, depth));
        scene_.compartments.push_back({{inside.lo, inside.hi}, wall.inward});
        if (!bins) {
          fill_compartment(inside, y, wall.yaw(), unit);
          continue;
        }
        // A bin's floor is bent up at the front, so that nothing slides out.
        panel(x, x + cell_w, y, y + lip, depth - board, depth, floors);
        fill_bin(spanning(world(x, y, board), world(x + cell_w, y + cell_h, depth - board)), wall,
                 unit);
      }
    // Stores and stockrooms light their shelves: sometimes a lamp before the unit.
    if (chance(rng_, 0.5)) {
      const double power = uniform(rng_, 0.5, 2.0);
      const double ahead = uniform(rng_, 0.8, 1.6);
      const double up = std::min(height + 0.3, scene_.room[0].hi.y - 0.05);
      scene_.lights.push_back({world(0, up, ahead), Vec3{1, 0.98, 0.95} * power});
    }
    return true;
  }

  // One to five hand-sized things standing on the floor of a compartment (`floor` its
  // height), inside it and apart, turned to face its opening or sideways; many draws do not
  // fit, so there are more draws than things.
  void fill_compartment(const Aabb& inside, double floor, double facing_yaw, int unit) {
    const int items = 1 + pick(rng_, 5);
    for (int k = 0, placed = 0; k < 6 * items && placed < items; ++k) {
      const int i = hand_sized_piece();
      if (i < 0) return;
      const Vec3 position{uniform(rng_, inside.lo.x, inside.hi.x), floor,
                          uniform(rng_, inside.lo.z, inside.hi.z)};
      const int quarter_turns = pick(rng_, 4);
      const double yaw = facing_yaw + quarter_turns * M_PI / 2 + uniform(rng_, -0.25, 0.25);
      if (!box_of(size_t(i), position, yaw).within(inside, 0.002)) continue;
      if (place(size_t(i), position, yaw, 0.0, -1, unit) >= 0) ++placed;
    }
  }

  // Four to eleven things packed into one picking bin (`inside`: its room to the lip), each
  // inside it and clear of the others: books standing spine out, leaning on a wall of the bin
  // or lying, printed packs and cans, hand-sized catalogue things. Many draws do not fit, so
  // there are more draws than things.
  void fill_bin(const Aabb& inside, const Wall& wall, int unit) {
    std::vector<Aabb> taken;
    const int items = 4 + pick(rng_, 8);
    for (int k = 0, placed = 0; k < 10 * items && placed < items; ++k) {
      const int what = pick(rng_, 10);
      const bool fits = what < 4   ? put_book(inside, wall, taken)
                        : what < 7 ? put_pack(inside, wall, ShapeKind::kBox, taken)
                        : what < 8 ? put_pack(inside, wall, ShapeKind::kCylinder, taken)
                                   : put_thing(inside, wall, unit, taken);
      placed += fits;
    }
  }

  // A random point of the floor of `inside`.
  Vec3 on_floor(const Aabb& inside) {
    const double x = uniform(rng_, inside.lo.x, inside.hi.x);
    const double z = uniform(rng_, inside.lo.z, inside.hi.z);
    return {x, inside.lo.y, z};
  }

  // Adds `shape` (its own material drawn) if its bounds are inside the bin and clear of what
  // is there.
  bool add_if_clear(Shape shape, int material_kind, const Aabb& inside, std::vector<Aabb>& taken) {
    const Aabb box = bounds(shape);
    if (!box.within(inside, 0.0005)) return false;
    for (const Aabb& other : taken)
      if (box.overlaps(other, -0.002)) return false;
    add_shape(shape, material_kind);
    taken.push_back(box);
    return true;
  }

  // Adds `shape` to the scene with a material of its own, drawn of `material_kind`.
  void add_shape(Shape shape, int material_kind) {
    shape.material = int(scene_.materials.size());
    scene_.materials.push_back(random_material(rng_, material_kind));
    scene_.shapes.push_back(shape);
  }

  static Aabb bounds(const Shape& s) {
    const Box b = world_bounds(s);
    return {b.lo, b.hi};
  }

  // A book (its cover in its x-y plane): standing with its spine to the bin's opening, leaning
  // back on the bin's back or sideways on a divider, or lying on its cover.
  bool put_book(const Aabb& inside, const Wall& wall, std::vector<Aabb>& taken) {
    const double room = inside.hi.y - inside.lo.y;
    const double width = uniform(rng_, 0.1, 0.22), tall = uniform(rng_, 0.12, std::min(0.3, room));
    const double thick = uniform(rng_, 0.008, 0.05);
    Shape book{ShapeKind::kBox, {}, {width / 2, tall / 2, thick / 2}, wall.yaw(), -1};
    const int pose = pick(rng_, 4);
    const double turn = uniform(rng_, -0.2, 0.2);
    if (pose == 0) {  // standing, spine out
      book.yaw += M_PI / 2 + turn;
    } else if (pose == 1) {  // leaning back, cover to the opening
      book.yaw += turn;
      book.lean = -uniform(rng_, 0.1, 0.5);
    } else if (pose == 2) {  // leaning sideways on a divider
      book.yaw += M_PI / 2 + turn;
      const double side = chance(rng_, 0.5) ? 1 : -1;  // one draw per statement: a fixed order
      book.lean = side * uniform(rng_, 0.15, 0.6);
    } else {  // lying on its cover
      book.yaw += uniform(rng_, -M_PI, M_PI);
      book.lean = M_PI / 2;
    }
    const Vec3 spot = on_floor(inside);
    book.center = spot;
    const Aabb around = bounds(book);
    // Standing on the floor; a leaning book touches what it leans on with its top.
    Vec3 at{spot.x, spot.y + (spot.y - around.lo.y), spot.z};
    if (pose == 1 || pose == 2) {
      const Vec3 top = box_to_world(book, {0, tall / 2, 0}) - book.center;
      if (std::abs(top.x) > std::abs(top.z))
        at.x =
            top.x > 0 ? inside.hi.x - (around.hi.x - spot.x) : inside.lo.x + (spot.x - around.lo.x);
      else
        at.z =
            top.z > 0 ? inside.hi.z - (around.hi.z - spot.z) : inside.lo.z + (spot.z - around.lo.z);
    }
    book.center = at;
    return add_if_clear(book, 6, inside, taken);
  }

  // A printed box standing or lying, or a can, of a random size, turned by about `yaw`; its
  // centre is still to be set.
  Shape random_pack(ShapeKind kind, double yaw) {
    Shape pack{kind, {}, {}, yaw + uniform(rng_, -0.4, 0.4), -1};
    if (kind == ShapeKind::kCylinder) {
      const double radius = uniform(rng_, 0.02, 0.05);
      pack.half = {radius, uniform(rng_, 0.03, 0.11), 0};
    } else {
      const double x = uniform(rng_, 0.02, 0.1), y = uniform(rng_, 0.015, 0.11);
      pack.half = {x, y, uniform(rng_, 0.02, 0.1)};
    }
    return pack;
  }

  // A printed box standing or lying, or a can.
  bool put_pack(const Aabb& inside, const Wall& wall, ShapeKind kind, std::vector<Aabb>& taken) {
    Shape pack = random_pack(kind, wall.yaw());
    const Vec3 spot = on_floor(inside);
    pack.center = spot + Vec3{0, pack.half.y, 0};
    return add_if_clear(pack, kind == ShapeKind::kCylinder && chance(rng_, 0.3) ? 5 : 6, inside,
                        taken);
  }

  // A hand-sized catalogue thing standing in the bin.
  bool put_thing(const Aabb& inside, const Wall& wall, int unit, std::vector<Aabb>& taken) {
    const int i = hand_sized_piece();
    if (i < 0) return false;
    const Vec3 spot = on_floor(inside);
    const int quarter_turns = pick(rng_, 4);
    const double yaw = wall.yaw() + quarter_turns * M_PI / 2 + uniform(rng_, -0.25, 0.25);
    const Aabb box = box_of(size_t(i), spot, yaw);
    if (!box.within(inside, 0.0005)) return false;
    for (const Aabb& other : taken)
      if (box.overlaps(other, -0.002)) return false;
    if (place(size_t(i), spot, yaw, 0.0, -1, unit) < 0) return false;
    taken.push_back(box);
    return true;
  }

  // A table with chairs round it, and a free-standing piece or two.
  void centre_pieces() {
    const Box& r = scene_.room[0];
    const int tables = kind_ == RoomKind::kBathroom  ? 0
                       : kind_ == RoomKind::kBedroom ? pick(rng_, 2)
                                                     : 1 + pick(rng_, 2);
    for (int t = 0; t < tables; ++t) {
      const int i = pick_piece(Role::kTable);
      if (i < 0) break;
      const FurniturePiece& p = catalog_.pieces()[size_t(i)];
      const int quarter_turns = pick(rng_, 4);
      const double yaw =
          quarter_turns * M_PI / 2 + (chance(rng_, 0.2) ? uniform(rng_, -0.4, 0.4) : 0);
      const Vec3 position{uniform(rng_, r.lo.x + 0.6, r.hi.x - 0.6), 0,
                          uniform(rng_, r.lo.z + 0.6, r.hi.z - 0.6)};
      if (place(size_t(i), position, yaw, 0.0) < 0) continue;
      const int chairs = p.height < 0.9 ? pick(rng_, 5) : 0;
      for (int c = 0; c < chairs; ++c) chair_at(position, yaw, p, c);
    }
    const int loose = 1 + pick(rng_, 3);
    for (int k = 0; k < loose; ++k) {
      const int i = pick_piece(Role::kFloor);
      if (i < 0) break;
      const double yaw = uniform(rng_, -M_PI, M_PI);
      const Vec3 position{uniform(rng_, r.lo.x + 0.4, r.hi.x - 0.4), 0,
                          uniform(rng_, r.lo.z + 0.4, r.hi.z - 0.4)};
      place(size_t(i), position, yaw, 0.0);
    }
  }

  // Chair `side` (0-3: front, back, left, right of the table) facing the table.
  void chair_at(const Vec3& table, double yaw, const FurniturePiece& t, int side) {
    const int i = pick_piece(Role::kChair);
    if (i < 0) return;
    const FurniturePiece& c = catalog_.pieces()[size_t(i)];
    const Vec3 local_dir = side == 0   ? Vec3{0, 0, 1}
                           : side == 1 ? Vec3{0, 0, -1}
                           : side == 2 ? Vec3{-1, 0, 0}
                                       : Vec3{1, 0, 0};
    const double reach = (side < 2 ? t.depth : t.width) / 2 + c.depth / 2 - 0.12;
    const double cy = std::cos(yaw), sy = std::sin(yaw);
    const Vec3 dir{cy * local_dir.x + sy * local_dir.z, 0, -sy * local_dir.x + cy * local_dir.z};
    place(size_t(i), table + dir * reach, std::atan2(-dir.x, -dir.z), 0.0);
  }

  void put_things_on_tops() {
    const size_t hosts = scene_.meshes.size();
    for (size_t h = 0; h < hosts; ++h) {
      const MeshInstance host = scene_.meshes[h];
      const FurniturePiece& p = catalog_.pieces()[size_t(host.piece)];
      const double top = p.drop_on_top >= 0 ? p.drop_on_top : p.height;
      const bool standing_on_something = host.position.y > p.elevation + 1e-9;
      if (p.elevation > 0 || standing_on_something || !holds_things(p, top)) continue;
      const int items = options_.cluttered ? 3 + pick(rng_, 8) : pick(rng_, 5);
      const double cy = std::cos(host.yaw), sy = std::sin(host.yaw);
      // A crowded top refuses many draws (they would overlap what stands there): try more.
      const int draws = options_.cluttered ? 4 * items : items;
      for (int k = 0, placed = 0; k < draws && placed < items; ++k) {
        const int i = options_.cluttered ? hand_sized_piece() : pick_piece(Role::kSmall);
        if (i < 0) return;
        const FurniturePiece& s = catalog_.pieces()[size_t(i)];
        const double room_x = (p.width - s.width) / 2 - 0.03,
                     room_z = (p.depth - s.depth) / 2 - 0.03;
        if (room_x < 0 || room_z < 0) continue;
        const double lx = uniform(rng_, -room_x, room_x), lz = uniform(rng_, -room_z, room_z);
        const Vec3 position = host.position + Vec3{cy * lx + sy * lz, top, -sy * lx + cy * lz};
        const int quarter_turns = pick(rng_, 4);
        const double yaw = host.yaw + quarter_turns * M_PI / 2 + uniform(rng_, -0.3, 0.3);
        if (place(size_t(i), position, yaw, 0.0, int(h)) >= 0) ++placed;
      }
      if (options_.cluttered && options_.groceries > 0 && chance(rng_, options_.groceries))
        put_groceries_on(h, top);
    }
  }

  // Three to ten printed packs, cans, bottles and fruit on the top of instance `h`, `top`
  // metres above its base, among the catalogue's things there (FurnishOptions::groceries).
  void put_groceries_on(size_t h, double top) {
    const MeshInstance host = scene_.meshes[h];
    const FurniturePiece& p = catalog_.pieces()[size_t(host.piece)];
    const Top surface{host.position + Vec3{0, top, 0}, host.yaw, p.width / 2 - 0.02,
                      p.depth / 2 - 0.02};
    std::vector<Aabb> taken;
    // Indexed anew after each thing stands: the surface checks see what stands there.
    auto tracer = std::make_unique<SceneTracer>(scene_);
    const int items = 3 + pick(rng_, 8);
    for (int k = 0, placed = 0; k < 10 * items && placed < items; ++k) {
      const double lx = uniform(rng_, -surface.half_x, surface.half_x);
      const double lz = uniform(rng_, -surface.half_z, surface.half_z);
      const Vec3 spot = surface.to_world(lx, lz);
      const int what = pick(rng_, 10);
      std::vector<Shape> parts;
      int material_kind = 6;  // printed
      if (what < 4) {
        parts.push_back(random_pack(ShapeKind::kBox, host.yaw + uniform(rng_, -M_PI, M_PI)));
      } else if (what < 7) {
        parts.push_back(random_pack(ShapeKind::kCylinder, 0));
        if (chance(rng_, 0.3)) material_kind = 5;  // a bare tin
      } else if (what < 9) {                       // a bottle and its cap
        const double radius = uniform(rng_, 0.025, 0.045), half = uniform(rng_, 0.07, 0.15);
        const double cap = uniform(rng_, 0.008, 0.02);
        parts.push_back({ShapeKind::kCylinder, {}, {radius, half, 0}, 0, -1});
        parts.push_back({ShapeKind::kCylinder, {0, 2 * half, 0}, {radius * 0.45, cap, 0}, 0, -1});
        material_kind = 3;  // plastic
      } else {              // a piece of fruit
        const double radius = uniform(rng_, 0.03, 0.05);
        parts.push_back({ShapeKind::kSphere, {}, {radius, 0, 0}, 0, -1});
        material_kind = 3;
      }
      if (!add_on_top(parts, spot, material_kind, surface, int(h), *tracer, taken)) continue;
      ++placed;
      tracer = std::make_unique<SceneTracer>(scene_);
    }
  }

  // A rectangle `half_x` by `half_z` about `centre`, turned by `yaw` as its piece is.
  struct Top {
    Vec3 centre;
    double yaw, half_x, half_z;
    Vec3 to_world(double lx, double lz) const {
      const double c = std::cos(yaw), s = std::sin(yaw);
      return centre + Vec3{c * lx + s * lz, 0, -s * lx + c * lz};
    }
    bool holds(double wx, double wz) const {
      const double dx = wx - centre.x, dz = wz - centre.z;
      const double c = std::cos(yaw), s = std::sin(yaw);
      return std::abs(c * dx - s * dz) <= half_x && std::abs(s * dx + c * dz) <= half_z;
    }
  };

  // The height of the surface under (x, z) near `y` (a top): NaN where there is none within
  // 2 cm, over a sink's basin or a hole, say.
  static double surface_near(const SceneTracer& tracer, double x, double y, double z) {
    const Hit below = tracer.trace({x, y + 0.02, z}, {0, -1, 0});
    if (below.t < 0 || below.t > 0.04) return std::nan("");
    return y + 0.02 - below.t;
  }

  // Stands one thing of `parts` (each part's centre given as where its base is, from the
  // thing's base) at `spot`, on the surface found there, if its bounds are within `surface`
  // and clear of everything placed (but `host`) and of `taken`; each part gets a material of
  // `material_kind`.
  bool add_on_top(std::vector<Shape> parts, const Vec3& spot, int material_kind, const Top& surface,
                  int host, const SceneTracer& tracer, std::vector<Aabb>& taken) {
    Box all{{1e9, 1e9, 1e9}, {-1e9, -1e9, -1e9}};
    for (Shape& part : parts) {
      const double rise = part.kind == ShapeKind::kSphere ? part.half.x : part.half.y;
      part.center = spot + part.center + Vec3{0, rise, 0};
      const Box b = world_bounds(part);
      all = enclosing(enclosing(all, b.lo), b.hi);
    }
    Aabb box{all.lo, all.hi};
    for (const double x : {box.lo.x, box.hi.x})
      for (const double z : {box.lo.z, box.hi.z})
        if (!surface.holds(x, z)) return false;
    // The piece's own surface must carry it: level within 5 mm under its corners and centre.
    const double base = surface_near(tracer, spot.x, spot.y, spot.z);
    if (std::isnan(base)) return false;
    for (const double x : {box.lo.x, box.hi.x})
      for (const double z : {box.lo.z, box.hi.z})
        if (!(std::abs(surface_near(tracer, x, spot.y, z) - base) <= 0.005)) return false;
    const Vec3 rise{0, base - spot.y, 0};
    for (Shape& part : parts) part.center = part.center + rise;
    box = {box.lo + rise, box.hi + rise};
    if (!inside_room(box, 0) || !clear_of_pieces(box, 0.002, host)) return false;
    for (const Aabb& other : taken)
      if (box.overlaps(other, -0.002)) return false;
    for (const Shape& part : parts) add_shape(part, material_kind);
    taken.push_back(box);
    return true;
  }

  Scene& scene_;
  const FurnitureCatalog& catalog_;
  Rng& rng_;
  RoomKind kind_;
  FurnishOptions options_;
  UnitMaterials unit_materials_;
  std::vector<size_t> pools_[int(Role::kCount)];
  std::array<Wall, 4> walls_;
  std::vector<Aabb> placed_;  // one per scene_.meshes entry, in its order
  std::vector<Aabb> units_;   // shelving units (built of shapes) and the floor before them
};

// A photographic texture of `category` as a material, or a procedural one.
Material surface_material(Rng& r, const std::vector<SurfaceTexture>& textures, const char* category,
                          double photo_chance, int procedural_kind) {
  // Every draw is made whatever is chosen, so that a room without photographs (no textures
  // given) is the same room with procedural surfaces.
  const Material procedural = random_material(r, procedural_kind);
  const bool photo = chance(r, photo_chance);
  const double specular = uniform(r, 0.02, 0.15);
  std::vector<const SurfaceTexture*> pool;
  for (const SurfaceTexture& t : textures)
    if (t.category == category) pool.push_back(&t);
  const int choice = pick(r, std::max(1, int(pool.size())));
  if (pool.empty() || !photo) return procedural;
  const SurfaceTexture& t = *pool[size_t(choice)];
  Material m;
  m.pattern = Pattern::kImage;
  m.image = t.image;
  m.scale = t.width;
  m.scale_v = t.height;
  m.base = m.second = {0.5, 0.5, 0.5};
  m.specular = specular;
  return m;
}

}  // namespace

const char* room_kind_name(RoomKind kind) { return kKindNames[int(kind)]; }

std::optional<RoomKind> parse_room_kind(const std::string& name) {
  for (int k = 0; k < int(RoomKind::kCount); ++k)
    if (name == kKindNames[k]) return RoomKind(k);
  return std::nullopt;
}

std::string room_kind_names() {
  std::string out;
  for (const char* name : kKindNames) out += (out.empty() ? "" : ", ") + std::string(name);
  return out;
}

Scene generate_furnished_scene(uint64_t seed, RoomKind kind, const FurnitureCatalog& catalog,
                               const std::vector<SurfaceTexture>& textures,
                               const FurnishOptions& options) {
  Rng r(seed * 0xD1B54A32D192ED03ull + uint64_t(kind) * 0x94D049BB133111EBull + 7);
  Scene s;
  s.materials.push_back(surface_material(r, textures, "Floor", 0.8, 1));
  s.materials.push_back(random_material(r, 0));  // ceiling: paint
  s.materials.back().base = s.materials.back().base * 1.1;
  s.materials.push_back(surface_material(r, textures, "Wall", 0.3, 0));
  const double height = uniform(r, 2.4, 3.0);
  const RoomSize& size = kRoomSizes[int(kind)];
  const double w = uniform(r, size.width[0], size.width[1]);
  const double d = uniform(r, size.depth[0], size.depth[1]);
  s.room.push_back({{-w / 2, 0, -d / 2}, {w / 2, height, d / 2}});
  const double warmth = uniform(r, -0.15, 0.15);
  const int lights = 1 + pick(r, 3);
  for (int i = 0; i < lights; ++i)
    s.lights.push_back({{uniform(r, -w / 2 + 0.3, w / 2 - 0.3), height - uniform(r, 0.05, 0.4),
                         uniform(r, -d / 2 + 0.3, d / 2 - 0.3)},
                        Vec3{1 + warmth, 1, 1 - warmth} * uniform(r, 1.5, 6.0)});
  const double amb = uniform(r, 0.04, 0.15);
  s.ambient = {amb * (1 + warmth), amb, amb * (1 - warmth)};
  s.sky = Vec3{1, 1, 1} * uniform(r, 0.8, 2.5);
  std::vector<const SurfaceTexture*> skies;
  for (const SurfaceTexture& t : textures)
    if (t.category == "Sky") skies.push_back(&t);
  const int sky = pick(r, std::max(1, int(skies.size())));  // drawn with or without photos
  if (skies.empty()) {
    s.sky = s.sky * Vec3{0.7, 0.8, 0.95};
  } else {
    s.sky_image = skies[size_t(sky)]->image;
  }
  // Robots' cameras ride low, people hold theirs at chest or eye height.
  s.camera_low = 0.3;
  s.camera_high = 1.8;
  UnitMaterials units;
  if (options.shelving) {  // painted metal, or wood
    units.shelf = int(s.materials.size());
    s.materials.push_back(random_material(r, chance(r, 0.5) ? 2 : 0));
  }
  if (options.shelving && options.bins > 0) {
    units.cardboard = int(s.materials.size());
    s.materials.push_back(random_material(r, 4));
    units.metal = int(s.materials.size());
    s.materials.push_back(random_material(r, 5));
  }
  Planner(s, catalog, r, kind, options, units).furnish();
  return s;
}

}  // namespace camdepth::render
