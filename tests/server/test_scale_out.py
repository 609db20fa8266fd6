"""Scale-out behind a real load balancer: two camdepthd in the upstream pool of
deploy/nginx/camdepth.conf, run by Debian's nginx on loopback; requests go through nginx while one
daemon is killed mid-run, and every request still gets the answer a daemon gives directly (an
answer the killed daemon was writing is cut off; the client asks again, as camdepth::Client does).
Also checks deploy/kubernetes/camdepth.yaml against the daemon's endpoints, port and limits."""
import http.client
import json
import os
import re
import shutil
import signal
import socket
import subprocess
import threading
import time
import unittest

import yaml

from daemon import SOURCE_DIR, WORK_DIR, Contract, Daemon, multipart, png_rgb, request

CONTRACT = Contract()
NGINX = shutil.which("nginx") or "/usr/sbin/nginx"
REQUESTS, CLIENTS, KILL_AFTER = 48, 4, 12


def free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def nginx_site(listen_port, upstream_ports):
    """The shipped site file, listening on listen_port, its pool the given daemons (each with
    the shipped server parameters)."""
    with open(os.path.join(SOURCE_DIR, "deploy", "nginx", "camdepth.conf")) as f:
        text = f.read()
    servers = re.findall(r"(?m)^( +server )127\.0\.0\.1:\d+( .*;)\n", text)
    assert len(servers) >= 2, "the shipped pool has fewer than two servers"
    indent, params = servers[0]
    text = re.sub(r"(?m)^ +server 127\.0\.0\.1:\d+ .*;\n", "", text)
    pool = "".join(f"{indent}127.0.0.1:{p}{params}\n" for p in upstream_ports)
    text = text.replace("    least_conn;\n", "    least_conn;\n" + pool, 1)
    assert "listen 8080;" in text
    return text.replace("listen 8080;", f"listen 127.0.0.1:{listen_port};")


class Nginx:
    """nginx in the foreground with its files under work."""

    def __init__(self, work, site):
        shutil.rmtree(work, ignore_errors=True)
        os.makedirs(work)
        with open(os.path.join(work, "camdepth.conf"), "w") as f:
            f.write(site)
        user = "user root;\n" if os.geteuid() == 0 else ""  # workers may read work as root
        temp = "".join(f"{kind}_temp_path {work}/{kind};\n"
                       for kind in ["client_body", "proxy", "fastcgi", "uwsgi", "scgi"])
        conf = os.path.join(work, "nginx.conf")
        with open(conf, "w") as f:
            f.write(f"{user}worker_processes 1;\npid {work}/nginx.pid;\n"
                    f"error_log {work}/error.log info;\nevents {{ worker_connections 256; }}\n"
                    f"http {{\naccess_log {work}/access.log;\n{temp}"
                    f"include {work}/camdepth.conf;\n}}\n")
        self.work = work
        self.proc = subprocess.Popen([NGINX, "-p", work, "-c", conf, "-e", f"{work}/error.log",
                                      "-g", "daemon off;"], stderr=subprocess.PIPE)

    def error_log(self):
        path = os.path.join(self.work, "error.log")
        if not os.path.exists(path):
            return ""
        with open(path, errors="replace") as f:
            return f.read()

    def stop(self):
        self.proc.send_signal(signal.SIGQUIT)  # graceful: finish the connections, then exit
        code = self.proc.wait(30)
        self.proc.stderr.close()
        return code


def predict_answer(port, body, headers):
    """POST /v1/predict to port, as the shipped client sends it: (status, headers, data, cuts),
    where cuts counts the answers that came with their headers and stopped before their end
    and were asked again. A daemon killed while writing an answer leaves nginx half of it;
    nginx has relayed the headers and cannot send the request elsewhere, so the client does
    (camdepth::Client retries such an answer; a prediction has no side effects)."""
    try:
        return (*request(port, "POST", "/v1/predict", body, headers), 0)
    except http.client.IncompleteRead:
        return (*request(port, "POST", "/v1/predict", body, headers), 1)


def predict_body(seed):
    return multipart({"f": 150, "cx": 80, "cy": 60, "outputs": "inverse_depth", "format": "png"},
                     png_rgb(160, 120, seed=seed))


@unittest.skipUnless(os.path.exists(NGINX), "Debian's nginx is not installed "
                     "(tools/install-deps.sh installs it)")
