// The renderer's meshes: OBJ and MTL parsing, the ray-triangle hierarchy against brute force,
// Sweet Home 3D catalogues (a library the test writes, and Debian's where installed), and
// furnished rooms with their depth checked against geometry.
#include <gtest/gtest.h>
#include <unistd.h>
#include <zip.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <list>
#include <opencv2/imgcodecs.hpp>
#include <random>

#include "data/render/bounds_tree.h"
#include "data/render/catalog.h"
#include "data/render/furnish.h"
#include "data/render/obj.h"
#include "data/render/raytrace.h"
#include "data/synth.h"
#include "engine/error.h"

namespace camdepth::render {
namespace {

namespace fs = std::filesystem;

FileReader files(std::map<std::string, std::string> contents) {
  return [contents](const std::string& path) -> std::optional<std::string> {
    const auto it = contents.find(path);
    if (it == contents.end()) return std::nullopt;
    return it->second;
  };
}

std::string png_of(const cv::Mat& bgr) {
  std::vector<uchar> bytes;
  cv::imencode(".png", bgr, bytes);
  return {bytes.begin(), bytes.end()};
}

// A unit cube centred at the origin in model units: 6 quads, normals, texture coordinates.
constexpr const char* kCube = R"(# cube
mtllib cube.mtl
v -1 -1 -1
v 1 -1 -1
v 1 1 -1
v -1 1 -1
v -1 -1 1
v 1 -1 1
v 1 1 1
v -1 1 1
vt 0 0
vt 1 0
vt 1 1
vt 0 1
vn 0 0 -1
vn 0 0 1
usemtl wood
f 1/1/1 4/4/1 3/3/1 2/2/1
f 5/1/2 6/2/2 7/3/2 8/4/2
usemtl paint
f 1 2 6 5
f 4 8 7 3
f -8 -4 -1 -5
f 2 3 7 6
)";

constexpr const char* kCubeMtl = R"(newmtl wood
Kd 0.5 0.4 0.3
map_Kd tex/wood.png
newmtl paint
Kd 0.2 0.6 0.9
Ns 50
newmtl glass
d 0.2
)";

TEST(Obj, ParsesPolygonsMaterialsAndTextures) {
  const cv::Mat texture(4, 6, CV_8UC3, cv::Scalar(10, 20, 200));  // BGR: reddish
  const Mesh m = parse_obj(
      kCube, "models/cube",
      files({{"models/cube/cube.mtl", kCubeMtl}, {"models/cube/tex/wood.png", png_of(texture)}}));
  EXPECT_EQ(m.positions.size(), 8u);
  EXPECT_EQ(m.triangles.size(), 12u) << "six quads, two triangles each";
  ASSERT_EQ(m.materials.size(), 3u);
  const Material& wood = m.materials[size_t(m.triangles[0].material)];
  EXPECT_EQ(wood.pattern, Pattern::kImage);
  ASSERT_TRUE(wood.image);
  EXPECT_EQ(wood.image->at<cv::Vec3b>(0, 0), cv::Vec3b(200, 20, 10)) << "stored as RGB";
  const Material& paint = m.materials[size_t(m.triangles[4].material)];
  EXPECT_NEAR(paint.base.z, 0.9, 1e-12);
  EXPECT_NEAR(paint.shininess, 50, 1e-12);
  EXPECT_NEAR(m.materials[2].opacity, 0.2, 1e-12);
  // Negative indices count back from the last vertex: -8 is vertex 1.
  EXPECT_EQ(m.triangles[8].corners[0].position, 0);
  EXPECT_EQ(m.triangles[0].corners[0].uv, 0);
  EXPECT_EQ(m.triangles[0].corners[0].normal, 0);
}

TEST(Obj, MissingTexturesKeepTheColourAndBadIndicesNameTheLine) {
  const Mesh m = parse_obj(kCube, "", files({{"cube.mtl", kCubeMtl}}));
  EXPECT_EQ(m.materials[0].pattern, Pattern::kSolid);
  EXPECT_NEAR(m.materials[0].base.x, 0.5, 1e-12);
  try {
    parse_obj("v 0 0 0\nv 1 0 0\nf 1 2 3\n", "", files({}));
    FAIL() << "a face naming vertex 3 of 2 must be refused";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("line 3"), std::string::npos) << e.what();
  }
  EXPECT_THROW(parse_obj("v 0 0\n", "", files({})), std::runtime_error);
  EXPECT_THROW(parse_obj("v 0 nan 0\n", "", files({})), std::runtime_error);
  EXPECT_THROW(parse_obj("v 0 0 0\nf 1/x 1 1\n", "", files({})), std::runtime_error);
}

// Nearest hit of every triangle, one by one.
double brute_force(const Mesh& m, const Vec3& o, const Vec3& d) {
  double best = -1;
  for (const Mesh::Triangle& t : m.triangles) {
    Vec3 p[3];
    for (int c = 0; c < 3; ++c) {
      const auto& q = m.positions[size_t(t.corners[size_t(c)].position)];
      p[c] = {q[0], q[1], q[2]};
    }
    const Vec3 e1 = p[1] - p[0], e2 = p[2] - p[0];
    const Vec3 pv{d.y * e2.z - d.z * e2.y, d.z * e2.x - d.x * e2.z, d.x * e2.y - d.y * e2.x};
    const double det = dot(e1, pv);
    if (std::abs(det) < 1e-12) continue;
    const Vec3 s = o - p[0];
    const double b1 = dot(s, pv) / det;
    const Vec3 q{s.y * e1.z - s.z * e1.y, s.z * e1.x - s.x * e1.z, s.x * e1.y - s.y * e1.x};
    const double b2 = dot(d, q) / det, t_hit = dot(e2, q) / det;
    if (b1 < 0 || b2 < 0 || b1 + b2 > 1 || t_hit <= 1e-6) continue;
    if (best < 0 || t_hit < best) best = t_hit;
  }
  return best;
}

