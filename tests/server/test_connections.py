"""camdepthd against slow, stalled and too many clients: the real binary on loopback. Each
case is what a hostile or broken client does (issue 16); every answer is checked against
proto/openapi.yaml. Run by ctest (tests/CMakeLists.txt)."""
import json
import os
import re
import select
import socket
import ssl
import subprocess
import sys
import threading
import time
import unittest

from daemon import (CAMDEPTHD, MODEL, SAMPLE, SOURCE_DIR, WORK_DIR, Contract, Daemon, multipart,
                    png_rgb)

CONTRACT = Contract()


def read_sample():
    with open(SAMPLE, "rb") as f:
        return f.read()


class Trickler:
    """Connections that send a request line and then one header line a second, for ever:
    slow-loris. From `source` (another loopback address is another client)."""

    def __init__(self, port, n, source="127.0.0.1"):
        self.port, self.source = port, source
        self.lock = threading.Lock()
        self.socks = [self.connect() for _ in range(n)]
        self.stop = threading.Event()
        self.thread = threading.Thread(target=self._trickle)
        self.thread.start()

    def connect(self):
        s = socket.socket()
        s.bind((self.source, 0))
        s.connect(("127.0.0.1", self.port))
        s.sendall(b"GET /v1/health/live HTTP/1.1\r\nHost: x\r\n")
        return s

    def hold(self):
        """Until every connection holds a place: the daemon admits a connection on its own
        thread, so another client's connection may have taken a place first and this one got
        503; such connections are made again."""
        while True:
            readable, _, _ = select.select(self.socks, [], [], 0.5)
            if not readable:
                return
            with self.lock:
                for s in readable:
                    self.socks.remove(s)
                    s.close()
                    self.socks.append(self.connect())

    def _trickle(self):
        while not self.stop.wait(1.0):
            with self.lock:
                socks = list(self.socks)
            for s in socks:
                try:
                    s.sendall(b"X-Slow: 1\r\n")
                except OSError:
                    pass

    def close(self):
        self.stop.set()
        self.thread.join()
        for s in self.socks:
            s.close()


def read_response(sock, timeout=60):
    """Everything the server sends until it closes: (status, headers, body)."""
    sock.settimeout(timeout)
    data = b""
    while True:
        chunk = sock.recv(65536)
        if not chunk:
            break
        data += chunk
    head, _, body = data.partition(b"\r\n\r\n")
    lines = head.decode("latin-1").split("\r\n")
    status = int(lines[0].split()[1])
    headers = {k.strip().lower(): v.strip() for k, v in
               (line.split(":", 1) for line in lines[1:] if ":" in line)}
    return status, headers, body


def request_from(port, source, path="/v1/health/live"):
    """One GET from the loopback address `source`, answered or refused: (status, headers, body)."""
    s = socket.socket()
    try:
        s.bind((source, 0))
        s.connect(("127.0.0.1", port))
        s.sendall(("GET %s HTTP/1.1\r\nHost: x\r\nConnection: close\r\n\r\n" % path).encode())
        return read_response(s)
    finally:
        s.close()


def metric(d, name):
    text = d.request("GET", "/metrics")[2].decode()
    m = re.search(r"^%s (\d+)$" % re.escape(name), text, re.M)
    return int(m.group(1))


