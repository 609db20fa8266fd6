// An example user of the client library, built against the installed package:
//   find_package(camdepth REQUIRED)  +  target_link_libraries(app PRIVATE camdepth::client)
// usage: camdepth-client-example IMAGE F CX CY [URL]
// Prints the median depth of the image as the service sees it.
#include <camdepth/client.h>

#include <algorithm>
#include <cstdlib>
#include <iostream>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <vector>

int main(int argc, char** argv) {
  if (argc < 5) {
    std::cerr << "usage: " << argv[0] << " IMAGE F CX CY [URL]\n";
    return 2;
  }
  cv::Mat bgr = cv::imread(argv[1], cv::IMREAD_COLOR);
  if (bgr.empty()) {
    std::cerr << argv[1] << ": cannot read the image\n";
    return 2;
  }
  cv::Mat rgb;
  cv::cvtColor(bgr, rgb, cv::COLOR_BGR2RGB);
  camdepth::ClientOptions options;
  if (argc > 5) options.url = argv[5];
  std::unique_ptr<camdepth::Client> client;
  camdepth::Status s = camdepth::Client::Create(options, &client);
  camdepth::PredictResult result;
  camdepth::PredictOptions request;
  request.outputs = {"depth"};
  const double f = std::atof(argv[2]);
  if (s.ok())
    s = client->predict(rgb, {f, f, std::atof(argv[3]), std::atof(argv[4])}, request, &result);
  if (!s.ok()) {
    std::cerr << s.message() << "\n";
    return 1;
  }
  const cv::Mat& depth = result.outputs.at("depth").values;
  std::vector<float> v(depth.begin<float>(), depth.end<float>());
  std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
  std::cout << "median depth " << v[v.size() / 2] << " m (" << result.model_id << " on "
            << result.device << ", " << result.inference_seconds * 1000 << " ms)\n";
  return 0;
}
