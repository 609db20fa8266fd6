"""What `cmake --install` puts on a machine: the binaries, the model, the unit and its
config; the unit passes systemd-analyze verify; the config passes --check-config; a program
built with find_package(camdepth) and camdepth::client talks to the installed daemon."""
import os
import re
import shutil
import subprocess
import unittest

from daemon import MODEL, MODEL_ID, SAMPLE, WORK_DIR, Daemon

BUILD_DIR = os.environ["BUILD_DIR"]


def sh(*args, **kw):
    return subprocess.run(args, capture_output=True, text=True, timeout=600, **kw)


class Install(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.stage = os.path.join(WORK_DIR, "stage")
        shutil.rmtree(cls.stage, ignore_errors=True)
        p = sh("cmake", "--install", BUILD_DIR, env=dict(os.environ, DESTDIR=cls.stage))
        assert p.returncode == 0, p.stdout + p.stderr
        with open(os.path.join(BUILD_DIR, "CMakeCache.txt")) as f:
            cache = f.read()
        cls.sanitized = "CAMDEPTH_SANITIZE:BOOL=ON" in cache
        prefix = re.search(r"^CMAKE_INSTALL_PREFIX:PATH=(.*)$", cache, re.M).group(1)
        cls.prefix = cls.stage + prefix
        cls.sysconf = cls.stage + ("/etc" if prefix == "/usr" else prefix + "/etc")

    def test_files_are_installed(self):
        for path in ["bin/camdepthd", "bin/camdepth", "bin/camdepth-client",
                     "share/camdepth/models/" + os.path.basename(MODEL),
                     "share/camdepth/openapi.yaml", "lib/systemd/system/camdepthd.service",
                     "lib/sysusers.d/camdepth.conf", "include/camdepth/client.h"]:
            self.assertTrue(os.path.exists(os.path.join(self.prefix, path)), path)
        self.assertTrue(os.path.exists(os.path.join(self.sysconf, "camdepth", "camdepthd.conf")))

    def test_the_client_library_exports_its_api_alone(self):
        lib = os.path.join(self.prefix, "lib", "x86_64-linux-gnu", "libcamdepth-client.so")
        if not os.path.exists(lib):
            lib = os.path.join(self.prefix, "lib", "libcamdepth-client.so")
        p = sh("nm", "-D", "--defined-only", "-C", lib)
        self.assertEqual(p.returncode, 0, p.stderr)
        ours = [line.split(" ", 2)[2] for line in p.stdout.splitlines() if "camdepth::" in line]
        self.assertIn("camdepth::Client::Create(camdepth::ClientOptions const&, "
                      "std::unique_ptr<camdepth::Client, std::default_delete<camdepth::Client> >*)",
                      ours)
        # The engine's, io's and the wire format's stay inside. (UndefinedBehaviorSanitizer adds
        # the type information of the API's function types.)
        for symbol in ours:
            self.assertRegex(symbol, r"^(typeinfo (name )?for )?camdepth::(Client|Status)\b", symbol)
        with open(os.path.join(self.prefix, "include/camdepth/client.h")) as f:
            includes = re.findall(r'^#include [<"](.*)[>"]', f.read(), re.M)
        self.assertEqual([i for i in includes if not re.match(r"^(opencv2/|[a-z_]+$)", i)], [])

    def test_unit_passes_systemd_analyze_verify(self):
        with open(os.path.join(self.prefix, "lib/systemd/system/camdepthd.service")) as f:
            unit = f.read()
        for key in ["Type=notify", "WatchdogSec=", "User=camdepth", "ProtectSystem=strict",
                    "NoNewPrivileges=yes", "PrivateTmp=yes", "CapabilityBoundingSet=\n",
                    "RestrictAddressFamilies=", "CacheDirectory=camdepth"]:
            self.assertIn(key, unit)
        # The unit names the installed path; point it at the staged binary to verify it here.
        staged = re.sub(r"ExecStart=\S+", "ExecStart=" + os.path.join(self.prefix, "bin/camdepthd"),
                        unit)
        path = os.path.join(WORK_DIR, "camdepthd.service")
        with open(path, "w") as f:
            f.write(staged)
        p = sh("systemd-analyze", "verify", path)
        self.assertEqual(p.returncode, 0, p.stdout + p.stderr)
        self.assertNotIn("camdepthd.service:", p.stderr, p.stderr)
        # The exposure score stays where docs/RELIABILITY.md says (1.6; 3.2 before hardening).
        p = sh("systemd-analyze", "security", "--offline=yes", path)
        score = float(re.search(r"Overall exposure level for \S+: ([0-9.]+)", p.stdout).group(1))
        self.assertLessEqual(score, 1.6, p.stdout)

    def test_shipped_config_is_valid_and_bad_ones_are_not(self):
        daemon = os.path.join(self.prefix, "bin/camdepthd")
        conf = os.path.join(self.sysconf, "camdepth", "camdepthd.conf")
        model = os.path.join(self.prefix, "share/camdepth/models/" + os.path.basename(MODEL))
        p = sh(daemon, "--config", conf, "--model", model, "--check-config")
        self.assertEqual(p.returncode, 0, p.stdout + p.stderr)
        for text, message in [("listen = 127.0.0.1\n", "HOST:PORT"),
                              ("queue_depth = many\n", "queue_depth"),
                              ("colour = red\n", "unknown key"),
                              ("max_batch = 8\nqueue_depth = 4\n", "max_batch"),
                              ("max_in_flight = 2\n", "max_in_flight")]:
            bad = os.path.join(WORK_DIR, "bad.conf")
            with open(bad, "w") as f:
                f.write("# a comment\n" + text)
            p = sh(daemon, "--config", bad, "--model", model, "--check-config")
            self.assertEqual(p.returncode, 2, text)
            self.assertIn(message, p.stderr)
            if message not in ("max_batch", "max_in_flight"):  # whole-file checks
                self.assertIn("bad.conf:2:", p.stderr)
        p = sh(daemon, "--model", "/no/such/model.safetensors", "--check-config")
        self.assertEqual(p.returncode, 2)

    def test_find_package_client_example(self):
        example_src = os.path.join(self.prefix, "share/doc/camdepth/client-example")
        build = os.path.join(WORK_DIR, "example-build")
        shutil.rmtree(build, ignore_errors=True)
        # A sanitized library needs a sanitized program around it.
        flags = ["-DCMAKE_CXX_FLAGS=-fsanitize=address,undefined"] if self.sanitized else []
        p = sh("cmake", "-S", example_src, "-B", build, "-DCMAKE_PREFIX_PATH=" + self.prefix,
               *flags)
        self.assertEqual(p.returncode, 0, p.stdout + p.stderr)
        p = sh("cmake", "--build", build)
        self.assertEqual(p.returncode, 0, p.stdout + p.stderr)
        # The installed daemon finds its installed model by itself.
        d = Daemon(binary=os.path.join(self.prefix, "bin/camdepthd"), model=None)
        try:
            p = sh(os.path.join(build, "camdepth-client-example"), SAMPLE, "500", "320", "240",
                   f"http://127.0.0.1:{d.port}")
            self.assertEqual(p.returncode, 0, p.stdout + p.stderr)
            self.assertRegex(p.stdout, r"median depth [0-9.]+ m \(" + re.escape(MODEL_ID))
        finally:
            self.assertEqual(d.terminate(), 0)


if __name__ == "__main__":
    unittest.main(verbosity=2)
