// Readers for the data set formats users have, and the spec parser that picks one.
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>

#include "data/generic.h"
#include "data/io.h"
#include "data/render/raytrace.h"
#include "data/synth.h"
#include "engine/error.h"

namespace camdepth::data {
namespace fs = std::filesystem;

namespace {

struct Pair {
  std::string name;
  fs::path rgb, depth;
  Intrinsics k;
  std::string camera;
};

// A data set of (rgb, depth) file pairs with a fixed depth scale and invalid value.
class PairDataset : public Dataset {
 public:
  PairDataset(std::string what, std::vector<Pair> pairs, double scale, double invalid = -1)
      : what_(std::move(what)), pairs_(std::move(pairs)), scale_(scale), invalid_(invalid) {
    if (pairs_.empty()) fail(ErrorKind::kIo, what_ + ": no image/depth pairs found");
  }
  size_t size() const override { return pairs_.size(); }
  std::string description() const override { return what_; }
  Sample get(size_t i) const override {
    const Pair& p = pairs_.at(i);
    Sample s;
    s.name = p.name;
    s.rgb = read_rgb8(p.rgb.string());
    s.depth = read_depth(p.depth.string(), scale_, invalid_);
    check_same_size(s, p.depth.string());
    s.k = p.k;
    s.camera = p.camera.empty() ? camera_label(s) : p.camera;
    return s;
  }

