#include "data/generic.h"

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "data/io.h"
#include "engine/error.h"

namespace camdepth::data {
namespace fs = std::filesystem;

namespace {

struct Entry {
  std::string name;
  fs::path rgb, depth, intrinsics;
};

class GenericDataset : public Dataset {
 public:
  GenericDataset(const std::string& dir, const std::string& prefix) : dir_(dir) {
    const fs::path rgb_dir = dir_ / "rgb";
    if (!fs::is_directory(rgb_dir)) fail(ErrorKind::kIo, dir + ": no rgb/ folder");
    const fs::path shared = dir_ / "intrinsics.json";
    for (const auto& e : fs::directory_iterator(rgb_dir)) {
      if (!e.is_regular_file()) continue;
      Entry en;
      en.name = e.path().stem().string();
      if (en.name.rfind(prefix, 0) != 0) continue;
      en.rgb = e.path();
      for (const char* ext : {".png", ".exr", ".tiff", ".tif"}) {
        const fs::path p = dir_ / "depth" / (en.name + ext);
        if (fs::exists(p)) {
          en.depth = p;
          break;
        }
      }
      if (en.depth.empty()) fail(ErrorKind::kIo, dir + ": no depth/" + en.name + ".(png|exr)");
      en.intrinsics = dir_ / "intrinsics" / (en.name + ".json");
      if (!fs::exists(en.intrinsics)) en.intrinsics = shared;
      if (!fs::exists(en.intrinsics))
        fail(ErrorKind::kIo,
             dir + ": no intrinsics for " + en.name + " (intrinsics/NAME.json or intrinsics.json)");
      entries_.push_back(en);
    }
    std::sort(entries_.begin(), entries_.end(),
              [](const Entry& a, const Entry& b) { return a.name < b.name; });
    if (entries_.empty())
      fail(ErrorKind::kIo, dir + ": rgb/ holds no images" +
                               (prefix.empty() ? "" : " whose names start with '" + prefix + "'"));
  }
  size_t size() const override { return entries_.size(); }
  std::string description() const override { return "generic:" + dir_.string(); }

  Sample get(size_t i) const override {
    const Entry& en = entries_.at(i);
    const nlohmann::json j = read_json(en.intrinsics.string());
    Sample s;
    s.name = en.name;
    s.rgb = read_rgb8(en.rgb.string());
    try {
      s.k = {j.at("fx").get<double>(), j.at("fy").get<double>(), j.at("cx").get<double>(),
             j.at("cy").get<double>()};
    } catch (const nlohmann::json::exception& e) {
      fail(ErrorKind::kInvalidArgument,
           en.intrinsics.string() + ": needs fx, fy, cx, cy: " + e.what());
    }
    const double scale = j.value("depth_scale", 0.001);
    s.depth = read_depth(en.depth.string(), en.depth.extension() == ".exr" ? 1.0 : scale);
    check_same_size(s, en.depth.string());
    s.camera = j.value("camera", camera_label(s));
    return s;
  }

 private:
  fs::path dir_;
  std::vector<Entry> entries_;
};

}  // namespace

std::unique_ptr<Dataset> open_generic(const std::string& dir, const std::string& name_prefix) {
  return std::make_unique<GenericDataset>(dir, name_prefix);
}

void write_generic(const std::string& dir, const Sample& s, const cv::Mat& normals,
                   const WriteOptions& options) {
  const fs::path d(dir);
  for (const char* sub : {"rgb", "depth", "intrinsics", "normals", "mask"})
    fs::create_directories(d / sub);
  cv::Mat bgr;
  cv::cvtColor(s.rgb, bgr, cv::COLOR_RGB2BGR);
  write_image((d / "rgb" / (s.name + ".png")).string(), bgr);
  if (options.depth_png) {
    cv::Mat mm;
    s.depth.convertTo(mm, CV_16U, 1000.0);  // saturates past 65.535 m
    write_image((d / "depth" / (s.name + ".png")).string(), mm);
  }
  if (options.depth_exr) write_image((d / "depth" / (s.name + ".exr")).string(), s.depth);
  if (!normals.empty()) {
    cv::Mat n;
    cv::cvtColor(normals, n, cv::COLOR_RGB2BGR);
    write_image((d / "normals" / (s.name + ".exr")).string(), n);
  }
  write_image((d / "mask" / (s.name + ".png")).string(), valid_mask(s.depth));
  const nlohmann::json j = {{"fx", s.k.fx},         {"fy", s.k.fy},        {"cx", s.k.cx},
                            {"cy", s.k.cy},         {"width", s.rgb.cols}, {"height", s.rgb.rows},
                            {"depth_scale", 0.001}, {"camera", s.camera}};
  std::ofstream((d / "intrinsics" / (s.name + ".json")).string()) << j.dump(2) << "\n";
}

}  // namespace camdepth::data
