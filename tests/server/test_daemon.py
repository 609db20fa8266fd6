"""Integration tests of camdepthd: the real binary on a free port with the shipped model.
Every response is checked against proto/openapi.yaml. Run by ctest (tests/CMakeLists.txt)."""
import base64
import json
import os
import re
import socket
import subprocess
import threading
import time
import unittest

from daemon import (CACHE_DIR, CAMDEPTHD, MODEL, MODEL_ID, SAMPLE, WORK_DIR, Contract, Daemon,
                    exr_info, multipart, png_info, png_rgb, png_with_declared_size, ply_vertices)

CONTRACT = Contract()
ALL_OUTPUTS = ["inverse_depth", "depth", "confidence", "normals", "points", "preview"]


def read_sample():
    with open(SAMPLE, "rb") as f:
        return f.read()


class Service(unittest.TestCase):
    """One daemon for the endpoint, output and bad-request tests."""

    @classmethod
    def setUpClass(cls):
        cls.d = Daemon("--max-pixels", "1000000", "--max-body-bytes", "4000000")
        cls.sample = read_sample()

    @classmethod
    def tearDownClass(cls):
        cls.code = cls.d.terminate()
        assert cls.code == 0, cls.d.log_text()

    def call(self, method, path, body=None, headers=None):
        status, h, data = self.d.request(method, path, body, headers)
        return status, h, CONTRACT.check(method, path, status, h, data)

    def predict(self, fields, image=None, path="/v1/predict", headers=None):
        body, ctype = multipart(fields, self.sample if image is None else image)
        return self.call("POST", path, body, dict({"Content-Type": ctype}, **(headers or {})))

    def problem(self, status, slug, fields=None, image=None, body=None, headers=None,
                path="/v1/predict"):
        if body is None:
            s, h, p = self.predict(fields, image, path, headers)
        else:
            s, h, p = self.call("POST", path, body, headers)
        self.assertEqual(s, status, p)
        self.assertEqual(h["content-type"], "application/problem+json")
        self.assertEqual(p["type"], "urn:camdepth:problem:" + slug, p)
        self.assertEqual(p["status"], status)
        return p

    def test_contract_document(self):
        CONTRACT.check_document()

    def test_health_model_metrics(self):
        self.assertEqual(self.call("GET", "/v1/health/live")[2], {"status": "live"})
        self.assertEqual(self.call("GET", "/v1/health/ready")[2], {"status": "ready"})
        s, _, m = self.call("GET", "/v1/model")
        self.assertEqual((s, m["id"], m["architecture"]["camconv"]), (200, MODEL_ID, True))
        self.assertEqual(m["working_resolution"]["longest_side"], 320)
        self.assertEqual(m["limits"]["max_pixels"], 1000000)
        self.predict({"f": 500, "cx": 320, "cy": 240})
        s, h, text = self.call("GET", "/metrics")
        text = text.decode()
        self.assertIn("text/plain", h["content-type"])
        for needle in ['camdepth_http_requests_total{endpoint="predict",status="200"}',
                       "camdepth_inference_duration_seconds_bucket{le=",
                       "camdepth_http_request_duration_seconds_count{endpoint=\"predict\"}",
                       "camdepth_queue_depth 0", "camdepth_batch_size_count", "camdepth_ready 1",
                       "camdepth_device_info{worker=\"0\""]:
            self.assertIn(needle, text)

    def test_default_outputs_have_the_image_size(self):
        s, h, r = self.predict({"f": 500, "cx": 320, "cy": 240})
        self.assertEqual(s, 200)
        self.assertEqual(sorted(r["outputs"]), ["confidence", "inverse_depth", "normals"])
        for name, o in r["outputs"].items():
            w, hh, channels = exr_info(base64.b64decode(o["data"]))
            self.assertEqual((w, hh, o["width"], o["height"]), (640, 480, 640, 480), name)
            self.assertEqual(len(channels), 3 if name == "normals" else 1, name)
        self.assertEqual(r["intrinsics"]["received"], {"fx": 500, "fy": 500, "cx": 320, "cy": 240})
        self.assertEqual(r["intrinsics"]["network"], {"fx": 250, "fy": 250, "cx": 160, "cy": 120})
        self.assertEqual(r["model"]["id"], MODEL_ID)
        self.assertEqual(h["x-request-id"], r["request_id"])
        self.assertIn("inference;dur=", h["server-timing"])

    def test_every_output_and_format(self):
        image = png_rgb(211, 157, seed=3)
        for fmt in ["exr", "png"]:
            s, _, r = self.predict({"fx": 180, "fy": 175, "cx": 100, "cy": 80,
                                    "outputs": ",".join(ALL_OUTPUTS), "format": fmt}, image)
            self.assertEqual(s, 200)
            self.assertEqual(sorted(r["outputs"]), sorted(ALL_OUTPUTS))
            for name, o in r["outputs"].items():
                data = base64.b64decode(o["data"])
                self.assertEqual((o["width"], o["height"]), (211, 157))
                if name == "points":
                    self.assertEqual((o["format"], o["media_type"]), ("ply", "application/vnd.ply"))
                    self.assertGreater(ply_vertices(data), 0)
                elif name == "preview" or fmt == "png":
                    w, h, depth, colour = png_info(data)
                    self.assertEqual((w, h), (211, 157), name)
                    expected = (8, 2) if name == "preview" else (16, 2 if name == "normals" else 0)
                    self.assertEqual((depth, colour), expected, name)
                else:
                    self.assertEqual(exr_info(data)[:2], (211, 157), name)
            if fmt == "png":
                scales = {n: o["scale"] for n, o in r["outputs"].items()}
                self.assertEqual(scales, {"inverse_depth": 1000, "depth": 1000, "confidence": 65535,
                                          "normals": 32767.5, "points": 1, "preview": 1})

    def test_json_alias_and_multipart_agree(self):
        fields = {"f": 480, "cx": 300, "cy": 250, "outputs": "inverse_depth,normals",
                  "format": "png"}
        _, _, a = self.predict(fields)
        _, _, b = self.predict(fields, path="/predict")
        body = json.dumps({"image": base64.b64encode(self.sample).decode(),
                           "intrinsics": {"f": 480, "cx": 300, "cy": 250},
                           "outputs": ["inverse_depth", "normals"], "format": "png"})
        s, _, c = self.call("POST", "/v1/predict", body, {"Content-Type": "application/json"})
        self.assertEqual(s, 200)
        for name in ["inverse_depth", "normals"]:
            self.assertEqual(a["outputs"][name]["data"], b["outputs"][name]["data"], name)
            self.assertEqual(a["outputs"][name]["data"], c["outputs"][name]["data"], name)

    def test_accept_returns_one_file(self):
        for accept, output, check in [
                ("image/png", "depth", lambda d: png_info(d)[:3] == (640, 480, 16)),
                ("image/x-exr", "inverse_depth", lambda d: exr_info(d)[:2] == (640, 480)),
                ("application/vnd.ply", "points", lambda d: ply_vertices(d) > 0),
                ("image/png", "preview", lambda d: png_info(d)[:3] == (640, 480, 8))]:
            s, h, data = self.predict({"f": 500, "cx": 320, "cy": 240, "outputs": output},
                                      headers={"Accept": accept})
            self.assertEqual((s, h["content-type"]), (200, accept), output)
            self.assertTrue(check(data), output)
        self.problem(406, "not-acceptable", {"f": 500, "cx": 320, "cy": 240,
                                             "outputs": "depth,normals"},
                     headers={"Accept": "image/png"})
        self.problem(406, "not-acceptable", {"f": 500, "cx": 320, "cy": 240},
                     headers={"Accept": "text/html"})

    def test_bad_requests_get_problems_and_leave_the_service_correct(self):
        good = {"f": 500, "cx": 320, "cy": 240, "outputs": "inverse_depth", "format": "png"}
        before = self.predict(good)[2]["outputs"]["inverse_depth"]["data"]
        k = {"f": 500, "cx": 320, "cy": 240}
        json_type = {"Content-Type": "application/json"}
        b64 = base64.b64encode(self.sample).decode()
        cases = [
            (400, "malformed-request", dict(fields={"f": 500, "cx": 320}), "no cy"),
            (400, "malformed-request", dict(fields={"cx": 320, "cy": 240}), "no focal length"),
            (400, "malformed-request", dict(fields={"f": 5, "fx": 5, "fy": 5, "cx": 1, "cy": 1}),
             "f and fx"),
            (400, "malformed-request", dict(fields={"f": "abc", "cx": 320, "cy": 240}),
             "f not a number"),
            (400, "malformed-request", dict(fields=dict(k, outputs="depth,height")),
             "unknown output"),
            (400, "malformed-request", dict(fields=dict(k, format="jpeg")), "unknown format"),
            (400, "malformed-request", dict(fields=dict(k, colour="red")), "unknown field"),
            (400, "malformed-request", dict(body=multipart(k)[0],
                                            headers={"Content-Type": multipart(k)[1]}),
             "no image part"),
            (400, "malformed-request", dict(fields=k, headers={"X-Deadline-Ms": "soon"}),
             "bad deadline header"),
            (400, "undecodable-image", dict(fields=k, image=self.sample[:len(self.sample) // 3]),
             "truncated PNG"),
            (400, "undecodable-image", dict(fields=k, image=b"not an image at all"), "garbage"),
            (400, "undecodable-image", dict(fields=k, image=png_with_declared_size(0, 0)),
             "zero-sized image"),
            (400, "undecodable-image", dict(fields=k, image=b""), "empty image part"),
            (400, "malformed-request", dict(body="{not json", headers=json_type), "bad JSON"),
            # The parser quotes what it read: bytes that are not UTF-8 must not break the answer.
            (400, "malformed-request", dict(body=b"\xff\xfe\x00garbage", headers=json_type),
             "binary bytes as JSON"),
            (400, "malformed-request", dict(body=b'{"image": "\xc3\x28"}', headers=json_type),
             "JSON string that is not UTF-8"),
            (400, "malformed-request", dict(body=json.dumps([1, 2]), headers=json_type),
             "JSON array"),
            (400, "malformed-request",
             dict(body=json.dumps({"image": b64, "intrinsics": {"f": "500", "cx": 1, "cy": 1}}),
                  headers=json_type), "f as a string"),
            (400, "malformed-request",
             dict(body=json.dumps({"image": 12, "intrinsics": k}), headers=json_type),
             "image as a number"),
            (400, "malformed-request",
             dict(body=json.dumps({"image": "@@@", "intrinsics": k}), headers=json_type),
             "image not base64"),
            (400, "malformed-request",
             dict(body=json.dumps({"image": b64, "intrinsics": k, "outputs": "depth"}),
                  headers=json_type), "outputs as a string"),
            (400, "malformed-request",
             dict(body=json.dumps({"image": b64, "intrinsics": [500, 320, 240]}),
                  headers=json_type), "intrinsics as an array"),
            (413, "too-large", dict(fields=k, image=png_with_declared_size(100000, 100000)),
             "huge declared size"),
            (413, "too-large", dict(fields=k, image=png_rgb(1200, 1000)), "over max_pixels"),
            (413, "too-large", dict(fields=k, image=b"\0" * 4500000), "body over the limit"),
            (415, "unsupported-media-type",
             dict(body="hello", headers={"Content-Type": "text/plain"}), "text/plain"),
            (415, "unsupported-media-type", dict(body="hello", headers={}), "no content type"),
            (422, "invalid-intrinsics", dict(fields={"f": 0, "cx": 320, "cy": 240}), "f = 0"),
            (422, "invalid-intrinsics", dict(fields={"f": -3, "cx": 320, "cy": 240}), "f < 0"),
            (422, "invalid-intrinsics", dict(fields={"f": "nan", "cx": 320, "cy": 240}), "NaN"),
            (422, "invalid-intrinsics",
             dict(fields={"fx": "inf", "fy": 500, "cx": 320, "cy": 240}), "inf"),
            (422, "invalid-intrinsics", dict(fields={"f": 500, "cx": 1e6, "cy": 240}),
             "principal point far outside"),
            (422, "invalid-intrinsics",
             dict(body=json.dumps({"image": b64, "intrinsics": {"f": -1, "cx": 1, "cy": 1}}),
                  headers=json_type), "JSON f < 0"),
            (504, "deadline-exceeded", dict(fields=k, headers={"X-Deadline-Ms": "1"}),
             "deadline of 1 ms"),
        ]
        for status, slug, request, what in cases:
            with self.subTest(what):
                self.problem(status, slug, **request)
        s, h, data = self.d.request("GET", "/no/such/path")
        self.assertEqual((s, h["content-type"]), (404, "application/problem+json"))
        self.assertEqual(self.call("GET", "/v1/health/ready")[0], 200)
        after = self.predict(good)[2]["outputs"]["inverse_depth"]["data"]
        self.assertEqual(before, after, "a bad request changed a later answer")


class Authentication(unittest.TestCase):
    def test_token(self):
        os.makedirs(WORK_DIR, exist_ok=True)
        token_file = os.path.join(WORK_DIR, "token")
        with open(token_file, "w") as f:
            f.write("s3cret-token\n")
        d = Daemon("--token-file", token_file)
        try:
            body, ctype = multipart({"f": 500, "cx": 320, "cy": 240}, read_sample())
            for headers, status in [({}, 401), ({"Authorization": "Bearer wrong"}, 401),
                                    ({"Authorization": "Bearer s3cret-token"}, 200)]:
                s, h, data = d.request("POST", "/v1/predict", body,
                                       dict(headers, **{"Content-Type": ctype}))
                CONTRACT.check("POST", "/v1/predict", s, h, data)
                self.assertEqual(s, status)
                if status == 401:
                    self.assertIn("bearer", h["www-authenticate"].lower())
            self.assertEqual(d.request("GET", "/v1/model")[0], 401)
            self.assertEqual(d.request("GET", "/v1/health/ready")[0], 200)
        finally:
            self.assertEqual(d.terminate(), 0)


def concurrent(n, fn):
    results = [None] * n

    def run(i):
        try:
            results[i] = fn(i)
        except Exception as e:  # a connection refused or reset: reported, not raised
            results[i] = e
    threads = [threading.Thread(target=run, args=(i,)) for i in range(n)]
    for t in threads:
        t.start()
    return threads, results


def post_together(d, n):
    """n identical predictions of the sample at once; their (status, headers, body)."""
    body, ctype = multipart({"f": 500, "cx": 320, "cy": 240}, read_sample())
    threads, results = concurrent(n, lambda i: d.request(
        "POST", "/v1/predict", body, {"Content-Type": ctype}))
    for t in threads:
        t.join()
    return results


class Load(unittest.TestCase):
    def test_full_queue_answers_503_with_retry_after(self):
        d = Daemon("--queue-depth", "2", "--max-batch", "1",
                   "--max-in-flight", "32")
        try:
            results = post_together(d, 24)
            statuses = sorted(r[0] for r in results)
            self.assertIn(503, statuses)
            self.assertIn(200, statuses)
            self.assertEqual(set(statuses), {200, 503})
            for s, h, data in results:
                CONTRACT.check("POST", "/v1/predict", s, h, data)
                if s == 503:
                    self.assertGreaterEqual(int(h["retry-after"]), 1)
            self.assertEqual(d.request("GET", "/v1/health/ready")[0], 200)
        finally:
            self.assertEqual(d.terminate(), 0)

    def test_requests_beyond_max_in_flight_wait_for_a_place(self):
        d = Daemon("--max-batch", "1", "--max-in-flight", "2")
        try:
            body, ctype = multipart({"f": 500, "cx": 320, "cy": 240, "outputs": "depth"},
                                    read_sample())
            threads, results = concurrent(12, lambda i: d.request(
                "POST", "/v1/predict", body, {"Content-Type": ctype}))
            # Without the bound, a dozen requests queue up behind the one running.
            deepest = 0
            while any(t.is_alive() for t in threads):
                metrics = d.request("GET", "/metrics")[2].decode()
                deepest = max(deepest, int(re.search(r"^camdepth_queue_depth (\d+)$", metrics,
                                                     re.M).group(1)))
                time.sleep(0.005)
            for t in threads:
                t.join()
            self.assertLessEqual(deepest, 2)
            self.assertEqual([r[0] for r in results], [200] * 12)
        finally:
            self.assertEqual(d.terminate(), 0)

    def test_sigterm_lets_requests_in_flight_finish(self):
        d = Daemon("--max-batch", "1", "--max-in-flight", "32")
        self.addCleanup(d.kill)  # a no-op once it stopped
        body, ctype = multipart({"f": 500, "cx": 320, "cy": 240, "outputs": "depth"},
                                read_sample())
        threads, results = concurrent(12, lambda i: d.request(
            "POST", "/v1/predict", body, {"Content-Type": ctype}))
        # Wait until requests are queued behind the one running, then stop the daemon.
        deadline = time.time() + 60
        while time.time() < deadline:
            metrics = d.request("GET", "/metrics")[2].decode()
            depth = int(re.search(r"^camdepth_queue_depth (\d+)$", metrics, re.M).group(1))
            if depth >= 4:
                break
            time.sleep(0.005)
        self.assertGreaterEqual(depth, 4, "the requests never queued up")
        code = d.terminate()
        for t in threads:
            t.join()
        self.assertEqual(code, 0, d.log_text())
        answered = [r for r in results if isinstance(r, tuple)]
        ok = [r for r in answered if r[0] == 200]
        self.assertGreaterEqual(len(ok), depth, "queued requests were dropped at shutdown")
        self.assertTrue(all(r[0] in (200, 503) for r in answered), [r[0] for r in answered])
        for s, h, data in ok:
            self.assertEqual(exr_info(base64.b64decode(
                json.loads(data)["outputs"]["depth"]["data"]))[:2], (640, 480))
        self.assertIn("camdepthd: stopped", d.log_text())


class StartupFailures(unittest.TestCase):
    """Each start that cannot work ends with one clear log line and the documented exit code:
    2 for a bad command line or configuration, 1 for a failure at run time (README)."""

    def start(self, listen="127.0.0.1:0", *flags, model=MODEL):
        p = subprocess.run([CAMDEPTHD, "--listen", listen, "--cache-dir", CACHE_DIR,
                            "--model", model, *flags], capture_output=True, text=True, timeout=300)
        return p.returncode, p.stderr

    def model_file(self, name, data):
        os.makedirs(WORK_DIR, exist_ok=True)
        path = os.path.join(WORK_DIR, name)
        with open(path, "wb") as f:
            f.write(data)
        return path

    def test_bad_model_files_devices_and_ports(self):
        with open(MODEL, "rb") as f:
            shipped = f.read()
        truncated = self.model_file("truncated.safetensors", shipped[:len(shipped) // 2])
        corrupt = self.model_file("corrupt.safetensors", os.urandom(5000))
        taken = socket.socket()
        taken.bind(("127.0.0.1", 0))
        taken.listen(1)
        self.addCleanup(taken.close)
        cases = [
            ("missing model", dict(model=os.path.join(WORK_DIR, "none.safetensors")), 2,
             "no such file"),
            ("truncated model", dict(model=truncated), 1, "outside the data section"),
            ("corrupt model", dict(model=corrupt), 1, corrupt),
            ("unknown device", dict(flags=("--device", "no-such-device")), 1,
             "no OpenCL device name contains 'no-such-device'"),
            ("port in use", dict(listen="127.0.0.1:%d" % taken.getsockname()[1]), 1,
             "Address already in use"),
            ("bad limit", dict(flags=("--max-connections", "0")), 2, "max_connections"),
        ]
        for name, how, code, message in cases:
            with self.subTest(name):
                rc, log = self.start(how.get("listen", "127.0.0.1:0"), *how.get("flags", ()),
                                     model=how.get("model", MODEL))
                self.assertEqual(rc, code, log)
                self.assertIn(message, log)
                self.assertNotIn("Sanitizer", log)


class Systemd(unittest.TestCase):
    def test_notify_ready_watchdog_and_stopping(self):
        os.makedirs(WORK_DIR, exist_ok=True)
        path = os.path.join(WORK_DIR, "notify.sock")
        if os.path.exists(path):
            os.unlink(path)
        sock = socket.socket(socket.AF_UNIX, socket.SOCK_DGRAM)
        sock.bind(path)
        sock.settimeout(60)
        d = Daemon(env={"NOTIFY_SOCKET": path, "WATCHDOG_USEC": "400000"})
        messages = []
        try:
            # Pings start at launch (kernel builds can be long); READY after the warm-up;
            # pings go on while serving.
            ready_at = None
            while ready_at is None or messages[ready_at:].count("WATCHDOG=1") < 3:
                messages.append(sock.recv(4096).decode())
                if ready_at is None and messages[-1].startswith("READY=1"):
                    ready_at = len(messages) - 1
        finally:
            self.assertEqual(d.terminate(), 0)
        sock.settimeout(1)
        try:
            while "STOPPING=1" not in messages:
                messages.append(sock.recv(4096).decode())
        except socket.timeout:
            pass
        sock.close()
        self.assertIn("STOPPING=1", messages)


class SeveralWorkers(unittest.TestCase):
    def test_two_workers_share_the_queue(self):
        d = Daemon("--devices", "0,0", "--max-batch", "1")
        try:
            results = post_together(d, 8)
            self.assertEqual([r[0] for r in results], [200] * 8)
            metrics = d.request("GET", "/metrics")[2].decode()
            self.assertIn('camdepth_device_info{worker="1"', metrics)
            self.assertEqual(len(CONTRACT.check("GET", "/v1/model", *d.request(
                "GET", "/v1/model"))["devices"]), 2)
        finally:
            self.assertEqual(d.terminate(), 0)


if __name__ == "__main__":
    unittest.main(verbosity=2)