// 1,237 triangles of very different sizes, as furniture has (screws beside a table top).
Mesh triangle_soup(std::mt19937_64& rng) {
  std::uniform_real_distribution<double> u(-1, 1);
  Mesh m;
  for (int t = 0; t < 1237; ++t) {
    const Vec3 c{u(rng) * 3, u(rng) * 3, u(rng) * 3};
    const double size = t % 7 == 0 ? 1.5 : 0.05 + 0.2 * (u(rng) + 1);
    for (int k = 0; k < 3; ++k)
      m.positions.push_back(
          {float(c.x + u(rng) * size), float(c.y + u(rng) * size), float(c.z + u(rng) * size)});
    m.triangles.push_back(
        {{Mesh::Corner{3 * t}, Mesh::Corner{3 * t + 1}, Mesh::Corner{3 * t + 2}}, 0});
  }
  m.materials.push_back(Material{});
  m.build();
  return m;
}

TEST(Mesh, HierarchyFindsTheSameNearestHitAsBruteForce) {
  std::mt19937_64 rng(2027);
  std::uniform_real_distribution<double> u(-1, 1);
  const Mesh m = triangle_soup(rng);
  EXPECT_GT(m.node_count(), 100u);
  int hits = 0;
  for (int r = 0; r < 3000; ++r) {
    const Vec3 o{u(rng) * 6, u(rng) * 6, u(rng) * 6};
    const Vec3 d = normalize(Vec3{u(rng), u(rng), u(rng)});
    const double expected = brute_force(m, o, d);
    MeshHit h;
    const bool hit = m.intersect(o, d, 1e-6, 1e30, h);
    ASSERT_EQ(hit, expected > 0) << "ray " << r;
    if (!hit) continue;
    ++hits;
    ASSERT_NEAR(h.t, expected, 1e-4 * std::max(1.0, expected)) << "ray " << r;
    ASSERT_NEAR(length(h.normal), 1.0, 1e-6);
    ASSERT_LE(dot(h.normal, d), 1e-9) << "the normal faces the ray";
    // Nothing nearer when the search is cut just before the hit.
    MeshHit cut;
    ASSERT_FALSE(m.intersect(o, d, 1e-6, expected * (1 - 1e-3), cut)) << "ray " << r;
  }
  EXPECT_GT(hits, 600) << "the soup must be hit often enough to test something";
}

// Shadow rays ask only whether something lies before the light: the answer must be the
// nearest hit's, on either side of it.
TEST(Mesh, OcclusionAgreesWithTheNearestHit) {
  std::mt19937_64 rng(2028);
  std::uniform_real_distribution<double> u(-1, 1);
  const Mesh m = triangle_soup(rng);
  int blocked = 0;
  for (int r = 0; r < 3000; ++r) {
    const Vec3 o{u(rng) * 6, u(rng) * 6, u(rng) * 6};
    const Vec3 d = normalize(Vec3{u(rng), u(rng), u(rng)});
    const double nearest = brute_force(m, o, d);
    if (nearest < 0) {
      ASSERT_FALSE(m.occluded(o, d, 1e-6, 1e30)) << "ray " << r;
      continue;
    }
    ++blocked;
    ASSERT_TRUE(m.occluded(o, d, 1e-6, nearest * (1 + 1e-3))) << "ray " << r;
    ASSERT_FALSE(m.occluded(o, d, 1e-6, nearest * (1 - 1e-3))) << "ray " << r;
  }
  EXPECT_GT(blocked, 600);
}

// The renderer relies on the hierarchy giving exactly the boxes a loop over all of them gives,
// in index order, so that its images stay the same bit for bit.
TEST(BoundsTree, FindsExactlyTheBoxesALoopOverAllFinds) {
  std::mt19937_64 rng(2029);
  std::uniform_real_distribution<double> u(0, 1);
  for (const size_t count : {size_t(0), size_t(1), size_t(2), size_t(3), size_t(97)}) {
    std::vector<Box> boxes;
    for (size_t i = 0; i < count; ++i) {
      const Vec3 lo{u(rng) * 5, u(rng) * 3, u(rng) * 4};
      boxes.push_back({lo, lo + Vec3{u(rng), u(rng) * 0.5, u(rng)} * 1.5});
    }
    if (count == 97) boxes[40] = boxes[41];  // two pieces with the same bounds
    const BoundsTree tree(boxes);
    EXPECT_EQ(tree.node_count(), count ? 2 * count - 1 : 0);
    size_t met = 0;
    std::vector<uint32_t> found;
    for (int r = 0; r < 2000; ++r) {
      const Ray ray({u(rng) * 5, u(rng) * 3, u(rng) * 4},
                    normalize(Vec3{u(rng) - 0.5, u(rng) - 0.5, r % 7 ? u(rng) - 0.5 : 0}));
      const double reach = r % 3 ? u(rng) * 6 : 1e30;
      std::vector<uint32_t> expected;
      for (size_t i = 0; i < count; ++i)
        if (may_hit(boxes[i], ray, reach)) expected.push_back(uint32_t(i));
      tree.candidates(ray, reach, found);
      ASSERT_EQ(found, expected) << count << " boxes, ray " << r;
      met += expected.size();
      if (count == 0) continue;
      const uint32_t wanted = uint32_t(rng() % count);
      const bool expected_any =
          std::find(expected.begin(), expected.end(), wanted) != expected.end();
      ASSERT_EQ(tree.any(ray, reach, [&](uint32_t i) { return i == wanted; }), expected_any);
    }
    if (count == 97) {
      EXPECT_GT(met, 2000u) << "the rays must meet boxes to test something";
    }
  }
}

