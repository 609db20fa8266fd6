#pragma once
// Ray casting against a Scene, shading, and rendering of perspective and panoramic views.
#include <cstdint>
#include <memory>
#include <opencv2/core.hpp>

#include "data/render/scene.h"
#include "engine/camera.h"

namespace camdepth::render {

struct Hit {
  double t = -1;                      // distance along the (unit) ray; < 0: nothing hit
  Vec3 normal;                        // world frame, facing the ray
  int material = -1;                  // in the scene's materials, when surface is null
  const Material* surface = nullptr;  // a mesh's own material
  double u = 0, v = 0;                // the mesh's texture coordinates, when has_uv
  bool has_uv = false;
  Vec3 position;
};

Hit trace(const Scene& s, const Vec3& origin, const Vec3& dir);
// trace() for many rays into one scene: the scene's pieces are indexed once, not for each ray.
// The scene must not change while the tracer is in use.
class SceneTracer {
 public:
  explicit SceneTracer(const Scene& s);
  ~SceneTracer();
  Hit trace(const Vec3& origin, const Vec3& dir) const;

 private:
  struct Index;
  const Scene& scene_;
  std::unique_ptr<const Index> index_;
};
bool inside_room(const Scene& s, const Vec3& p, double margin);
bool inside_any_shape(const Scene& s, const Vec3& p, double margin);
// Linear RGB radiance of the sky (what a ray that hits nothing sees) along `dir`.
Vec3 sky_radiance(const Scene& s, const Vec3& dir);
// Linear RGB radiance leaving `hit` towards -dir.
Vec3 shade(const Scene& s, const Hit& hit, const Vec3& dir);

struct CameraView {
  int width = 256, height = 192;
  Intrinsics k;
  Pose pose;
};

struct RenderOptions {
  int samples_per_axis = 2;  // anti-aliasing of RGB: n x n jittered rays per pixel
  int threads = 0;           // 0: hardware concurrency
  double max_depth = 20;     // beyond: invalid
};

struct Rendered {
  cv::Mat radiance;  // CV_32FC3 linear RGB (before the sensor)
  cv::Mat depth;     // CV_32F z-depth, metres, 0 invalid
  cv::Mat normals;   // CV_32FC3 unit normals in the camera frame (x right, y down, z forward)
};

Rendered render_view(const Scene& s, const CameraView& cam, const RenderOptions& o);

// Equirectangular panorama from `position`: width x width/2, longitude -pi..pi left to right,
// latitude pi/2..-pi/2 top to bottom. distance: metres along each ray, 0 invalid.
struct Panorama {
  cv::Mat radiance;  // CV_32FC3 linear, or CV_8UC3 RGB for user panoramas
  cv::Mat distance;  // CV_32F
};
Panorama render_panorama(const Scene& s, const Vec3& position, int width, const RenderOptions& o);

// A perspective view of a panorama: rgb bilinear, depth converted from ray distance to
// z-depth; yaw/pitch/roll of the view as in Pose.
struct PerspectiveSample {
  cv::Mat rgb;    // same type as the panorama's
  cv::Mat depth;  // CV_32F z-depth
};
PerspectiveSample sample_perspective(const Panorama& pano, int width, int height,
                                     const Intrinsics& k, double yaw, double pitch, double roll);

// Camera ray of pixel (u, v) in the world frame, and its z component in the camera frame
// per unit length (z-depth = t * that).
Vec3 camera_ray(const CameraView& cam, double u, double v, double* z_per_t);
// Rotates camera-frame (x right, y down, z forward) vectors to the world frame and back.
Vec3 camera_to_world(const Pose& p, const Vec3& c);
Vec3 world_to_camera(const Pose& p, const Vec3& w);

}  // namespace camdepth::render
