#include "data/synth.h"

#include <cmath>
#include <sstream>

#include "data/render/sensor.h"
#include "engine/error.h"

namespace camdepth::data {

Camera sample_camera(const CameraDistribution& d, cv::Size size, std::mt19937_64& rng) {
  auto u = [&](double lo, double hi) {
    return lo == hi ? lo : std::uniform_real_distribution<double>(lo, hi)(rng);
  };
  Camera c;
  c.size = size;
  double f;
  if (d.f_min > 0) {
    f = u(d.f_min, d.f_max);
  } else {
    const double hfov = u(d.hfov_min, d.hfov_max) * M_PI / 180;
    f = size.width / 2.0 / std::tan(hfov / 2);
  }
  c.k.fx = c.k.fy = f;
  c.k.cx = size.width / 2.0 + u(-1, 1) * d.principal_jitter * size.width;
  c.k.cy = size.height / 2.0 + u(-1, 1) * d.principal_jitter * size.height;
  return c;
}

Camera sample_camera(const CameraDistribution& d, std::mt19937_64& rng) {
  if (d.sizes.empty()) fail(ErrorKind::kInvalidArgument, "no camera sizes given");
  const cv::Size s = d.sizes[std::uniform_int_distribution<size_t>(0, d.sizes.size() - 1)(rng)];
  return sample_camera(d, s, rng);
}

namespace {

std::mt19937_64 view_rng(uint64_t scene_seed, int view) {
  std::seed_seq seq{uint32_t(scene_seed), uint32_t(scene_seed >> 32), uint32_t(view), 77u};
  return std::mt19937_64(seq);
}

std::string label(const Camera& c) {
  std::ostringstream o;
  o << c.size.width << "x" << c.size.height << " f=" << std::lround(c.k.mean_focal());
  return o.str();
}

}  // namespace

void check_synth_options(const SynthOptions& o, const std::string& where) {
  if (o.tabletop_views > 0 && !(o.furnished > 0))
    fail(ErrorKind::kInvalidArgument,
         where +
             ": table-top views look at the things on furnished rooms' tables; they need "
             "furnished rooms (furnished above 0)");
  if (o.shelf_views > 0 && !(o.furnished > 0))
    fail(ErrorKind::kInvalidArgument,
         where +
             ": shelf views look into the shelves of furnished rooms; they need furnished "
             "rooms (furnished above 0)");
  if (o.bins > 0 && !(o.shelf_views > 0))
    fail(ErrorKind::kInvalidArgument,
         where +
             ": bins are a kind of shelving unit, which furnished rooms get with shelf views "
             "(shelf above 0)");
  if (o.groceries > 0 && !(o.tabletop_views > 0))
    fail(ErrorKind::kInvalidArgument,
         where +
             ": groceries stand on the cluttered tops that furnished rooms get with table-top "
             "views (tabletop above 0)");
  if (o.furnished > 0 && !render::FurnitureCatalog::installed())
    fail(ErrorKind::kInvalidArgument,
         where +
             ": furnished rooms need Sweet Home 3D's furniture libraries (Debian's "
             "sweethome3d-furniture, or CAMDEPTH_FURNITURE_DIR); tools/install-deps.sh "
             "installs them");
}

render::Scene synth_scene(uint64_t scene_seed, const SynthOptions& o) {
  // A hash of the seed decides, so that a scene is furnished whichever view asks for it.
  uint64_t h = scene_seed + 0x9E3779B97F4A7C15ull;
  h = (h ^ (h >> 30)) * 0xBF58476D1CE4E5B9ull;
  h = (h ^ (h >> 27)) * 0x94D049BB133111EBull;
  h ^= h >> 31;
  const double draw = double(h >> 11) / double(1ull << 53);
  if (!(draw < o.furnished)) return render::generate_scene(scene_seed);
  const auto catalog = render::FurnitureCatalog::installed();
  if (!catalog) check_synth_options(o, "synth");
  const render::RoomKind kind =
      o.room ? *o.room : render::RoomKind(h % uint64_t(render::RoomKind::kCount));
  static const std::vector<render::SurfaceTexture> none;
  render::FurnishOptions furnish;
  furnish.cluttered = o.tabletop_views > 0;
  furnish.shelving = o.shelf_views > 0;
  furnish.bins = o.bins;
  furnish.groceries = o.groceries;
  render::Scene scene = render::generate_furnished_scene(
      scene_seed, kind, *catalog, o.photos ? render::installed_textures() : none, furnish);
  scene.mesh_images = o.photos;
  return scene;
}

render::ViewMix view_mix(const SynthOptions& o) {
  render::ViewMix mix;
  mix.close = o.close_views;
  mix.tabletop = o.tabletop_views;
  mix.shelf = o.shelf_views;
  return mix;
}

SynthView render_sample(uint64_t scene_seed, int view, const Camera& camera,
                        const SynthOptions& o) {
  const render::Scene scene = synth_scene(scene_seed, o);
  std::mt19937_64 rng = view_rng(scene_seed, view);
  render::CameraView cam;
  cam.width = camera.size.width;
  cam.height = camera.size.height;
  cam.k = camera.k;
  cam.pose = render::sample_pose(scene, rng, view_mix(o));
  const render::SensorEffects sensor =
      o.sensor_effects ? render::random_sensor(rng) : render::SensorEffects{};
  const render::Rendered r = render::render_view(scene, cam, o.render);
  SynthView v;
  v.sample.rgb = render::apply_sensor(r.radiance, sensor, rng);
  v.sample.depth = r.depth;
  v.sample.k = camera.k;
  v.sample.camera = label(camera);
  v.sample.name = "s" + std::to_string(scene_seed) + "_v" + std::to_string(view);
  v.normals = r.normals;
  return v;
}

SynthView render_panorama_sample(uint64_t scene_seed, int view, const Camera& camera,
                                 int panorama_width, const SynthOptions& o) {
  const render::Scene scene = synth_scene(scene_seed, o);
  std::mt19937_64 rng = view_rng(scene_seed, view);
  const render::Pose pose = render::sample_pose(scene, rng, view_mix(o));
  const render::SensorEffects sensor =
      o.sensor_effects ? render::random_sensor(rng) : render::SensorEffects{};
  const render::Panorama pano =
      render::render_panorama(scene, pose.position, panorama_width, o.render);
  const render::PerspectiveSample p = render::sample_perspective(
      pano, camera.size.width, camera.size.height, camera.k, pose.yaw, pose.pitch, pose.roll);
  SynthView v;
  v.sample.rgb = render::apply_sensor(p.rgb, sensor, rng);
  v.sample.depth = p.depth;
  v.sample.k = camera.k;
  v.sample.camera = label(camera) + " pano";
  v.sample.name = "p" + std::to_string(scene_seed) + "_v" + std::to_string(view);
  return v;
}

std::vector<cv::Size> parse_sizes(const std::string& s) {
  std::vector<cv::Size> out;
  std::stringstream in(s);
  std::string item;
  while (std::getline(in, item, ',')) {
    int w = 0, h = 0;
    char x = 0;
    if (std::sscanf(item.c_str(), "%d%c%d", &w, &x, &h) != 3 || x != 'x' || w < 8 || h < 8 ||
        w > 8192 || h > 8192)
      fail(ErrorKind::kInvalidArgument, "bad size '" + item + "' (WxH, 8..8192)");
    out.push_back({w, h});
  }
  if (out.empty()) fail(ErrorKind::kInvalidArgument, "no sizes in '" + s + "'");
  return out;
}

namespace {

class SynthDataset : public Dataset {
 public:
  SynthDataset(uint64_t seed, size_t scenes, int views, CameraDistribution cams, SynthOptions o)
      : seed_(seed), scenes_(scenes), views_(views), cams_(std::move(cams)), o_(o) {}
  size_t size() const override { return scenes_ * size_t(views_); }
  std::string description() const override { return "synth"; }
  Sample get(size_t i) const override {
    std::seed_seq seq{uint32_t(seed_), uint32_t(i), uint32_t(i >> 32), 13u};
    std::mt19937_64 rng(seq);
    const Camera c = sample_camera(cams_, rng);
    return render_sample(seed_ * 1000003 + i / views_, int(i % views_), c, o_).sample;
  }

 private:
  uint64_t seed_;
  size_t scenes_;
  int views_;
  CameraDistribution cams_;
  SynthOptions o_;
};

}  // namespace

std::unique_ptr<Dataset> open_synth(uint64_t seed, size_t scenes, int views,
                                    const CameraDistribution& cameras, const SynthOptions& o) {
  return std::make_unique<SynthDataset>(seed, scenes, views, cameras, o);
}

}  // namespace camdepth::data