// A leaning box (a book against a wall): every face is met where the tilted box has it, with
// its tilted normal, and the viewpoint checks know the space it fills.
TEST(Shapes, ALeaningBoxIsMetOnItsTiltedFaces) {
  Scene s;
  s.room.push_back({{-4, 0, -4}, {4, 3, 4}});
  s.materials.assign(3, Material{});
  const Shape book{ShapeKind::kBox, {0.3, 1.0, 0.2}, {0.1, 0.15, 0.02}, 0.7, 0, 0.4};
  s.shapes.push_back(book);
  const Vec3 h = book.half;
  for (int a = 0; a < 3; ++a)
    for (const double side : {-1.0, 1.0}) {
      Vec3 out;  // the face's outward normal in the box's frame
      (a == 0 ? out.x : a == 1 ? out.y : out.z) = side;
      const Vec3 normal = box_to_world(book, out) - box_to_world(book, {});
      for (const Vec3 along : {Vec3{0, 0, 0}, Vec3{0.3, -0.4, 0.2}, Vec3{-0.45, 0.3, -0.35}}) {
        // A point of the face: on it along axis a, within it along the others.
        Vec3 local{along.x * h.x, along.y * h.y, along.z * h.z};
        (a == 0 ? local.x : a == 1 ? local.y : local.z) = side * h[a];
        const Vec3 point = box_to_world(book, local);
        const Hit hit = trace(s, point + normal * 0.5, normal * -1.0);
        EXPECT_NEAR(hit.t, 0.5, 1e-9) << "face " << a << side;
        EXPECT_NEAR(dot(hit.normal, normal), 1, 1e-9) << "face " << a << side;
      }
    }
  EXPECT_NEAR(length(box_to_world(book, {0, 1, 0}) - book.center), 1, 1e-12);
  EXPECT_GT(box_to_world(book, {0, 1, 0}).y - book.center.y, 0.9) << "the lean is a tilt";
  EXPECT_TRUE(inside_any_shape(s, box_to_world(book, {0.09, 0.14, 0.018}), 0));
  EXPECT_FALSE(inside_any_shape(s, box_to_world(book, {0.09, 0.14, 0.025}), 0));
  EXPECT_TRUE(inside_any_shape(s, box_to_world(book, {0.09, 0.14, 0.025}), 0.01));
  EXPECT_FALSE(inside_any_shape(s, box_to_world(book, {0, 0.16, 0}), 0));
}

TEST(Properties, ReadsJavaPropertiesText) {
  const std::string text =
      "# comment\n! another\nid=one\nname#1 = Caf\\u00e9 table\nlong=first \\\n    second\n"
      "colon: value\nlicence=\xa9 someone\nescaped\\=key=v\\tw\n\n";
  const auto p = parse_properties(text);
  EXPECT_EQ(p.at("id"), "one");
  EXPECT_EQ(p.at("name#1"), "Caf\xc3\xa9 table");
  EXPECT_EQ(p.at("long"), "first second");
  EXPECT_EQ(p.at("colon"), "value");
  EXPECT_EQ(p.at("licence"), "\xc2\xa9 someone") << "ISO-8859-1 bytes become UTF-8";
  EXPECT_EQ(p.at("escaped=key"), "v\tw");
  EXPECT_EQ(p.size(), 6u);
}

class Library : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("camdepth-render-" + std::to_string(::getpid()) + "-" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  // A one-piece furniture library: the cube as a 2 m wide, 1 m deep, 0.5 m high block.
  void write_library(const std::string& name, bool with_model = true) {
    const cv::Mat texture(4, 4, CV_8UC3, cv::Scalar(40, 90, 160));
    std::vector<std::pair<std::string, std::string>> members = {
        {"PluginFurnitureCatalog.properties",
         "id=test\nlicense=CC0\nid#1=test#block\nname#1=Block\ncategory#1=Living room\n"
         "model#1=/block/cube.obj\nwidth#1=200\ndepth#1=100\nheight#1=50\n"
         "dropOnTopElevation#1=50\ndoorOrWindow#1=false\n"},
        {"block/cube.mtl", kCubeMtl},
        {"block/tex/wood.png", png_of(texture)}};
    if (with_model) members.push_back({"block/cube.obj", kCube});
    int error = 0;
    zip_t* z = zip_open((dir_ / name).c_str(), ZIP_CREATE | ZIP_TRUNCATE, &error);
    ASSERT_NE(z, nullptr);
    for (const auto& [member, bytes] : members) {
      contents_.push_back(bytes);  // libzip reads the buffer when it closes the archive
      zip_source_t* src = zip_source_buffer(z, contents_.back().data(), contents_.back().size(), 0);
      ASSERT_GE(zip_file_add(z, member.c_str(), src, ZIP_FL_OVERWRITE), 0);
    }
    ASSERT_EQ(zip_close(z), 0);
  }

  fs::path dir_;
  std::list<std::string> contents_;
};