class SlowClients(unittest.TestCase):
    """One daemon with short deadlines and small limits."""

    @classmethod
    def setUpClass(cls):
        cls.d = Daemon("--request-timeout-s", "3", "--idle-timeout-s", "2",
                       "--max-header-bytes", "4096", "--max-body-bytes", "2000000",
                       "--max-upload-bytes", "3000000")

    @classmethod
    def tearDownClass(cls):
        assert cls.d.terminate() == 0, cls.d.log_text()

    def connect(self):
        s = socket.create_connection(("127.0.0.1", self.d.port))
        self.addCleanup(s.close)
        return s

    def problem(self, status, headers, body, code, slug):
        self.assertEqual(status, code, body)
        CONTRACT.check("POST", "/v1/predict", status, headers, body)
        self.assertEqual(json.loads(body)["type"], "urn:camdepth:problem:" + slug)

    def test_a_trickled_header_is_cut_with_408(self):
        s = self.connect()
        s.sendall(b"GET /v1/health/live HTTP/1.1\r\n")
        start = time.time()

        def trickle():
            try:
                while time.time() - start < 20:
                    s.sendall(b"X-Slow: 1\r\n")
                    time.sleep(0.5)
            except OSError:
                pass  # the daemon closed the connection
        t = threading.Thread(target=trickle)
        t.start()
        status, headers, body = read_response(s)
        t.join()
        self.assertEqual(status, 408, body)
        self.assertEqual(json.loads(body)["type"], "urn:camdepth:problem:request-timeout")
        self.assertGreaterEqual(time.time() - start, 2.5)  # cut at its deadline, not before
        self.assertGreaterEqual(metric(self.d, "camdepth_http_request_timeouts_total"), 1)

    def test_a_trickled_body_is_cut_with_408(self):
        s = self.connect()
        s.sendall(b"POST /v1/predict HTTP/1.1\r\nHost: x\r\nContent-Type: application/json\r\n"
                  b"Content-Length: 100000\r\n\r\n")
        start = time.time()
        try:
            while time.time() - start < 6:
                s.sendall(b"0" * 100)
                time.sleep(0.5)
        except OSError:
            pass
        self.problem(*read_response(s), 408, "request-timeout")

    def test_idle_connections_are_closed(self):
        s = self.connect()
        s.settimeout(30)
        self.assertEqual(s.recv(1), b"")  # nothing sent: closed after idle_timeout_s
        s = self.connect()
        s.sendall(b"GET /v1/health/live HTTP/1.1\r\nHost: x\r\n\r\n")
        s.settimeout(30)
        first = s.recv(65536)
        self.assertTrue(first.startswith(b"HTTP/1.1 200"), first)
        self.assertIn(b"timeout=2", first)  # the Keep-Alive header says how long it waits
        while s.recv(65536):  # then it waits idle_timeout_s for the next request
            pass

    def test_a_header_over_the_limit_gets_431(self):
        s = self.connect()
        s.sendall(b"GET /v1/health/live HTTP/1.1\r\nHost: x\r\n" +
                  b"".join(b"X-Big-%d: %s\r\n" % (i, b"y" * 100) for i in range(60)) + b"\r\n")
        status, headers, body = read_response(s)
        self.assertEqual(status, 431, body)
        self.assertEqual(json.loads(body)["type"], "urn:camdepth:problem:header-too-large")

    def test_a_body_over_the_limit_is_refused_unread(self):
        s = self.connect()
        s.sendall(b"POST /v1/predict HTTP/1.1\r\nHost: x\r\nContent-Type: application/json\r\n"
                  b"Content-Length: 50000000\r\n\r\n")
        self.problem(*read_response(s), 413, "too-large")

    def test_a_body_to_no_route_is_refused_unread(self):
        s = self.connect()
        s.sendall(b"PUT /v1/nothing HTTP/1.1\r\nHost: x\r\nContent-Length: 1000000\r\n\r\n")
        status, _, body = read_response(s)
        self.assertEqual(status, 404, body)

    def test_an_upload_waits_for_room_and_is_then_served(self):
        # The first body takes 1.9 of the 3 MB and stalls; the second (1.5 MB) waits for its
        # room, which comes when the first is cut at its deadline.
        stalled = self.connect()
        stalled.sendall(b"POST /v1/predict HTTP/1.1\r\nHost: x\r\nContent-Type: application/json"
                        b"\r\nContent-Length: 1900000\r\n\r\n" + b" " * 1000)
        time.sleep(0.3)
        sample = read_sample()
        body, ctype = multipart({"f": 500, "cx": 320, "cy": 240, "outputs": "depth"},
                                sample + b"\0" * (1500000 - len(sample)))
        status, headers, data = self.d.request("POST", "/v1/predict", body,
                                               {"Content-Type": ctype})
        CONTRACT.check("POST", "/v1/predict", status, headers, data)
        self.assertEqual(status, 200, data)
        self.problem(*read_response(stalled), 408, "request-timeout")


