"""camdepth-client as a user runs it, against the real daemon: many images with concurrency,
intrinsics from flags and from ROS and OpenCV calibration files, a video streamed, and its exit
codes."""
import os
import re
import subprocess
import unittest

from daemon import MODEL_ID, SAMPLE, SOURCE_DIR, WORK_DIR, Daemon, exr_info, png_info, png_rgb

CLIENT = os.environ["CAMDEPTH_CLIENT"]


def run(*args, env=None):
    p = subprocess.run([CLIENT, *args], capture_output=True, text=True, timeout=300,
                       env=dict(os.environ, **(env or {})))
    return p.returncode, p.stdout + p.stderr


class ClientCommand(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        os.makedirs(WORK_DIR, exist_ok=True)
        cls.d = Daemon()
        cls.server = f"http://127.0.0.1:{cls.d.port}"
        cls.images = []
        for i, (w, h) in enumerate([(320, 240), (200, 150), (320, 240), (256, 256)]):
            path = os.path.join(WORK_DIR, f"frame{i}.png")
            with open(path, "wb") as f:
                f.write(png_rgb(w, h, seed=i))
            cls.images.append((path, w, h))

    @classmethod
    def tearDownClass(cls):
        assert cls.d.terminate() == 0

    def write(self, name, text):
        path = os.path.join(WORK_DIR, name)
        with open(path, "w") as f:
            f.write(text)
        return path

    def test_many_images_with_concurrency(self):
        out = os.path.join(WORK_DIR, "many")
        code, text = run("predict", *[p for p, _, _ in self.images], "--f", "200", "--cx", "160",
                         "--cy", "120", "--out", out, "--concurrency", "3", "--server",
                         self.server, "--outputs", "depth,normals,preview", "--format", "png")
        self.assertEqual(code, 0, text)
        self.assertIn("wrote the outputs of 4 images", text)
        for path, w, h in self.images:
            stem = os.path.splitext(os.path.basename(path))[0]
            for name in ["depth", "normals", "preview"]:
                with open(os.path.join(out, stem, name + ".png"), "rb") as f:
                    self.assertEqual(png_info(f.read())[:2], (w, h), (stem, name))

    def test_camera_info_files(self):
        ros1 = self.write("ros1.yaml", """image_width: 640
image_height: 480
camera_name: front
camera_matrix:
  rows: 3
  cols: 3
  data: [500.0, 0.0, 319.5, 0.0, 500.0, 239.5, 0.0, 0.0, 1.0]
distortion_model: plumb_bob
distortion_coefficients:
  rows: 1
  cols: 5
  data: [0.0, 0.0, 0.0, 0.0, 0.0]
""")
        ros2 = self.write("ros2.yaml", """header:
  stamp: {sec: 0, nanosec: 0}
  frame_id: camera
height: 480
width: 640
distortion_model: plumb_bob
d: [0.0, 0.0, 0.0, 0.0, 0.0]
k: [500.0, 0.0, 319.5, 0.0, 500.0, 239.5, 0.0, 0.0, 1.0]
""")
        opencv = self.write("opencv.yml", """%YAML:1.0
---
image_width: 640
image_height: 480
camera_matrix: !!opencv-matrix
   rows: 3
   cols: 3
   dt: d
   data: [ 500., 0., 319.5, 0., 500., 239.5, 0., 0., 1. ]
""")
        for name, path in [("ros1", ros1), ("ros2", ros2), ("opencv", opencv)]:
            out = os.path.join(WORK_DIR, "calib-" + name)
            code, text = run("predict", SAMPLE, "--camera-info", path, "--out", out,
                             "--server", self.server)
            self.assertEqual(code, 0, text)
            with open(os.path.join(out, "sample", "inverse_depth.exr"), "rb") as f:
                self.assertEqual(exr_info(f.read())[:2], (640, 480))
        # A calibration of the camera at twice the image's size is scaled to it: the answer is
        # the one for the halved intrinsics given by hand. Another size is refused per image.
        double = self.write("double.yaml", "image_width: 1280\nimage_height: 960\n"
                            "K: [1000, 0, 639.5, 0, 1000, 479.5, 0, 0, 1]\n")
        answers = []
        for name, camera in [("scaled", ["--camera-info", double]),
                             ("by-hand", ["--f", "500", "--cx", "320", "--cy", "240"])]:
            out = os.path.join(WORK_DIR, "calib-" + name)
            code, text = run("predict", SAMPLE, *camera, "--out", out, "--server", self.server)
            self.assertEqual(code, 0, text)
            with open(os.path.join(out, "sample", "inverse_depth.exr"), "rb") as f:
                answers.append(f.read())
        self.assertEqual(answers[0], answers[1])
        wide = self.write("wide.yaml", "image_width: 1280\nimage_height: 720\n"
                          "K: [1000, 0, 639.5, 0, 1000, 359.5, 0, 0, 1]\n")
        code, text = run("predict", SAMPLE, "--camera-info", wide, "--out", WORK_DIR,
                         "--server", self.server)
        self.assertEqual(code, 2, text)
        self.assertIn("the image is 640x480 but the camera info is for 1280x720", text)
        # The others were found by fuzz_camera_info when OpenCV parsed these files: it threw from
        # inside the reader, crashed on a NUL byte, allocated gigabytes for a matrix declared
        # huge, and looped for ever (twice).
        corpus = os.path.join(SOURCE_DIR, "tests", "fuzz", "corpus", "camera_info")
        for path, message in [(self.write("bad.yaml", "image_width: 640\n"), "camera matrix"),
                              (os.path.join(corpus, "regression-matrix-rows-mismatch.yaml"),
                               "camera_matrix: declared 4x3, not 3x3"),
                              (self.write("huge.yaml", "camera_matrix: !!opencv-matrix\n"
                                          "  rows: 1000000000\n  cols: 1\n  dt: d\n"
                                          "  data: [1, 2, 3]\n"), "not 3x3"),
                              (os.path.join(corpus, "regression-hang-not-utf8.yaml"),
                               "not UTF-8 text"),
                              (os.path.join(corpus, "regression-nul-in-xml.xml"), "NUL bytes"),
                              (os.path.join(corpus, "regression-length-error.yaml"),
                               "not a YAML, XML or JSON"),
                              (os.path.join(corpus, "regression-opencv-yaml-loop.yaml"),
                               "not a YAML, XML or JSON")]:
            code, text = run("predict", SAMPLE, "--camera-info", path, "--out", WORK_DIR,
                             "--server", self.server)
            self.assertEqual(code, 2, text)
            self.assertIn(message, text)

    def test_health_and_model(self):
        code, text = run("health", "--server", self.server)
        self.assertEqual((code, "ready: yes" in text), (0, True), text)
        code, text = run("model", env={"CAMDEPTH_SERVER": self.server})
        self.assertEqual(code, 0, text)
        self.assertIn('"id":"%s"' % MODEL_ID, text)

    def test_stream_of_a_video(self):
        video = os.path.join(WORK_DIR, "stream.avi")
        subprocess.run([os.environ["MAKE_VIDEO"], video, "9", "176", "144"], check=True)
        out = os.path.join(WORK_DIR, "stream")
        code, text = run("stream", video, "--f", "160", "--cx", "88", "--cy", "72", "--out", out,
                         "--in-flight", "3", "--outputs", "inverse_depth,preview", "--format",
                         "png", "--server", self.server)
        self.assertEqual(code, 0, text)
        self.assertEqual(sorted(os.listdir(out)), [f"{i:06d}" for i in range(9)])
        for i in range(9):
            with open(os.path.join(out, f"{i:06d}", "inverse_depth.png"), "rb") as f:
                self.assertEqual(png_info(f.read())[:3], (176, 144, 16))
        m = re.search(r"9 frames read, 9 answered, 0 failed, 0 dropped; ([\d.]+) frames/s; "
                      r"latency p50 ([\d.]+) ms, p95 ([\d.]+) ms, max ([\d.]+) ms", text)
        self.assertTrue(m, text)
        fps, p50, p95, top = map(float, m.groups())
        self.assertGreater(fps, 0)
        self.assertTrue(0 < p50 <= p95 <= top, text)
        # --max-frames stops early; a camera-info file for another size refuses every frame.
        code, text = run("stream", video, "--f", "160", "--cx", "88", "--cy", "72",
                         "--max-frames", "2", "--server", self.server)
        self.assertEqual(code, 0, text)
        self.assertIn("2 frames read, 2 answered", text)
        calibration = self.write("other-size.yaml", "image_width: 640\nimage_height: 400\n"
                                 "camera_matrix:\n  rows: 3\n  cols: 3\n  data: [500, 0, 319.5, "
                                 "0, 500, 199.5, 0, 0, 1]\n")
        code, text = run("stream", video, "--camera-info", calibration, "--max-frames", "2",
                         "--server", self.server)
        self.assertEqual(code, 2, text)
        self.assertIn("0 answered, 2 failed", text)
        # Sources that are not there, and a server that is not there.
        code, text = run("stream", os.path.join(WORK_DIR, "missing.avi"), "--f", "1", "--cx", "1",
                         "--cy", "1", "--server", self.server)
        self.assertEqual(code, 2, text)
        self.assertIn("no such camera or file", text)
        code, text = run("stream", video, "--f", "160", "--cx", "88", "--cy", "72",
                         "--max-frames", "1", "--server", "http://127.0.0.1:1")
        self.assertEqual(code, 3, text)

    def test_exit_codes(self):
        out = os.path.join(WORK_DIR, "codes")
        # 1: the server refuses the request (invalid intrinsics).
        code, text = run("predict", SAMPLE, "--f", "-5", "--cx", "320", "--cy", "240", "--out",
                         out, "--server", self.server)
        self.assertEqual(code, 1, text)
        self.assertIn("422", text)
        # 2: usage errors and bad local input.
        for args in [["predict", SAMPLE, "--cx", "1", "--cy", "1", "--out", out],
                     ["predict", "/no/such.png", "--f", "1", "--cx", "1", "--cy", "1", "--out", out],
                     ["predict", SAMPLE, SAMPLE, "--f", "1", "--cx", "1", "--cy", "1", "--out", out],
                     ["predict", SAMPLE, "--f", "1", "--cx", "1", "--cy", "1", "--out", out,
                      "--format", "jpeg"],
                     ["frobnicate"]]:
            code, text = run(*args, "--server", self.server) if args[0] != "frobnicate" else run(*args)
            self.assertEqual(code, 2, (args, text))
        # 3: nothing listens there.
        code, text = run("predict", SAMPLE, "--f", "500", "--cx", "320", "--cy", "240", "--out",
                         out, "--server", "http://127.0.0.1:1")
        self.assertEqual(code, 3, text)
        code, text = run("health", "--server", "http://127.0.0.1:1")
        self.assertEqual(code, 3, text)
        # 4: the output folder cannot be made.
        blocker = self.write("a-file", "x")
        code, text = run("predict", SAMPLE, "--f", "500", "--cx", "320", "--cy", "240", "--out",
                         blocker, "--server", self.server)
        self.assertEqual(code, 4, text)


if __name__ == "__main__":
    unittest.main(verbosity=2)