TEST_F(Library, PiecesAreScaledToTheirCatalogueSize) {
  write_library("test.sh3f");
  const auto catalog = FurnitureCatalog::load(dir_.string());
  ASSERT_EQ(catalog->pieces().size(), 1u);
  const FurniturePiece& p = catalog->pieces()[0];
  EXPECT_EQ(p.name, "Block");
  EXPECT_EQ(p.licence, "CC0");
  EXPECT_DOUBLE_EQ(p.width, 2.0);
  EXPECT_DOUBLE_EQ(p.drop_on_top, 0.5);
  const auto mesh = catalog->mesh(0);
  EXPECT_NEAR(mesh->lo().x, -1.0, 1e-6);
  EXPECT_NEAR(mesh->hi().x, 1.0, 1e-6);
  EXPECT_NEAR(mesh->lo().y, 0.0, 1e-6) << "standing on the floor";
  EXPECT_NEAR(mesh->hi().y, 0.5, 1e-6);
  EXPECT_NEAR(mesh->lo().z, -0.5, 1e-6);
  EXPECT_EQ(catalog->mesh(0), mesh) << "read once";
}

TEST_F(Library, UnreadableLibrariesAndModelsAreNamed) {
  EXPECT_THROW(FurnitureCatalog::load((dir_ / "nowhere").string()), std::runtime_error);
  write_library("broken.sh3f", /*with_model=*/false);
  const auto catalog = FurnitureCatalog::load(dir_.string());
  try {
    catalog->mesh(0);
    FAIL() << "a piece without its model must be refused";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("cube.obj"), std::string::npos) << e.what();
  }
  EXPECT_THROW(catalog->mesh(0), std::runtime_error) << "and stays refused";
  std::ofstream(dir_ / "not-a-zip.sh3f") << "plain text";
  EXPECT_THROW(FurnitureCatalog::load(dir_.string()), std::runtime_error);
}

// The block 2 m in front of a camera at its mid-height: the depth of its front face is
// exact, turned or not.
TEST_F(Library, RenderedDepthOfAPlacedPieceMatchesItsGeometry) {
  write_library("test.sh3f");
  const auto catalog = FurnitureCatalog::load(dir_.string());
  Scene s;
  s.room.push_back({{-4, 0, -4}, {4, 3, 4}});
  s.materials.assign(3, random_material(*std::make_unique<std::mt19937_64>(1), 0));
  s.lights.push_back({{0, 2.5, 0}, {3, 3, 3}});
  s.ambient = {0.1, 0.1, 0.1};
  CameraView cam;
  cam.width = 33;
  cam.height = 25;
  cam.k = {30, 30, 16.5, 12.5};
  cam.pose.position = {0, 0.25, 0};
  RenderOptions o;
  o.samples_per_axis = 1;
  o.threads = 1;
  for (const auto& [yaw, front] :
       std::vector<std::pair<double, double>>{{0, 0.5}, {M_PI / 2, 1.0}}) {
    s.meshes = {MeshInstance{catalog->mesh(0), {0, 0, 2}, yaw, 1.0, 0}};
    const Rendered r = render_view(s, cam, o);
    EXPECT_NEAR(r.depth.at<float>(12, 16), 2 - front, 1e-4) << "yaw " << yaw;
    const cv::Vec3f n = r.normals.at<cv::Vec3f>(12, 16);
    EXPECT_NEAR(n[2], -1, 1e-4) << "the front face looks back at the camera";
    // The textured face is lit: its colour comes from the image, not black.
    const cv::Vec3f c = r.radiance.at<cv::Vec3f>(12, 16);
    EXPECT_GT(c[0] + c[1] + c[2], 0.01f);
  }
  // Scaled by 1.5 about its bottom centre, the turned block's front comes 0.5 m nearer.
  s.meshes = {MeshInstance{catalog->mesh(0), {0, 0, 2}, M_PI / 2, 1.5, 0}};
  cam.pose.position.y = 0.3;
  EXPECT_NEAR(render_view(s, cam, o).depth.at<float>(12, 16), 2 - 1.5, 1e-4);
  // Above its top the ray passes and meets the far wall.
  cam.pose.position.y = 0.8;
  EXPECT_NEAR(render_view(s, cam, o).depth.at<float>(12, 16), 4.0, 1e-4);
}

TEST_F(Library, WindowsOpenTheWallToTheSky) {
  Scene s;
  s.room.push_back({{-2, 0, -2}, {2, 3, 2}});
  s.materials.assign(3, random_material(*std::make_unique<std::mt19937_64>(1), 0));
  s.sky = {0.7, 0.8, 0.9};
  s.openings.push_back({{-0.5, 1, 1.95}, {0.5, 2, 2.05}});
  const Vec3 through = normalize(Vec3{0, 0.1, 1});
  EXPECT_LT(trace(s, {0, 1.3, 0}, through).t, 0) << "out of the window: nothing";
  EXPECT_NEAR(trace(s, {0, 0.5, 0}, {0, 0, 1}).t, 2.0, 1e-9) << "below it: the wall";
  EXPECT_NEAR(sky_radiance(s, through).y, 0.8, 1e-12) << "no sky image: its colour";
  // A sky image: its colour (sRGB 255 is linear 1) times the sky's brightness, darker below.
  s.sky = {2, 2, 2};
  s.sky_image = std::make_shared<cv::Mat>(8, 16, CV_8UC3, cv::Scalar(255, 255, 255));
  EXPECT_NEAR(sky_radiance(s, through).x, 2.0, 1e-9);
  EXPECT_NEAR(sky_radiance(s, normalize(Vec3{0, -0.2, 1})).x, 1.0, 1e-9);
}

