// The cost of the service around the engine, on one image: the engine alone in-process
// (decoded image in, maps out), the same plus decoding the file and encoding the maps, and
// POST /v1/predict through camdepth::Client against a running camdepthd (decode, queue,
// inference, encode, base64, HTTP, and the client's decoding). Medians of repeated runs,
// after a warm-up, one request at a time.
// usage: service_latency --server URL IMAGE F CX CY [--repeats N] [--format exr|png]
//                        [--png-level L]   (the daemon's png_level; match it)
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <functional>
#include <sstream>
#include <string>
#include <vector>

#include "client/client.h"
#include "engine/engine.h"
#include "engine/model.h"
#include "io/images.h"
#include "io/maps.h"
#include "server/heap.h"

namespace {

double median_ms(int repeats, const std::function<void()>& run) {
  run();  // warm-up: plans, kernels for this shape
  std::vector<double> ms;
  for (int i = 0; i < repeats; ++i) {
    const auto t = std::chrono::steady_clock::now();
    run();
    ms.push_back(
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t).count());
  }
  std::sort(ms.begin(), ms.end());
  return ms[ms.size() / 2];
}

std::string read_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

}  // namespace

int main(int argc, char** argv) {
  camdepth::server::keep_freed_blocks_in_heap();  // as camdepthd, whose work this measures
  setenv("OPENCV_IO_ENABLE_OPENEXR", "1", 0);
  std::string server, format = "exr";
  std::vector<std::string> pos;
  int repeats = 15, png_level = 0;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--server" && i + 1 < argc)
      server = argv[++i];
    else if (a == "--repeats" && i + 1 < argc)
      repeats = std::atoi(argv[++i]);
    else if (a == "--format" && i + 1 < argc)
      format = argv[++i];
    else if (a == "--png-level" && i + 1 < argc)  // as the daemon's png_level (default 0)
      png_level = std::atoi(argv[++i]);
    else
      pos.push_back(a);
  }
  if (server.empty() || pos.size() != 4 || repeats < 1) {
    std::fprintf(stderr,
                 "usage: service_latency --server URL IMAGE F CX CY [--repeats N] [--format "
                 "exr|png] [--png-level L]\n");
    return 2;
  }
  const std::string bytes = read_file(pos[0]);
  const double f = std::atof(pos[1].c_str());
  const camdepth::Intrinsics k{f, f, std::atof(pos[2].c_str()), std::atof(pos[3].c_str())};
  const cv::Mat rgb = camdepth::io::decode_rgb(bytes);
  const auto engine = camdepth::Engine::create(camdepth::shipped_model_path());
  const auto map_format =
      format == "png" ? camdepth::io::MapFormat::kPng : camdepth::io::MapFormat::kExr;

  const double engine_ms = median_ms(repeats, [&] { engine->predict(rgb, k); });
  const double engine_io_ms = median_ms(repeats, [&] {
    const cv::Mat image = camdepth::io::decode_rgb(bytes);
    const camdepth::Prediction p = engine->predict(image, k);
    for (const auto o : camdepth::io::default_outputs())
      camdepth::io::encode(p, image, o, map_format, png_level);
  });

  camdepth::ClientOptions co;
  co.url = server;
  std::unique_ptr<camdepth::Client> client;
  camdepth::Status s = camdepth::Client::Create(co, &client);
  camdepth::PredictOptions po;
  po.format = format;
  camdepth::PredictResult r;
  double server_inference_ms = 0;
  const double service_ms = median_ms(repeats, [&] {
    s = client->predict_file(bytes, {k.fx, k.fy, k.cx, k.cy}, po, &r);
    server_inference_ms = r.inference_seconds * 1000;
  });
  if (!s.ok()) {
    std::fprintf(stderr, "service_latency: %s\n", s.message().c_str());
    return 1;
  }
  std::printf("image %dx%d, %s outputs %s, %d repeats, medians\n", rgb.cols, rgb.rows,
              "inverse_depth,confidence,normals", format.c_str(), repeats);
  std::printf("| what | ms | vs engine |\n| --- | ---: | ---: |\n");
  std::printf("| engine in-process (decoded image -> maps) | %.1f | 1.00 |\n", engine_ms);
  std::printf("| engine + decode the file + encode the maps | %.1f | %.2f |\n", engine_io_ms,
              engine_io_ms / engine_ms);
  std::printf("| POST /v1/predict via camdepth::Client (round trip) | %.1f | %.2f |\n", service_ms,
              service_ms / engine_ms);
  std::printf("| of which the daemon's inference (last request) | %.1f | |\n", server_inference_ms);
  return 0;
}
