#pragma once
// Rendered RGB-D samples: the same scene through any camera. Deterministic for a seed.
#include <cstdint>
#include <map>
#include <optional>
#include <random>
#include <string>
#include <vector>

#include "data/render/furnish.h"
#include "data/render/raytrace.h"
#include "data/sample.h"

namespace camdepth::data {

// A distribution of cameras: sensor sizes, focal lengths (or horizontal fields of view) and
// principal-point offsets.
struct CameraDistribution {
  std::vector<cv::Size> sizes{{256, 192}};
  double f_min = 0, f_max = 0;           // pixels; used when > 0
  double hfov_min = 40, hfov_max = 100;  // degrees; used when f_min == 0
  double principal_jitter = 0;           // principal point offset, fraction of the size
};

struct Camera {
  cv::Size size;
  Intrinsics k;
};

Camera sample_camera(const CameraDistribution& d, std::mt19937_64& rng);
Camera sample_camera(const CameraDistribution& d, cv::Size size, std::mt19937_64& rng);

struct SynthOptions {
  render::RenderOptions render;
  bool sensor_effects = true;
  double close_views = 0;  // fraction of viewpoints at arm's length from furniture
  // Fraction of viewpoints looking down at the things on a table, counter or shelf from
  // 0.35-1.2 m; above 0, furnished rooms' tops are cluttered (render::generate_furnished_scene).
  double tabletop_views = 0;
  // Fraction of viewpoints looking into a shelf's compartment from 0.3-0.8 m; above 0,
  // furnished rooms get shelving units (render::FurnishOptions::shelving).
  double shelf_views = 0;
  double bins = 0;  // the fraction of shelving units that are picking bins (FurnishOptions::bins)
  // The fraction of cluttered tops that also carry packs, cans, bottles and fruit
  // (FurnishOptions::groceries; needs table-top views).
  double groceries = 0;
  double furnished = 0;  // fraction of scenes furnished from Sweet Home 3D's catalogue
  std::optional<render::RoomKind> room;  // furnished rooms of this kind; else any kind
  bool photos = true;  // furnished rooms' photographic textures (floors, walls, the models')
};

// The render options of a spec (spp=1..8, close=0..1, tabletop=0..1, shelf=0..1, bins=0..1,
// groceries=0..1, furnished=0..1, room=KIND, photos=0|1), with the defaults elsewhere. Furnished
// rooms need Debian's sweethome3d-furniture: without it they are refused here, not when the first
// scene is drawn.
SynthOptions synth_options(const std::map<std::string, std::string>& options,
                           const std::string& spec);

// Checks that what `o` asks for can be rendered on this machine (the furniture catalogue for
// furnished rooms); `where` names the option in the error.
void check_synth_options(const SynthOptions& o, const std::string& where);

// The scene of `scene_seed`: furnished (a fraction o.furnished of seeds, fixed by the seed)
// or procedural.
render::Scene synth_scene(uint64_t scene_seed, const SynthOptions& o);

// The views `o` asks for.
render::ViewMix view_mix(const SynthOptions& o);

struct SynthView {
  Sample sample;
  cv::Mat normals;  // camera frame
};

// View `view` of scene `scene_seed` through `camera`; the pose and the sensor come from
// (scene_seed, view), so the same scene and view through two cameras share the viewpoint.
SynthView render_sample(uint64_t scene_seed, int view, const Camera& camera, const SynthOptions& o);

// The panorama path: a panorama of the scene at the view's viewpoint, sampled to `camera`.
SynthView render_panorama_sample(uint64_t scene_seed, int view, const Camera& camera,
                                 int panorama_width, const SynthOptions& o);

// Parses "256x192,192x256".
std::vector<cv::Size> parse_sizes(const std::string& s);

// On-the-fly renderer as a data set: sample i is scene i / views, view i % views, through a
// camera drawn from `cameras` with seed (seed, i).
std::unique_ptr<Dataset> open_synth(uint64_t seed, size_t scenes, int views,
                                    const CameraDistribution& cameras, const SynthOptions& o);

}  // namespace camdepth::data