// A placed piece's footprint and height range in the world.
Box extent_of(const MeshInstance& m, const FurniturePiece& p) {
  const double c = std::abs(std::cos(m.yaw)), s = std::abs(std::sin(m.yaw));
  const double hx = 0.5 * (c * p.width + s * p.depth), hz = 0.5 * (s * p.width + c * p.depth);
  return {{m.position.x - hx, m.position.y, m.position.z - hz},
          {m.position.x + hx, m.position.y + p.height, m.position.z + hz}};
}
bool overlap(const Box& a, const Box& b, double margin) {
  for (int i = 0; i < 3; ++i)
    if (a.hi[i] - margin <= b.lo[i] || b.hi[i] - margin <= a.lo[i]) return false;
  return true;
}

// Debian's libraries: every kind of room is furnished, its pieces inside the room and apart,
// and the same seed makes the same room.
TEST(FurnishedRooms, AreLaidOutInsideTheRoomWithoutOverlapsAndRepeatable) {
  const auto catalog = FurnitureCatalog::installed();
  if (!catalog) GTEST_SKIP() << "sweethome3d-furniture is not installed (tools/install-deps.sh)";
  for (int k = 0; k < int(RoomKind::kCount); ++k) {
    const RoomKind kind = RoomKind(k);
    const Scene s = generate_furnished_scene(11, kind, *catalog, installed_textures());
    EXPECT_GE(s.meshes.size(), 4u) << room_kind_name(kind);
    const Box& room = s.room[0];
    for (const MeshInstance& m : s.meshes) {
      const FurniturePiece& p = catalog->pieces()[size_t(m.piece)];
      const double reach = 0.5 * std::hypot(p.width, p.depth) + (p.door_or_window ? p.depth : 0.02);
      EXPECT_TRUE(m.position.x > room.lo.x - reach && m.position.x < room.hi.x + reach &&
                  m.position.z > room.lo.z - reach && m.position.z < room.hi.z + reach &&
                  m.position.y + p.height <= room.hi.y + 1e-9)
          << room_kind_name(kind) << ": " << p.name << " outside the room";
    }
    // Pieces on the floor or on the walls keep apart; things on tops stand in their host.
    for (size_t i = 0; i < s.meshes.size(); ++i)
      for (size_t j = i + 1; j < s.meshes.size(); ++j) {
        const FurniturePiece& a = catalog->pieces()[size_t(s.meshes[i].piece)];
        const FurniturePiece& b = catalog->pieces()[size_t(s.meshes[j].piece)];
        const bool a_on_top = s.meshes[i].position.y > a.elevation + 1e-9;
        const bool b_on_top = s.meshes[j].position.y > b.elevation + 1e-9;
        if (a_on_top != b_on_top) continue;
        EXPECT_FALSE(overlap(extent_of(s.meshes[i], a), extent_of(s.meshes[j], b), 0.006))
            << room_kind_name(kind) << ": " << a.name << " and " << b.name << " intersect";
      }
    const Scene again = generate_furnished_scene(11, kind, *catalog, installed_textures());
    ASSERT_EQ(again.meshes.size(), s.meshes.size());
    for (size_t i = 0; i < s.meshes.size(); ++i) {
      EXPECT_EQ(again.meshes[i].piece, s.meshes[i].piece);
      EXPECT_EQ(again.meshes[i].position.x, s.meshes[i].position.x);
    }
  }
}

TEST(FurnishedRooms, RenderThroughAnyCameraWithValidDepth) {
  if (!FurnitureCatalog::installed()) GTEST_SKIP() << "sweethome3d-furniture is not installed";
  data::SynthOptions o = data::synth_options({{"room", "kitchen"}, {"close", "0.5"}}, "render:");
  EXPECT_DOUBLE_EQ(o.furnished, 1);
  for (int view = 0; view < 2; ++view) {
    const data::SynthView v = data::render_sample(5, view, {{48, 36}, {40, 40, 24, 18}}, o);
    EXPECT_GT(cv::countNonZero(v.sample.depth > 0), 48 * 36 / 2) << "view " << view;
  }
}

// Without photographs the room is the same, its surfaces procedural or plain colours.
TEST(FurnishedRooms, WithoutPhotosAreTheSameRoomsInPlainColours) {
  if (!FurnitureCatalog::installed()) GTEST_SKIP() << "sweethome3d-furniture is not installed";
  data::SynthOptions with = data::synth_options({{"room", "living-room"}}, "render:");
  data::SynthOptions without =
      data::synth_options({{"room", "living-room"}, {"photos", "0"}}, "render:");
  EXPECT_FALSE(without.photos);
  const Scene a = data::synth_scene(21, with), b = data::synth_scene(21, without);
  ASSERT_EQ(a.meshes.size(), b.meshes.size());
  for (size_t i = 0; i < a.meshes.size(); ++i) EXPECT_EQ(a.meshes[i].piece, b.meshes[i].piece);
  for (const Material& m : b.materials) EXPECT_NE(m.pattern, Pattern::kImage);
  const data::Camera cam{{40, 30}, {30, 30, 20, 15}};
  with.sensor_effects = without.sensor_effects = false;
  const data::SynthView va = data::render_sample(21, 0, cam, with);
  const data::SynthView vb = data::render_sample(21, 0, cam, without);
  EXPECT_EQ(cv::norm(va.sample.depth, vb.sample.depth, cv::NORM_INF), 0) << "same geometry";
  EXPECT_GT(cv::norm(va.sample.rgb, vb.sample.rgb, cv::NORM_L1), 0) << "other surfaces";
  EXPECT_THROW(data::synth_options({{"photos", "maybe"}}, "render:?photos=maybe"), Error);
}