 private:
  std::string what_;
  std::vector<Pair> pairs_;
  double scale_, invalid_;
};

void need_dir(const std::string& dir) {
  if (!fs::is_directory(dir)) fail(ErrorKind::kIo, dir + ": no such folder");
}

// KITTI: annotated depth (16-bit PNG, metres * 256, 0 invalid) found anywhere under the root as
// <drive>/proj_depth/groundtruth/image_0X/<frame>.png; the RGB frame at
// <date>/<drive>/image_0X/data/<frame>.png and intrinsics from P_rect_0X of
// <date>/calib_cam_to_cam.txt, both searched under the root.
Intrinsics kitti_intrinsics(const fs::path& calib, const std::string& cam) {
  std::ifstream in(calib);
  if (!in) fail(ErrorKind::kIo, calib.string() + ": cannot open the calibration");
  std::string line;
  const std::string key = "P_rect_" + cam + ":";
  while (std::getline(in, line)) {
    if (line.rfind(key, 0) != 0) continue;
    std::istringstream v(line.substr(key.size()));
    double p[12];
    for (double& x : p)
      if (!(v >> x)) fail(ErrorKind::kInvalidArgument, calib.string() + ": bad " + key);
    return {p[0], p[5], p[2], p[6]};
  }
  fail(ErrorKind::kInvalidArgument, calib.string() + ": no " + key);
}

std::unique_ptr<Dataset> open_kitti(const std::string& root) {
  need_dir(root);
  std::vector<Pair> pairs;
  std::map<std::string, Intrinsics> calib_cache;
  for (auto it = fs::recursive_directory_iterator(root); it != fs::recursive_directory_iterator();
       ++it) {
    const fs::path& p = it->path();
    if (!it->is_regular_file() || p.extension() != ".png") continue;
    const fs::path cam_dir = p.parent_path();
    if (cam_dir.parent_path().filename() != "groundtruth" ||
        cam_dir.parent_path().parent_path().filename() != "proj_depth")
      continue;
    const std::string image = cam_dir.filename().string();  // image_02
    const std::string cam = image.substr(image.size() - 2);
    const std::string drive = cam_dir.parent_path().parent_path().parent_path().filename().string();
    const std::string date = drive.substr(0, 10);
    fs::path rgb;
    for (const fs::path& base : {fs::path(root), fs::path(root) / "raw"}) {
      const fs::path c = base / date / drive / image / "data" / p.filename();
      if (fs::exists(c)) rgb = c;
    }
    if (rgb.empty()) continue;  // depth without its raw frame: skip (KITTI ships them apart)
    const fs::path calib =
        rgb.parent_path().parent_path().parent_path().parent_path() / "calib_cam_to_cam.txt";
    const std::string key = calib.string() + cam;
    if (!calib_cache.count(key)) calib_cache[key] = kitti_intrinsics(calib, cam);
    pairs.push_back({drive + "_" + cam + "_" + p.stem().string(), rgb, p, calib_cache[key],
                     "kitti " + date + " cam" + cam});
  }
  std::sort(pairs.begin(), pairs.end(),
            [](const Pair& a, const Pair& b) { return a.name < b.name; });
  return std::make_unique<PairDataset>("kitti:" + root, std::move(pairs), 1.0 / 256);
}

// NYU Depth v2 in its common extracted layout: folders holding rgb_N.(jpg|png) with
// sync_depth_N.png or depth_N.png (16-bit millimetres). Intrinsics of the Kinect colour camera
// as published with the NYU toolbox.
std::unique_ptr<Dataset> open_nyu(const std::string& root) {
  need_dir(root);
  const Intrinsics k{518.8579, 519.4696, 325.5824, 253.7362};
  std::vector<Pair> pairs;
  for (auto it = fs::recursive_directory_iterator(root); it != fs::recursive_directory_iterator();
       ++it) {
    const fs::path& p = it->path();
    const std::string f = p.filename().string();
    if (!it->is_regular_file() || f.rfind("rgb_", 0) != 0) continue;
    const std::string id = p.stem().string().substr(4);
    for (const char* prefix : {"sync_depth_", "depth_"}) {
      const fs::path d = p.parent_path() / (prefix + id + ".png");
      if (fs::exists(d)) {
        const std::string scene = fs::relative(p.parent_path(), root).string();
        pairs.push_back({(scene == "." ? "" : scene + "/") + id, p, d, k, "nyu kinect"});
        break;
      }
    }
  }
  std::sort(pairs.begin(), pairs.end(),
            [](const Pair& a, const Pair& b) { return a.name < b.name; });
  return std::make_unique<PairDataset>("nyu:" + root, std::move(pairs), 1.0 / 1000);
}

// TUM RGB-D: a sequence folder with associations.txt ("t rgb/x.png t depth/y.png") or with
// rgb.txt and depth.txt, associated by nearest timestamp (at most 20 ms apart). Depth is
// 16-bit PNG / 5000. Intrinsics of the Freiburg 1/2/3 sensors from the sequence name, else
// the ROS default.
std::vector<std::pair<double, std::string>> tum_list(const fs::path& file) {
  std::vector<std::pair<double, std::string>> out;
  std::istringstream in(read_text(file.string()));
  std::string line;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    std::istringstream l(line);
    double t;
    std::string f;
    if (l >> t >> f) out.emplace_back(t, f);
  }
  return out;
}

std::unique_ptr<Dataset> open_tum(const std::string& root) {
  need_dir(root);
  Intrinsics k{525.0, 525.0, 319.5, 239.5};
  std::string camera = "tum default";
  if (root.find("freiburg1") != std::string::npos)
    k = {517.3, 516.5, 318.6, 255.3}, camera = "tum fr1";
  if (root.find("freiburg2") != std::string::npos)
    k = {520.9, 521.0, 325.1, 249.7}, camera = "tum fr2";
  if (root.find("freiburg3") != std::string::npos)
    k = {535.4, 539.2, 320.1, 247.6}, camera = "tum fr3";
  std::vector<Pair> pairs;
  const fs::path dir(root);
  if (fs::exists(dir / "associations.txt")) {
    std::istringstream in(read_text((dir / "associations.txt").string()));
    std::string line;
    while (std::getline(in, line)) {
      if (line.empty() || line[0] == '#') continue;
      std::istringstream l(line);
      double t1, t2;
      std::string a, b;
      if (!(l >> t1 >> a >> t2 >> b)) continue;
      // Either order: the depth file lives under depth/.
      if (a.find("depth") != std::string::npos) std::swap(a, b);
      pairs.push_back({fs::path(a).stem().string(), dir / a, dir / b, k, camera});
    }
  } else {
    if (!fs::exists(dir / "rgb.txt") || !fs::exists(dir / "depth.txt"))
      fail(ErrorKind::kIo, root + ": needs associations.txt, or rgb.txt and depth.txt");
    const auto rgb = tum_list(dir / "rgb.txt"), depth = tum_list(dir / "depth.txt");
    for (const auto& [stamp, f] : rgb) {
      const double t = stamp;  // C++17 lambdas cannot capture a structured binding
      const auto best =
          std::min_element(depth.begin(), depth.end(), [&](const auto& x, const auto& y) {
            return std::abs(x.first - t) < std::abs(y.first - t);
          });
      if (best != depth.end() && std::abs(best->first - t) <= 0.02)
        pairs.push_back({fs::path(f).stem().string(), dir / f, dir / best->second, k, camera});
    }
  }
  return std::make_unique<PairDataset>("tum:" + root, std::move(pairs), 1.0 / 5000);
}

// 2D-3D-S equirectangular panoramas: <area>/pano/rgb/*_rgb.png with <area>/pano/depth/*_depth.png
// (16-bit, ray distance / 512, 65535 invalid), each sampled to `views` perspective views.
class PanoramaDataset : public Dataset {
 public:
  PanoramaDataset(const std::string& root, int views, CameraDistribution cams, uint64_t seed)
      : root_(root), views_(views), cams_(std::move(cams)), seed_(seed) {
    need_dir(root);
    for (auto it = fs::recursive_directory_iterator(root); it != fs::recursive_directory_iterator();
         ++it) {
      const fs::path& p = it->path();
      const std::string f = p.filename().string();
      if (!it->is_regular_file() || p.parent_path().filename() != "rgb" || f.size() < 8 ||
          f.compare(f.size() - 8, 8, "_rgb.png") != 0)
        continue;
      const fs::path d =
          p.parent_path().parent_path() / "depth" / (f.substr(0, f.size() - 8) + "_depth.png");
      if (fs::exists(d)) panoramas_.push_back({p, d});
    }
    std::sort(panoramas_.begin(), panoramas_.end());
    if (panoramas_.empty())
      fail(ErrorKind::kIo, root + ": no pano/rgb/*_rgb.png with pano/depth/*_depth.png");
  }
  size_t size() const override { return panoramas_.size() * size_t(views_); }
  std::string description() const override { return "2d3ds:" + root_; }
  Sample get(size_t i) const override {
    const auto& [rgb_path, depth_path] = panoramas_.at(i / views_);
    render::Panorama pano;
    pano.radiance = read_rgb8(rgb_path.string());
    pano.distance = read_depth(depth_path.string(), 1.0 / 512, 65535);
    if (pano.radiance.size() != pano.distance.size())
      fail(ErrorKind::kInvalidArgument, depth_path.string() + ": size differs from the panorama");
    std::seed_seq seq{uint32_t(seed_), uint32_t(i), 5u};
    std::mt19937_64 rng(seq);
    const Camera c = sample_camera(cams_, rng);
    std::uniform_real_distribution<double> yaw(-M_PI, M_PI), pitch(-0.3, 0.3);
    const double view_pitch = pitch(rng), view_yaw = yaw(rng);  // a fixed order of draws
    const render::PerspectiveSample v =
        render::sample_perspective(pano, c.size.width, c.size.height, c.k, view_yaw, view_pitch, 0);
    Sample s;
    s.rgb = v.rgb;
    s.depth = v.depth;
    s.k = c.k;
    s.name = rgb_path.stem().string() + "_v" + std::to_string(i % views_);
    s.camera = camera_label(s) + " 2d3ds";
    return s;
  }