class ConnectionLimits(unittest.TestCase):
    def test_slow_loris_does_not_keep_others_waiting(self):
        # 300 trickling connections, whose deadline never comes: a valid request is answered.
        d = Daemon("--request-timeout-s", "600", "--idle-timeout-s", "600")
        trickler = Trickler(d.port, 300)
        try:
            status, headers, body = d.request("GET", "/v1/health/ready", timeout=60)
            self.assertEqual(status, 200, body)
            form, ctype = multipart({"f": 500, "cx": 320, "cy": 240, "outputs": "depth"},
                                    read_sample())
            status, headers, body = d.request("POST", "/v1/predict", form,
                                              {"Content-Type": ctype}, timeout=120)
            CONTRACT.check("POST", "/v1/predict", status, headers, body)
            self.assertEqual(status, 200, body)
            self.assertGreaterEqual(metric(d, "camdepth_http_connections_open"), 300)
        finally:
            trickler.close()
            self.assertEqual(d.terminate(), 0)

    def refused(self, port, source, held):
        """A request from `source` while the Tricklers `held` hold their places; its answer."""
        for _ in range(20):
            for t in held:
                t.hold()
            status, headers, body = request_from(port, source)
            if status == 503:
                return status, headers, body
            # Served: its thread was admitted before a held connection's; hold again.
        self.fail("no request from %s was refused" % source)

    def test_connections_over_the_limits_get_503_with_retry_after(self):
        d = Daemon("--max-connections", "12", "--max-connections-per-client", "4",
                   "--request-timeout-s", "600", "--idle-timeout-s", "600")
        held = []
        try:
            # One client (127.0.0.2) at its own limit: it is refused, another is served.
            held.append(Trickler(d.port, 4, source="127.0.0.2"))
            status, headers, body = self.refused(d.port, "127.0.0.2", held)
            CONTRACT.check("POST", "/v1/predict", status, headers, body)  # any path may refuse
            self.assertGreaterEqual(int(headers["retry-after"]), 1)
            problem = json.loads(body)
            self.assertEqual(problem["type"], "urn:camdepth:problem:too-many-connections")
            self.assertIn("127.0.0.2", problem["detail"])
            self.assertEqual(request_from(d.port, "127.0.0.1")[0], 200)

            # Every client at the total limit: all are refused until connections close.
            held.append(Trickler(d.port, 4, source="127.0.0.3"))
            held.append(Trickler(d.port, 4, source="127.0.0.4"))
            status, headers, body = self.refused(d.port, "127.0.0.1", held)
            self.assertIn("max_connections 12", json.loads(body)["detail"])
            held.pop().close()
            for _ in range(100):
                if request_from(d.port, "127.0.0.1")[0] == 200:
                    break
                time.sleep(0.1)
            else:
                self.fail("no place came free after connections closed")
            self.assertGreaterEqual(metric(d, 'camdepth_http_connections_total{outcome="refused"}'),
                                    2)
        finally:
            for t in held:
                t.close()
            self.assertEqual(d.terminate(), 0)

    def test_a_client_over_its_request_rate_gets_429(self):
        d = Daemon("--max-request-rate-per-client", "2")
        try:
            answers = [request_from(d.port, "127.0.0.5", "/v1/model") for _ in range(20)]
            limited = [a for a in answers if a[0] == 429]
            self.assertTrue(limited, [a[0] for a in answers])
            self.assertEqual({a[0] for a in answers}, {200, 429})
            status, headers, body = limited[0]
            CONTRACT.check("GET", "/v1/model", status, headers, body)
            self.assertGreaterEqual(int(headers["retry-after"]), 1)
            self.assertEqual(json.loads(body)["type"], "urn:camdepth:problem:rate-limited")
            # The health probes are exempt, and other addresses have their own allowance.
            probes = [request_from(d.port, "127.0.0.5", "/v1/health/live")[0] for _ in range(10)]
            self.assertEqual(probes, [200] * 10)
            self.assertEqual(request_from(d.port, "127.0.0.1", "/v1/model")[0], 200)
            self.assertGreaterEqual(metric(d, "camdepth_http_rate_limited_total"), len(limited))
        finally:
            self.assertEqual(d.terminate(), 0)

    def test_stop_closes_stalled_connections_and_answers_the_rest(self):
        d = Daemon("--request-timeout-s", "600", "--idle-timeout-s", "600")
        trickler = Trickler(d.port, 20)
        try:
            start = time.time()
            self.assertEqual(d.terminate(timeout=60), 0)
            self.assertLess(time.time() - start, 30)  # not held up by the trickling clients
        finally:
            trickler.close()



