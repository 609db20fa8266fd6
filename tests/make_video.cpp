// make_video OUT.avi FRAMES WIDTH HEIGHT: a Motion-JPEG video of a moving pattern, written by
// OpenCV's own MJPEG encoder (no FFmpeg needed), for the streaming client's test.
#include <cstdio>
#include <cstdlib>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

int main(int argc, char** argv) {
  if (argc != 5) {
    std::fprintf(stderr, "usage: make_video OUT.avi FRAMES WIDTH HEIGHT\n");
    return 2;
  }
  const int frames = std::atoi(argv[2]), width = std::atoi(argv[3]), height = std::atoi(argv[4]);
  cv::VideoWriter video(argv[1], cv::CAP_OPENCV_MJPEG, cv::VideoWriter::fourcc('M', 'J', 'P', 'G'),
                        10, cv::Size(width, height));
  if (!video.isOpened() || frames < 1) {
    std::fprintf(stderr, "make_video: cannot write %s\n", argv[1]);
    return 1;
  }
  for (int i = 0; i < frames; ++i) {
    cv::Mat frame(height, width, CV_8UC3, cv::Scalar(40, 90, 140));
    cv::rectangle(frame, cv::Rect(i * 4 % width, height / 4, width / 4, height / 2),
                  cv::Scalar(220, 200, 30), cv::FILLED);
    cv::circle(frame, cv::Point(width / 2, height / 2), height / 6 + i % 7, cv::Scalar(20, 30, 230),
               cv::FILLED);
    video.write(frame);
  }
  return 0;
}