 private:
  std::string root_;
  int views_;
  CameraDistribution cams_;
  uint64_t seed_;
  std::vector<std::pair<fs::path, fs::path>> panoramas_;
};

}  // namespace

std::map<std::string, std::string> parse_query(const std::string& q, const std::string& spec) {
  std::map<std::string, std::string> out;
  std::stringstream in(q);
  std::string kv;
  while (std::getline(in, kv, '&')) {
    const size_t eq = kv.find('=');
    if (eq == std::string::npos)
      fail(ErrorKind::kInvalidArgument, spec + ": option '" + kv + "' needs key=value");
    out[kv.substr(0, eq)] = kv.substr(eq + 1);
  }
  return out;
}

namespace {

double number(const std::map<std::string, std::string>& q, const std::string& key, double fallback,
              const std::string& spec) {
  const auto it = q.find(key);
  if (it == q.end()) return fallback;
  try {
    size_t used = 0;
    const double v = std::stod(it->second, &used);
    if (used != it->second.size() || !std::isfinite(v)) throw std::invalid_argument("");
    return v;
  } catch (const std::exception&) {
    fail(ErrorKind::kInvalidArgument, spec + ": " + key + "=" + it->second + " is not a number");
  }
}

}  // namespace

std::pair<std::string, std::string> split_named_spec(const std::string& named) {
  const size_t eq = named.find('=');
  if (eq == std::string::npos || named.substr(0, eq).find('?') != std::string::npos)
    return {"", named};
  return {named.substr(0, eq), named.substr(eq + 1)};
}