class Disconnects(unittest.TestCase):
    def test_clients_that_leave_mid_inference_cost_nothing(self):
        # Ten clients send a whole prediction and leave before the answer; then each of three
        # clients with its own image size gets maps of its own size, and the daemon is sound.
        d = Daemon("--max-batch", "4")
        try:
            form, ctype = multipart({"f": 500, "cx": 320, "cy": 240, "outputs": "depth"},
                                    read_sample())
            head = ("POST /v1/predict HTTP/1.1\r\nHost: x\r\nContent-Type: %s\r\n"
                    "Content-Length: %d\r\n\r\n" % (ctype, len(form))).encode()
            for _ in range(10):
                s = socket.create_connection(("127.0.0.1", d.port))
                s.sendall(head + form)
                s.close()
            for w, h in [(320, 240), (200, 150), (640, 480)]:
                image = png_rgb(w, h)
                body, ctype = multipart({"f": w * 0.8, "cx": w / 2, "cy": h / 2,
                                         "outputs": "depth"}, image)
                status, headers, data = d.request("POST", "/v1/predict", body,
                                                  {"Content-Type": ctype})
                CONTRACT.check("POST", "/v1/predict", status, headers, data)
                self.assertEqual(status, 200, data)
                self.assertEqual(json.loads(data)["image"], {"width": w, "height": h})
            self.assertEqual(d.request("GET", "/v1/health/ready")[0], 200)
            # The connections of the clients that left close: at some point only the one
            # asking is open (the one asked just before may still be closing).
            deadline = time.time() + 30
            while True:
                open_now = metric(d, "camdepth_http_connections_open")
                if open_now <= 1 or time.time() > deadline:
                    break
                time.sleep(0.1)
            self.assertEqual(open_now, 1)
        finally:
            self.assertEqual(d.terminate(), 0)



class Load(unittest.TestCase):
    """tools/reliability/load.py, bounded: every answer is checked against its own image."""

    def run_load(self, d, *flags):
        tool = os.path.join(SOURCE_DIR, "tools", "reliability", "load.py")
        p = subprocess.run([sys.executable, tool, "--port", str(d.port), "--pid",
                            str(d.proc.pid), "--sample-every", "1", "--warm-up", "0", *flags],
                           capture_output=True, text=True, timeout=300)
        self.assertEqual(p.returncode, 0, p.stdout + p.stderr)
        return json.loads(p.stdout)

    def test_at_capacity_every_answer_is_its_own(self):
        d = Daemon()
        try:
            report = self.run_load(d, "--connections", "12", "--seconds", "8")
            self.assertGreater(report["statuses"]["200"], 0)
            self.assertEqual(report["failure_count"], 0)
            self.assertEqual(report["metrics_counted"], report["expected_counted"])
        finally:
            self.assertEqual(d.terminate(), 0)

    @staticmethod
    def one_image_seconds(d):
        """The median time of one prediction of the sample on an idle daemon, after a warm-up."""
        body, ctype = multipart({"f": 500, "cx": 320, "cy": 240, "outputs": "depth"},
                                read_sample())
        times = []
        for _ in range(4):
            start = time.monotonic()
            status, _, data = d.request("POST", "/v1/predict", body, {"Content-Type": ctype})
            assert status == 200, data
            times.append(time.monotonic() - start)
        return sorted(times[1:])[1]

    def test_above_capacity_the_rest_get_503_or_504(self):
        d = Daemon("--queue-depth", "2", "--max-batch", "2", "--max-in-flight", "4")
        try:
            # 32 clients on one device wait about 32 single-image times each, so a deadline
            # of five of them must pass for some on any machine, while the first admitted
            # (a batch of two) are answered within it, with room for tests run beside it. A fixed deadline was not "above
            # capacity" on a fast host: all 304 answers came back within 1.7 s of 2 s.
            deadline_ms = max(1, round(5000 * self.one_image_seconds(d)))
            report = self.run_load(d, "--connections", "32", "--seconds", "8",
                                   "--deadline-ms", str(deadline_ms))
            self.assertGreater(report["statuses"].get("200", 0), 0)
            self.assertGreater(report["statuses"].get("503", 0) +
                               report["statuses"].get("504", 0), 0, report)
            self.assertNotIn("connection-error", report["statuses"])
        finally:
            self.assertEqual(d.terminate(), 0)