class FailOver(unittest.TestCase):

    def test_every_request_is_answered_when_a_daemon_dies(self):
        # One image per request shape, one at a time per daemon: the daemons' answers are then
        # byte for byte the same, whichever of them answers.
        a = Daemon("--max-batch", "1")
        b = Daemon("--max-batch", "1")
        port = free_port()
        lb = Nginx(os.path.join(WORK_DIR, "nginx"), nginx_site(port, [a.port, b.port]))
        try:
            deadline = time.time() + 30
            while True:
                try:
                    if request(port, "GET", "/v1/health/ready")[0] == 200:
                        break
                except OSError:
                    pass
                if lb.proc.poll() is not None or time.time() > deadline:
                    self.fail("nginx did not start:\n" + lb.proc.stderr.read().decode() +
                              lb.error_log())
                time.sleep(0.1)

            seeds = list(range(4))
            expected = {}
            for seed in seeds:
                body, ctype = predict_body(seed)
                s, _, data = a.request("POST", "/v1/predict", body, {"Content-Type": ctype})
                self.assertEqual(s, 200, data)
                expected[seed] = json.loads(data)["outputs"]["inverse_depth"]["data"]

            answers, cuts, lock, done = [], [], threading.Lock(), threading.Event()
            next_index = iter(range(REQUESTS))

            def client():
                while True:
                    with lock:
                        i = next(next_index, None)
                    if i is None:
                        return
                    seed = seeds[i % len(seeds)]
                    body, ctype = predict_body(seed)
                    try:
                        s, h, data, cut = predict_answer(
                            port, body, {"Content-Type": ctype, "X-Request-Id": f"r{i}"})
                    except (OSError, http.client.HTTPException) as e:
                        s, h, data, cut = 0, {}, repr(e).encode(), 0
                    with lock:
                        answers.append((i, seed, s, h, data))
                        cuts.append(cut)
                        if len(answers) >= KILL_AFTER:
                            done.set()

            threads = [threading.Thread(target=client) for _ in range(CLIENTS)]
            for t in threads:
                t.start()
            done.wait(300)
            b.proc.send_signal(signal.SIGKILL)  # mid-run, with requests in flight
            for t in threads:
                t.join(300)
            b.proc.wait(30)
            b.log.close()

            self.assertEqual(len(answers), REQUESTS)
            # Only answers the killed daemon was writing at the kill can be cut: one at a time
            # per connection nginx holds to it, at most one per client. The rest nginx sent on.
            self.assertLessEqual(sum(cuts), CLIENTS)
            for i, seed, s, h, data in answers:
                self.assertEqual(s, 200, f"request {i}: {data[:300]!r}\n{lb.error_log()[-2000:]}")
                CONTRACT.check("POST", "/v1/predict", s, h, data)
                self.assertEqual(h.get("x-request-id"), f"r{i}")
                got = json.loads(data)["outputs"]["inverse_depth"]
                self.assertEqual(got["data"], expected[seed], f"request {i} got another map")
            # Both daemons answered before the kill: the pool balanced the load.
            for d in (a, b):
                self.assertIn("/v1/predict", d.log_text())
            self.assertGreater(b.log_text().count("/v1/predict"), 0)
            # nginx saw the killed daemon fail (requests in flight on it, or sent to it after)
            # and sent those requests to the other: that is what every 200 above went through.
            self.assertIn(f"upstream: \"http://127.0.0.1:{b.port}/v1/predict\"", lb.error_log())
            # After the kill the pool still answers, from the daemon that is left.
            s, _, _ = request(port, "GET", "/v1/health/ready")
            self.assertEqual(s, 200)
        finally:
            stopped = lb.stop(), a.terminate()
            b.kill()
        self.assertEqual(stopped, (0, 0), a.log_text())


class Manifests(unittest.TestCase):
    """deploy/kubernetes/camdepth.yaml agrees with the daemon it runs."""

    @classmethod
    def setUpClass(cls):
        with open(os.path.join(SOURCE_DIR, "deploy", "kubernetes", "camdepth.yaml")) as f:
            cls.docs = {d["kind"]: d for d in yaml.safe_load_all(f)}

    def test_probes_ports_and_limits(self):
        deployment = self.docs["Deployment"]
        pod = deployment["spec"]["template"]
        (container,) = pod["spec"]["containers"]
        args = container["args"]
        listen = args[args.index("--listen") + 1]
        (port,) = container["ports"]
        self.assertEqual(int(listen.rsplit(":", 1)[1]), port["containerPort"])
        paths = CONTRACT.spec["paths"]
        for probe, path in [("startupProbe", "/v1/health/ready"),
                            ("readinessProbe", "/v1/health/ready"),
                            ("livenessProbe", "/v1/health/live")]:
            self.assertEqual(container[probe]["httpGet"]["path"], path)
            self.assertEqual(container[probe]["httpGet"]["port"], port["name"])
            self.assertIn(path, paths)
        for kind in ["requests", "limits"]:
            self.assertIn("cpu", container["resources"][kind])
            self.assertIn("memory", container["resources"][kind])
        # The grace period outlasts the daemon's drain: each queued request's deadline.
        flags = [a for i, a in enumerate(args) if "--config" not in args[max(i - 1, 0):i + 1]]
        config = subprocess.run([os.environ["CAMDEPTHD"], *flags, "--print-config"],
                                capture_output=True, text=True, check=True).stdout
        deadline_ms = int(re.search(r"(?m)^deadline_ms = (\d+)$", config).group(1))
        self.assertGreater(pod["spec"]["terminationGracePeriodSeconds"], deadline_ms / 1000)

    def test_the_service_and_the_autoscaler_reach_the_deployment(self):
        deployment, service, hpa = (self.docs[k] for k in
                                    ["Deployment", "Service", "HorizontalPodAutoscaler"])
        labels = deployment["spec"]["template"]["metadata"]["labels"]
        for key, value in service["spec"]["selector"].items():
            self.assertEqual(labels.get(key), value)
        self.assertEqual(deployment["spec"]["selector"]["matchLabels"], service["spec"]["selector"])
        self.assertEqual(service["spec"]["ports"][0]["targetPort"], "http")
        target = hpa["spec"]["scaleTargetRef"]
        self.assertEqual((target["kind"], target["name"]), ("Deployment",
                                                             deployment["metadata"]["name"]))
        (metric,) = hpa["spec"]["metrics"]
        self.assertEqual(metric["resource"]["name"], "cpu")
        self.assertLessEqual(hpa["spec"]["minReplicas"], hpa["spec"]["maxReplicas"])


if __name__ == "__main__":
    unittest.main(verbosity=2)