SynthOptions synth_options(const std::map<std::string, std::string>& q, const std::string& spec) {
  SynthOptions o;
  const double spp = number(q, "spp", o.render.samples_per_axis, spec);
  if (spp != std::floor(spp) || spp < 1 || spp > 8)
    fail(ErrorKind::kInvalidArgument, spec + ": spp is a whole number 1..8");
  o.render.samples_per_axis = int(spp);
  o.close_views = number(q, "close", 0, spec);
  if (!(o.close_views >= 0 && o.close_views <= 1))
    fail(ErrorKind::kInvalidArgument, spec + ": close is a fraction 0..1");
  o.tabletop_views = number(q, "tabletop", 0, spec);
  if (!(o.tabletop_views >= 0 && o.tabletop_views <= 1))
    fail(ErrorKind::kInvalidArgument, spec + ": tabletop is a fraction 0..1");
  o.shelf_views = number(q, "shelf", 0, spec);
  if (!(o.shelf_views >= 0 && o.shelf_views <= 1))
    fail(ErrorKind::kInvalidArgument, spec + ": shelf is a fraction 0..1");
  o.bins = number(q, "bins", 0, spec);
  if (!(o.bins >= 0 && o.bins <= 1))
    fail(ErrorKind::kInvalidArgument, spec + ": bins is a fraction 0..1");
  o.groceries = number(q, "groceries", 0, spec);
  if (!(o.groceries >= 0 && o.groceries <= 1))
    fail(ErrorKind::kInvalidArgument, spec + ": groceries is a fraction 0..1");
  if (const auto room = q.find("room"); room != q.end()) {
    o.room = render::parse_room_kind(room->second);
    if (!o.room)
      fail(ErrorKind::kInvalidArgument,
           spec + ": room=" + room->second + " is not one of " + render::room_kind_names());
    o.furnished = 1;
  }
  o.furnished = number(q, "furnished", o.furnished, spec);
  if (const auto photos = q.find("photos"); photos != q.end()) {
    if (photos->second != "0" && photos->second != "1")
      fail(ErrorKind::kInvalidArgument, spec + ": photos is 0 or 1");
    o.photos = photos->second == "1";
  }
  if (!(o.furnished >= 0 && o.furnished <= 1))
    fail(ErrorKind::kInvalidArgument, spec + ": furnished is a fraction 0..1");
  check_synth_options(o, spec);
  return o;
}

// Camera distribution from spec options: sizes=WxH,..  f=A,B (pixels) or hfov=A,B (degrees),
// pp=jitter fraction.
CameraDistribution camera_options(const std::map<std::string, std::string>& q,
                                  const std::string& spec) {
  CameraDistribution c;
  if (q.count("sizes")) c.sizes = parse_sizes(q.at("sizes"));
  auto range = [&](const std::string& key, double& lo, double& hi) {
    if (!q.count(key)) return;
    const std::string v = q.at(key);
    const size_t comma = v.find(',');
    lo = number({{key, v.substr(0, comma)}}, key, 0, spec);
    hi = number({{key, comma == std::string::npos ? v : v.substr(comma + 1)}}, key, 0, spec);
    if (!(lo > 0) || hi < lo)
      fail(ErrorKind::kInvalidArgument, spec + ": bad range " + key + "=" + v);
  };
  range("f", c.f_min, c.f_max);
  range("hfov", c.hfov_min, c.hfov_max);
  if (c.hfov_max >= 179)
    fail(ErrorKind::kInvalidArgument, spec + ": hfov must be below 179 degrees");
  c.principal_jitter = number(q, "pp", 0, spec);
  return c;
}

std::unique_ptr<Dataset> open_dataset(const std::string& spec) {
  const size_t colon = spec.find(':');
  if (colon == std::string::npos)
    fail(ErrorKind::kInvalidArgument,
         "data set '" + spec + "' must be KIND:PATH (generic, kitti, nyu, tum, 2d3ds, synth)");
  const std::string kind = spec.substr(0, colon);
  std::string path = spec.substr(colon + 1), query;
  if (const size_t qm = path.find('?'); qm != std::string::npos) {
    query = path.substr(qm + 1);
    path = path.substr(0, qm);
  }
  const auto q = parse_query(query, spec);
  if (kind == "generic") {
    for (const auto& [key, value] : q)
      if (key != "prefix")
        fail(ErrorKind::kInvalidArgument, spec + ": generic takes only prefix=, not " + key);
    return open_generic(path, q.count("prefix") ? q.at("prefix") : "");
  }
  if (kind == "kitti") return open_kitti(path);
  if (kind == "nyu") return open_nyu(path);
  if (kind == "tum") return open_tum(path);
  if (kind == "2d3ds")
    return std::make_unique<PanoramaDataset>(path, int(number(q, "views", 4, spec)),
                                             camera_options(q, spec),
                                             uint64_t(number(q, "seed", 1, spec)));
  if (kind == "synth") {
    const SynthOptions o = synth_options(q, spec);
    return open_synth(uint64_t(number(q, "seed", 1, spec)), size_t(number(q, "scenes", 100, spec)),
                      int(number(q, "views", 4, spec)), camera_options(q, spec), o);
  }
  fail(ErrorKind::kInvalidArgument,
       "unknown data set kind '" + kind + "' (generic, kitti, nyu, tum, 2d3ds, synth)");
}

}  // namespace camdepth::data