class Tls(unittest.TestCase):
    """HTTPS with a self-signed certificate the test makes (openssl)."""

    @classmethod
    def setUpClass(cls):
        os.makedirs(WORK_DIR, exist_ok=True)
        cls.cert = os.path.join(WORK_DIR, "tls-cert.pem")
        cls.key = os.path.join(WORK_DIR, "tls-key.pem")
        subprocess.run(["openssl", "req", "-x509", "-newkey", "rsa:2048", "-nodes", "-days", "2",
                        "-subj", "/CN=127.0.0.1", "-addext", "subjectAltName=IP:127.0.0.1",
                        "-keyout", cls.key, "-out", cls.cert], check=True, capture_output=True)

    def context(self):
        return ssl.create_default_context(cafile=self.cert)

    def test_https_serves_and_plain_http_is_refused(self):
        d = Daemon("--tls-certificate", self.cert, "--tls-key", self.key, tls=self.context())
        try:
            self.assertIn("listening on https://", d.log_text())
            form, ctype = multipart({"f": 500, "cx": 320, "cy": 240, "outputs": "depth"},
                                    read_sample())
            status, headers, body = d.request("POST", "/v1/predict", form,
                                              {"Content-Type": ctype})
            CONTRACT.check("POST", "/v1/predict", status, headers, body)
            self.assertEqual(status, 200, body)
            # Plain HTTP to the TLS port gets no HTTP answer, and the daemon carries on.
            s = socket.create_connection(("127.0.0.1", d.port), timeout=30)
            s.sendall(b"GET /v1/health/live HTTP/1.1\r\nHost: x\r\n\r\n")
            try:
                reply = s.recv(65536)
            except ConnectionResetError:
                reply = b""
            s.close()
            self.assertFalse(reply.startswith(b"HTTP/"), reply)
            self.assertEqual(d.request("GET", "/v1/health/ready")[0], 200)
            # camdepth-client over HTTPS, trusting the test's CA; without it, no connection.
            out = os.path.join(WORK_DIR, "tls-client")
            client = [os.environ["CAMDEPTH_CLIENT"], "predict", SAMPLE, "--f", "500", "--cx",
                      "320", "--cy", "240", "--outputs", "depth", "--out", out, "--server",
                      "https://127.0.0.1:%d" % d.port]
            p = subprocess.run(client + ["--ca-file", self.cert], capture_output=True,
                               text=True, timeout=300)
            self.assertEqual(p.returncode, 0, p.stdout + p.stderr)
            self.assertTrue(os.path.isfile(os.path.join(out, "sample", "depth.exr")))
            p = subprocess.run(client, capture_output=True, text=True, timeout=300)
            self.assertEqual(p.returncode, 3, p.stdout + p.stderr)
        finally:
            self.assertEqual(d.terminate(), 0)

    def test_a_key_that_does_not_match_is_a_configuration_error(self):
        other = os.path.join(WORK_DIR, "tls-other-key.pem")
        subprocess.run(["openssl", "genrsa", "-out", other, "2048"], check=True,
                       capture_output=True)
        for flags, message in [(["--tls-certificate", self.cert, "--tls-key", other],
                                "mismatch"),
                               (["--tls-certificate", self.cert], "go together"),
                               (["--tls-certificate", self.cert, "--tls-key",
                                 os.path.join(WORK_DIR, "missing.pem")], "tls_key")]:
            p = subprocess.run([CAMDEPTHD, "--listen", "127.0.0.1:0", "--model", MODEL, *flags],
                               capture_output=True, text=True, timeout=120)
            self.assertEqual(p.returncode, 2, p.stderr)
            self.assertIn(message, p.stderr)


if __name__ == "__main__":
    unittest.main(verbosity=2)