TEST(FurnishedRooms, SpecOptionsAreChecked) {
  EXPECT_THROW(data::synth_options({{"room", "attic"}}, "render:?room=attic"), Error);
  EXPECT_THROW(data::synth_options({{"furnished", "1.5"}}, "render:?furnished=1.5"), Error);
  EXPECT_THROW(data::synth_options({{"tabletop", "0.5"}}, "render:?tabletop=0.5"), Error)
      << "table-top views need furnished rooms";
  EXPECT_THROW(data::synth_options({{"shelf", "0.5"}}, "render:?shelf=0.5"), Error)
      << "shelf views need furnished rooms";
  if (!FurnitureCatalog::installed()) GTEST_SKIP() << "sweethome3d-furniture is not installed";
  EXPECT_DOUBLE_EQ(data::synth_options({{"furnished", "0.5"}}, "render:").furnished, 0.5);
  EXPECT_EQ(data::synth_options({{"room", "office"}}, "render:").room, RoomKind::kOffice);
  EXPECT_DOUBLE_EQ(
      data::synth_options({{"furnished", "1"}, {"tabletop", "0.3"}}, "render:").tabletop_views,
      0.3);
  EXPECT_DOUBLE_EQ(
      data::synth_options({{"furnished", "1"}, {"shelf", "0.2"}}, "render:").shelf_views, 0.2);
  for (const char* bad : {"1.5", "-0.1", "some"})
    for (const char* key : {"tabletop", "shelf"})
      EXPECT_THROW(data::synth_options({{"furnished", "1"}, {key, bad}}, "render:"), Error)
          << key << "=" << bad;
  EXPECT_THROW(data::synth_options({{"furnished", "1"}, {"bins", "1"}}, "render:"), Error)
      << "bins are shelving units, which come with shelf views";
  EXPECT_DOUBLE_EQ(
      data::synth_options({{"furnished", "1"}, {"shelf", "0.2"}, {"bins", "0.5"}}, "render:").bins,
      0.5);
  for (const char* bad : {"1.5", "-0.1", "some"})
    EXPECT_THROW(
        data::synth_options({{"furnished", "1"}, {"shelf", "0.2"}, {"bins", bad}}, "render:"),
        Error)
        << "bins=" << bad;
  EXPECT_THROW(data::synth_options({{"furnished", "1"}, {"groceries", "1"}}, "render:"), Error)
      << "groceries stand on cluttered tops, which come with table-top views";
  EXPECT_DOUBLE_EQ(data::synth_options(
                       {{"furnished", "1"}, {"tabletop", "0.2"}, {"groceries", "0.5"}}, "render:")
                       .groceries,
                   0.5);
  for (const char* bad : {"1.5", "-0.1", "some"})
    EXPECT_THROW(data::synth_options({{"furnished", "1"}, {"tabletop", "0.2"}, {"groceries", bad}},
                                     "render:"),
                 Error)
        << "groceries=" << bad;
}

// The depths of the pixels with a depth, and their median.
std::vector<float> valid_depths(const cv::Mat& depth) {
  std::vector<float> out;
  for (int y = 0; y < depth.rows; ++y)
    for (int x = 0; x < depth.cols; ++x)
      if (depth.at<float>(y, x) > 0) out.push_back(depth.at<float>(y, x));
  return out;
}
float median(std::vector<float> values) {
  std::nth_element(values.begin(), values.begin() + values.size() / 2, values.end());
  return values[values.size() / 2];
}

// Cluttered rooms carry more on their tops; table-top views look down at those things from
// arm's length, so the depth they see is that of a real table-top camera (0.4-1.2 m), not the
// room's.
TEST(FurnishedRooms, TabletopViewsLookDownAtClutteredTopsFromArmsLength) {
  const auto catalog = FurnitureCatalog::installed();
  if (!catalog) GTEST_SKIP() << "sweethome3d-furniture is not installed (tools/install-deps.sh)";
  auto things_on_tops = [](const Scene& s) {
    return std::count_if(s.meshes.begin(), s.meshes.end(),
                         [](const MeshInstance& m) { return m.host >= 0; });
  };
  long plain = 0, cluttered = 0;
  for (uint64_t seed = 1; seed <= 6; ++seed) {
    plain += things_on_tops(generate_furnished_scene(seed, RoomKind::kKitchen, *catalog, {}));
    FurnishOptions crowded;
    crowded.cluttered = true;
    cluttered +=
        things_on_tops(generate_furnished_scene(seed, RoomKind::kKitchen, *catalog, {}, crowded));
  }
  EXPECT_GT(cluttered, 2 * plain) << plain << " things on tops, cluttered " << cluttered;

  data::SynthOptions o =
      data::synth_options({{"room", "kitchen"}, {"tabletop", "1"}, {"photos", "0"}}, "render:");
  o.sensor_effects = false;
  const data::Camera cam{{64, 48}, {55, 55, 32, 24}};
  std::vector<float> medians;
  for (uint64_t seed = 1; seed <= 6; ++seed) {
    const Scene scene = data::synth_scene(seed, o);
    ASSERT_GT(things_on_tops(scene), 0) << "seed " << seed;
    std::mt19937_64 rng(seed);
    ViewMix tabletop;
    tabletop.tabletop = 1;
    const Pose p = sample_pose(scene, rng, tabletop);
    EXPECT_LT(p.pitch, -0.09) << "seed " << seed << ": looking down";
    const Vec3 forward{std::sin(p.yaw) * std::cos(p.pitch), std::sin(p.pitch),
                       std::cos(p.yaw) * std::cos(p.pitch)};
    const double first = trace(scene, p.position, forward).t;
    EXPECT_TRUE(first > 0.15 && first < 1.25) << "seed " << seed << ": first surface " << first;
    const data::SynthView v = data::render_sample(seed, 0, cam, o);
    std::vector<float> depth = valid_depths(v.sample.depth);
    ASSERT_GT(depth.size(), 64u * 48 / 2) << "seed " << seed;
    medians.push_back(median(depth));
  }
  std::sort(medians.begin(), medians.end());
  EXPECT_GT(medians.front(), 0.15f);
  EXPECT_LT(medians[medians.size() / 2], 1.3f) << "table-top distance, not the room's";
}

