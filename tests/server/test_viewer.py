"""The web page of camdepthd (GET /) in headless Chromium: tests/web/viewer_test.mjs drives it
against a real daemon with the sample image. The screenshot stays in WORK_DIR/viewer.png.
Needs Debian's chromium and tests/web/node_modules (tools/install-deps.sh installs both)."""
import os
import shutil
import subprocess
import unittest

from daemon import SAMPLE, SOURCE_DIR, WORK_DIR, Contract, Daemon

CONTRACT = Contract()
WEB = os.path.join(SOURCE_DIR, "tests", "web")


class Viewer(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        for needed in [shutil.which("node"), shutil.which("chromium"),
                       os.path.join(WEB, "node_modules", "playwright-core")]:
            assert needed and os.path.exists(needed), (
                "the browser test needs node, chromium and tests/web/node_modules: run "
                "tools/install-deps.sh")
        cls.d = Daemon()

    @classmethod
    def tearDownClass(cls):
        assert cls.d.terminate() == 0, cls.d.log_text()

    def test_the_page_is_self_contained(self):
        s, h, page = self.d.request("GET", "/")
        CONTRACT.check("GET", "/", s, h, page)
        self.assertEqual(s, 200)
        self.assertTrue(h["content-type"].startswith("text/html"))
        # Nothing from elsewhere: no external script, style or font, and a policy that forbids it.
        for outside in [b"http://", b"https://", b"//cdn"]:
            self.assertNotIn(outside, page)
        self.assertIn("default-src 'self'", h["content-security-policy"])

    def test_a_user_predicts_in_chromium(self):
        out = os.path.join(WORK_DIR, "browser")
        shutil.rmtree(out, ignore_errors=True)
        os.makedirs(out)
        p = subprocess.run(["node", os.path.join(WEB, "viewer_test.mjs"),
                            f"http://127.0.0.1:{self.d.port}/", SAMPLE, "500", "500", "320", "240",
                            out], capture_output=True, text=True, timeout=600, cwd=WEB)
        self.assertEqual(p.returncode, 0, p.stdout + p.stderr)
        self.assertIn("viewer ok", p.stdout)
        shutil.copy(os.path.join(out, "viewer.png"), os.path.join(WORK_DIR, "viewer.png"))


if __name__ == "__main__":
    unittest.main(verbosity=2)
