// camdepth synth: renders RGB-D views of procedural or furnished rooms into the generic layout.
#include "data/synth.h"

#include <chrono>
#include <iostream>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "data/generic.h"
#include "eval/plot.h"
#include "tools/camdepth/commands.h"

namespace camdepth::cli {
namespace {

int synth(const Args& a) {
  const std::string out = a.need("out");
  data::WriteOptions write;
  write.depth_exr = a.flag("depth-exr");
  write.depth_png = !a.flag("no-depth-png");
  if (!write.depth_exr && !write.depth_png) throw UsageError("--no-depth-png needs --depth-exr");
  const int scenes = static_cast<int>(a.has("scenes") ? a.number("scenes") : 10);
  const int views = static_cast<int>(a.has("views") ? a.number("views") : 4);
  const double seed = a.has("seed") ? a.number("seed") : 1;
  if (scenes <= 0 || views <= 0 || seed < 0) throw UsageError("--scenes, --views > 0, --seed >= 0");
  data::CameraDistribution cams;
  if (a.has("sizes")) cams.sizes = data::parse_sizes(a.get("sizes"));
  auto range = [&](const std::string& key, double& lo, double& hi) {
    if (!a.has(key)) return;
    const std::string v = a.get(key);
    const size_t c = v.find(',');
    try {
      lo = std::stod(v.substr(0, c));
      hi = c == std::string::npos ? lo : std::stod(v.substr(c + 1));
    } catch (const std::exception&) {
      throw UsageError("--" + key + " takes MIN,MAX: " + v);
    }
    if (!(lo > 0) || hi < lo) throw UsageError("--" + key + " takes 0 < MIN <= MAX: " + v);
  };
  range("f", cams.f_min, cams.f_max);
  range("hfov", cams.hfov_min, cams.hfov_max);
  if (cams.hfov_max >= 179) throw UsageError("--hfov must stay below 179 degrees");
  if (a.has("pp")) cams.principal_jitter = a.number("pp");
  data::SynthOptions o;
  if (a.has("spp")) o.render.samples_per_axis = static_cast<int>(a.number("spp"));
  if (a.has("threads")) o.render.threads = static_cast<int>(a.number("threads"));
  if (a.has("close")) o.close_views = a.number("close");
  if (!(o.close_views >= 0 && o.close_views <= 1)) throw UsageError("--close is a fraction 0..1");
  if (a.has("tabletop")) o.tabletop_views = a.number("tabletop");
  if (!(o.tabletop_views >= 0 && o.tabletop_views <= 1))
    throw UsageError("--tabletop is a fraction 0..1");
  if (a.has("shelf")) o.shelf_views = a.number("shelf");
  if (!(o.shelf_views >= 0 && o.shelf_views <= 1)) throw UsageError("--shelf is a fraction 0..1");
  if (a.has("bins")) o.bins = a.number("bins");
  if (!(o.bins >= 0 && o.bins <= 1)) throw UsageError("--bins is a fraction 0..1");
  if (a.has("groceries")) o.groceries = a.number("groceries");
  if (!(o.groceries >= 0 && o.groceries <= 1)) throw UsageError("--groceries is a fraction 0..1");
  if (a.has("room")) {
    o.room = render::parse_room_kind(a.get("room"));
    if (!o.room) throw UsageError("--room is one of " + render::room_kind_names());
    o.furnished = 1;
  }
  if (a.has("furnished")) o.furnished = a.number("furnished");
  o.photos = !a.flag("no-photos");
  if (!(o.furnished >= 0 && o.furnished <= 1)) throw UsageError("--furnished is a fraction 0..1");
  data::check_synth_options(o, "camdepth synth");
  const int panorama = a.has("panorama") ? static_cast<int>(a.number("panorama")) : 0;
  if (o.render.samples_per_axis < 1 || o.render.samples_per_axis > 8)
    throw UsageError("--spp is 1..8");
  if (panorama != 0 && panorama < 64) throw UsageError("--panorama width must be >= 64");

  // --sheet: the first views, RGB beside their depth, for a look at what was rendered.
  constexpr int kSheetViews = 8;
  std::vector<cv::Mat> sheet;
  std::vector<std::string> captions;
  const auto start = std::chrono::steady_clock::now();
  int count = 0;
  for (int s = 0; s < scenes; ++s)
    for (int v = 0; v < views; ++v) {
      std::seed_seq seq{uint32_t(seed), uint32_t(s), uint32_t(v), 3u};
      std::mt19937_64 rng(seq);
      const data::Camera cam = data::sample_camera(cams, rng);
      const uint64_t scene_seed = uint64_t(seed) * 1000003 + uint64_t(s);
      const data::SynthView view =
          panorama > 0 ? data::render_panorama_sample(scene_seed, v, cam, panorama, o)
                       : data::render_sample(scene_seed, v, cam, o);
      data::write_generic(out, view.sample, view.normals, write);
      if (a.has("sheet") && count < kSheetViews) {
        cv::Mat bgr;
        cv::cvtColor(view.sample.rgb, bgr, cv::COLOR_RGB2BGR);
        sheet.push_back(bgr);
        sheet.push_back(eval::colour_depth(view.sample.depth, 0.3, 10));
        captions.push_back(view.sample.name + ", f " + std::to_string(std::lround(cam.k.fx)) +
                           " px");
        captions.push_back("depth 0.3 (red) - 10 m (blue)");
      }
      ++count;
    }
  const double secs =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  if (a.has("sheet") &&
      !cv::imwrite(a.get("sheet"), eval::draw_sheet(sheet, captions, 4, {256, 192})))
    throw std::runtime_error("cannot write " + a.get("sheet"));
  std::cout << "rendered " << count << " views into " << out << " in " << secs << " s ("
            << count / secs << " images/s)\n";
  return 0;
}

}  // namespace

Command synth_command() {
  return {"synth",
          "render RGB-D views of procedural or furnished rooms into the generic: layout",
          "A seed renders the same images on every machine and with either compiler.",
          {},
          {{"out", "DIR", "where the views go, in the generic: layout", true},
           {"scenes", "N", "rooms to render (10)"},
           {"views", "N", "views of each room (4)"},
           {"seed", "S", "seed of the rooms and cameras, >= 0 (1)"},
           {"sizes", "WxH,...", "image sizes to draw from"},
           {"f", "MIN,MAX", "focal lengths in pixels to draw from"},
           {"hfov", "MIN,MAX", "horizontal fields of view in degrees to draw from, below 179"},
           {"pp", "JITTER", "principal point jitter, a fraction of the image size"},
           {"spp", "N", "anti-aliasing: N x N rays per pixel, 1..8 (2)"},
           {"threads", "N", "render threads (0: every core)"},
           {"panorama", "WIDTH", "equirectangular panoramas this wide (>= 64) instead of views"},
           {"close", "FRACTION", "the fraction of views that are close views of furniture, 0..1"},
           {"tabletop", "FRACTION",
            "the fraction of views looking down at the things on cluttered tables, counters "
            "and shelves (furnished rooms), 0..1"},
           {"shelf", "FRACTION",
            "the fraction of views into the compartments of shelving units (furnished rooms), "
            "0..1"},
           {"bins", "FRACTION",
            "the fraction of shelving units that are picking bins: cardboard, sheet-metal floors, "
            "crowded with books, packs and cans (with --shelf), 0..1"},
           {"groceries", "FRACTION",
            "the fraction of cluttered tops that also carry printed packs, cans, bottles and "
            "fruit (with --tabletop), 0..1"},
           {"furnished", "FRACTION",
            "the fraction of rooms furnished from Sweet Home 3D's catalogue, 0..1"},
           {"room", "KIND",
            "furnish every room as one kind: kitchen, living-room, bedroom, office, bathroom or "
            "corridor"},
           {"no-photos", "", "procedural materials instead of photographs in furnished rooms"},
           {"depth-exr", "", "also write depth as float EXR, in metres"},
           {"no-depth-png", "", "no 16-bit depth PNG (needs --depth-exr)"},
           {"sheet", "FILE.png", "a contact sheet of the first views beside their depth"}},
          synth};
}

}  // namespace camdepth::cli
