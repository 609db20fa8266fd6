#pragma once
// Rooms furnished like real ones from Sweet Home 3D's catalogue: a kitchen, living room,
// bedroom, office, bathroom or corridor, its pieces against the walls and on the floor without
// intersecting, things on tables and counters, doors and windows in the walls with daylight
// behind them, photographic floors and walls.
#include <optional>
#include <string>

#include "data/render/catalog.h"

namespace camdepth::render {

enum class RoomKind { kKitchen, kLivingRoom, kBedroom, kOffice, kBathroom, kCorridor, kCount };

const char* room_kind_name(RoomKind kind);  // "kitchen", "living-room", ...
std::optional<RoomKind> parse_room_kind(const std::string& name);
std::string room_kind_names();  // "kitchen, living-room, ..." for messages

struct FurnishOptions {
  // The tables, counters and shelves carry up to 10 things each instead of 0-4, mostly
  // hand-sized (30 cm across at most), as the table tops that robots' cameras look at do.
  bool cluttered = false;
  // One or two shelving units of open compartments stand against the walls, a few things in
  // each compartment, as in stores, stockrooms and picking cells (Scene::compartments).
  bool shelving = false;
  // The fraction of those units that are picking bins, as in stockrooms and warehouses'
  // picking cells: cardboard back and dividers, sheet-metal floors with a lip at the front, each
  // bin crowded with books standing, leaning and lying, packs, cans and hand-sized things.
  double bins = 0;
  // With `cluttered`: the fraction of the tops that also carry printed packs, cans, bottles and
  // fruit, as the tables of grasping benches and of kitchens do.
  double groceries = 0;
};

// Deterministic for (seed, kind, options) and the catalogue. `textures` may be empty: the
// surfaces are procedural then. Pieces whose model cannot be read are skipped.
Scene generate_furnished_scene(uint64_t seed, RoomKind kind, const FurnitureCatalog& catalog,
                               const std::vector<SurfaceTexture>& textures,
                               const FurnishOptions& options = {});

}  // namespace camdepth::render