// Shelving units are boards round open compartments against a wall, things standing inside
// them; shelf views look into one compartment from just outside it, so that what they see is a
// shelf bin's half a metre (the RealSense F200's), not the room.
TEST(FurnishedRooms, ShelfViewsLookIntoCompartmentsFromJustOutside) {
  const auto catalog = FurnitureCatalog::installed();
  if (!catalog) GTEST_SKIP() << "sweethome3d-furniture is not installed (tools/install-deps.sh)";
  FurnishOptions shelving;
  shelving.shelving = true;
  long things_inside = 0;
  for (uint64_t seed = 1; seed <= 4; ++seed) {
    const Scene plain = generate_furnished_scene(seed, RoomKind::kOffice, *catalog, {});
    EXPECT_TRUE(plain.compartments.empty());
    const Scene s = generate_furnished_scene(seed, RoomKind::kOffice, *catalog, {}, shelving);
    ASSERT_FALSE(s.compartments.empty()) << "seed " << seed;
    for (const Compartment& c : s.compartments) {
      // The boards close every side of a compartment but the one it faces.
      const Vec3 mid = (c.inside.lo + c.inside.hi) * 0.5;
      for (const Vec3& side : {Vec3{1, 0, 0}, Vec3{-1, 0, 0}, Vec3{0, 1, 0}, Vec3{0, -1, 0},
                               Vec3{0, 0, 1}, Vec3{0, 0, -1}}) {
        const double across = std::abs(dot(side, c.inside.hi - c.inside.lo));
        const double t = trace(s, mid, side).t;
        if (dot(side, c.facing) > 0.5) continue;  // the opening: things or the room beyond
        EXPECT_LE(t, across / 2 + 1e-6) << "seed " << seed << ": a compartment open sideways";
      }
      // What reaches into a compartment stands inside it: nothing else intrudes.
      const Box& bin = c.inside;
      for (const MeshInstance& m : s.meshes) {
        const FurniturePiece& piece = catalog->pieces()[size_t(m.piece)];
        const Box e = extent_of(m, piece);
        if (!overlap(e, bin, 0.006)) continue;
        for (int a = 0; a < 3; ++a)
          EXPECT_TRUE(e.lo[a] >= bin.lo[a] - 0.003 && e.hi[a] <= bin.hi[a] + 0.003)
              << "seed " << seed << ": " << piece.name << " reaches into a compartment";
        things_inside += std::abs(m.position.y - c.inside.lo.y) < 1e-9;
      }
    }
  }
  EXPECT_GT(things_inside, 4) << "things stand in the compartments";

  data::SynthOptions o =
      data::synth_options({{"room", "office"}, {"shelf", "1"}, {"photos", "0"}}, "render:");
  o.sensor_effects = false;
  const data::Camera cam{{64, 48}, {55, 55, 32, 24}};
  std::vector<float> medians;
  for (uint64_t seed = 1; seed <= 6; ++seed) {
    const Scene scene = data::synth_scene(seed, o);
    std::mt19937_64 rng(seed);
    ViewMix shelf;
    shelf.shelf = 1;
    const Pose p = sample_pose(scene, rng, shelf);
    bool outside_a_compartment_it_faces = false;
    for (const Compartment& c : scene.compartments) {
      const Vec3 to = (c.inside.lo + c.inside.hi) * 0.5 - p.position;
      const double front = std::max(dot(c.inside.lo, c.facing), dot(c.inside.hi, c.facing));
      outside_a_compartment_it_faces |=
          dot(p.position, c.facing) > front && length(to) < 1.0 && dot(to, c.facing) < 0;
    }
    EXPECT_TRUE(outside_a_compartment_it_faces) << "seed " << seed;
    const data::SynthView v = data::render_sample(seed, 0, cam, o);
    std::vector<float> depth = valid_depths(v.sample.depth);
    ASSERT_GT(depth.size(), 64u * 48 / 2) << "seed " << seed;
    medians.push_back(median(depth));
  }
  std::sort(medians.begin(), medians.end());
  EXPECT_GT(medians.front(), 0.1f);
  EXPECT_LT(medians[medians.size() / 2], 0.9f) << "a shelf bin's distance, not the room's";
}

// Picking bins (the F200's scene): each bin's ceiling and floor are sheet metal, where a plain
// unit's are wood or paint, and it is packed with things that stand inside it and clear of one
// another, where a plain unit's compartments hold one to five.
TEST(FurnishedRooms, PickingBinsArePackedBetweenSheetMetalFloors) {
  const auto catalog = FurnitureCatalog::installed();
  if (!catalog) GTEST_SKIP() << "sweethome3d-furniture is not installed (tools/install-deps.sh)";
  long compartments[2] = {0, 0}, things[2] = {0, 0};
  for (const bool bins : {false, true}) {
    FurnishOptions options;
    options.shelving = true;
    options.bins = bins ? 1 : 0;
    for (uint64_t seed = 1; seed <= 4; ++seed) {
      const Scene s = generate_furnished_scene(seed, RoomKind::kOffice, *catalog, {}, options);
      for (const Compartment& c : s.compartments) {
        ++compartments[bins];
        const Vec3 mid = (c.inside.lo + c.inside.hi) * 0.5;
        const Hit ceiling = trace(s, {mid.x, c.inside.hi.y - 1e-4, mid.z}, {0, 1, 0});
        ASSERT_GT(ceiling.t, 0);
        const double shine = s.materials[size_t(ceiling.material)].specular;
        if (bins)
          EXPECT_GE(shine, 0.3) << "seed " << seed << ": a bin's ceiling is the metal floor above";
        else
          EXPECT_LT(shine, 0.1) << "seed " << seed << ": a plain unit's boards";
        std::vector<Box> inside;
        for (const Shape& sh : s.shapes) {
          const Box b = world_bounds(sh);
          if (!overlap(b, c.inside, 0.003)) continue;
          for (int a = 0; a < 3; ++a)
            ASSERT_TRUE(b.lo[a] >= c.inside.lo[a] - 1e-3 && b.hi[a] <= c.inside.hi[a] + 1e-3)
                << "seed " << seed << (bins ? " bins" : " plain")
                << ": a shape reaches into a bin, axis " << a << " " << b.lo[a] << ".." << b.hi[a]
                << " in " << c.inside.lo[a] << ".." << c.inside.hi[a];
          for (const Box& other : inside)
            EXPECT_FALSE(overlap(b, other, 0)) << "seed " << seed << ": things intersect";
          inside.push_back(b);
        }
        things[bins] += long(inside.size()) - (bins ? 1 : 0);  // a bin's lip is a shape too
        for (const MeshInstance& m : s.meshes)
          things[bins] += std::abs(m.position.y - c.inside.lo.y) < 1e-9 &&
                          m.position.x > c.inside.lo.x && m.position.x < c.inside.hi.x &&
                          m.position.z > c.inside.lo.z && m.position.z < c.inside.hi.z;
      }
    }
  }
  ASSERT_GT(compartments[0] * compartments[1], 0);
  const double plain = double(things[0]) / compartments[0];
  const double packed = double(things[1]) / compartments[1];
  EXPECT_LT(plain, 3.0) << "one to five things in a plain compartment";
  EXPECT_GT(packed, 4.0) << "a bin is packed (plain: " << plain << ")";
}

// Groceries (the D4xx's scene): the cluttered tops of a kitchen also carry packs, cans,
// bottles and fruit, each standing on a top (within 5 mm of the surface under its centre),
// clear of the others and of every piece but the one it stands on. Without them a furnished
// room without shelving has no shapes at all.
TEST(FurnishedRooms, GroceriesStandOnTopsClearOfEachOther) {
  const auto catalog = FurnitureCatalog::installed();
  if (!catalog) GTEST_SKIP() << "sweethome3d-furniture is not installed (tools/install-deps.sh)";
  FurnishOptions options;
  options.cluttered = true;
  EXPECT_TRUE(
      generate_furnished_scene(1, RoomKind::kKitchen, *catalog, {}, options).shapes.empty());
  options.groceries = 1;
  size_t things = 0;
  for (uint64_t seed = 1; seed <= 4; ++seed) {
    const Scene s = generate_furnished_scene(seed, RoomKind::kKitchen, *catalog, {}, options);
    Scene bare = s;  // what the things stand on
    bare.shapes.clear();
    std::vector<Box> bases;  // one per thing: a bottle's cap stands on its body
    for (const Shape& sh : s.shapes) {
      const Box b = world_bounds(sh);
      const bool on_a_body = std::any_of(bases.begin(), bases.end(), [&](const Box& o) {
        return std::abs(o.hi.y - b.lo.y) < 1e-9 && b.lo.x > o.lo.x && b.hi.x < o.hi.x;
      });
      if (on_a_body) continue;
      const Vec3 base = (b.lo + b.hi) * 0.5;
      const Hit below = trace(bare, {base.x, b.lo.y + 0.005, base.z}, {0, -1, 0});
      EXPECT_TRUE(below.t > 0 && below.t < 0.011)
          << "seed " << seed << ": a thing's base is " << below.t - 0.005 << " m above the surface";
      for (const Box& other : bases)
        EXPECT_FALSE(overlap(b, other, 0)) << "seed " << seed << ": things intersect";
      int pieces_met = 0;
      for (const MeshInstance& m : s.meshes)
        pieces_met += overlap(b, extent_of(m, catalog->pieces()[size_t(m.piece)]), 0.003);
      EXPECT_LE(pieces_met, 1) << "seed " << seed << ": a thing intersects a piece it is not on";
      bases.push_back(b);
    }
    things += bases.size();
  }
  EXPECT_GT(things, 4 * 5u) << "a kitchen's tops carry groceries";
}

}  // namespace
}  // namespace camdepth::render
