#!/usr/bin/env python3
"""Load on a running camdepthd over loopback, bounded in requests and in time: C connections
send predictions of K distinct images (each its own size and pattern) as fast as they are
answered. Every answer is checked: 200 must carry the request's own X-Request-Id and the depth
map of its own image (against a reference taken alone before the load), 503 must carry
Retry-After, 504 is a deadline passing; anything else, or a connection error, is a failure.
Reports throughput, p50/p99 latency and the status counts as JSON, checks that /metrics
counted every request, and with --pid samples the daemon's RSS, threads and descriptors (a
soak: RSS drift after the warm-up). Exit 0 when every answer was right.

  tools/reliability/load.py --port 8080 --connections 16 --seconds 30
  tools/reliability/load.py --port 8080 --connections 8 --seconds 600 --pid $(pidof camdepthd)
"""
import argparse
import array
import http.client
import json
import os
import re
import struct
import sys
import threading
import time
import uuid
import zlib

SIZES = [(320, 240), (256, 192), (200, 150), (160, 120), (384, 288), (224, 168), (288, 216),
         (352, 264)]


def png_image(width, height, seed):
    """An 8-bit RGB PNG whose pattern and size tell it from the others."""
    raw = bytearray()
    for y in range(height):
        raw.append(0)
        raw.extend(bytes(v % 256 for x in range(width)
                         for v in (x * (3 + seed) + y, y * (5 + seed), (x ^ y) + 40 * seed)))

    def chunk(kind, data):
        body = kind + data
        return struct.pack(">I", len(data)) + body + struct.pack(">I", zlib.crc32(body))
    return (b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", width, height, 8, 2,
                                                             0, 0, 0)) +
            chunk(b"IDAT", zlib.compress(bytes(raw), 6)) + chunk(b"IEND", b""))


def exr_floats(data):
    """(width, height, values) of a one-channel uncompressed float32 scanline EXR."""
    at, window = 8, None
    while data[at] != 0:
        name_end = data.index(b"\0", at)
        type_end = data.index(b"\0", name_end + 1)
        (length,) = struct.unpack("<i", data[type_end + 1:type_end + 5])
        if data[at:name_end] == b"dataWindow":
            window = struct.unpack("<iiii", data[type_end + 5:type_end + 21])
        at = type_end + 5 + length
    width, height = window[2] - window[0] + 1, window[3] - window[1] + 1
    at += 1 + 8 * height  # the header's end, then the offset table
    values = array.array("f")
    for _ in range(height):
        (size,) = struct.unpack("<i", data[at + 4:at + 8])
        values.frombytes(data[at + 8:at + 8 + size])
        at += 8 + size
    return width, height, values


def form(image, width, height):
    boundary = uuid.uuid4().hex
    fields = {"f": "%g" % (0.8 * width), "cx": "%g" % (width / 2), "cy": "%g" % (height / 2),
              "outputs": "depth", "format": "exr"}
    body = b"".join(b"--%s\r\nContent-Disposition: form-data; name=\"%s\"\r\n\r\n%s\r\n" %
                    (boundary.encode(), k.encode(), v.encode()) for k, v in fields.items())
    body += (b"--%s\r\nContent-Disposition: form-data; name=\"image\"; filename=\"i.png\"\r\n"
             b"Content-Type: image/png\r\n\r\n" % boundary.encode()) + image + b"\r\n"
    body += b"--%s--\r\n" % boundary.encode()
    return body, "multipart/form-data; boundary=" + boundary


def same_map(a, b):
    """Equal within float noise (a batch and a lone run may round differently); no depth
    (+inf) in the same places."""
    if a[:2] != b[:2]:
        return False
    for x, y in zip(a[2][::97], b[2][::97]):
        if (x == float("inf")) != (y == float("inf")):
            return False
        if x != float("inf") and abs(x - y) > 1e-3 * max(1.0, abs(y)):
            return False
    return True


def process_state(pid):
    fields = {}
    with open("/proc/%d/status" % pid) as f:
        for line in f:
            key, _, value = line.partition(":")
            fields[key] = value.split()
    return {"t": time.time(), "rss_mb": int(fields["VmRSS"][0]) / 1024,
            "threads": int(fields["Threads"][0]), "fds": len(os.listdir("/proc/%d/fd" % pid))}


def predict_count(port):
    c = http.client.HTTPConnection("127.0.0.1", port, timeout=60)
    c.request("GET", "/metrics")
    text = c.getresponse().read().decode()
    c.close()
    return sum(int(n) for n in re.findall(
        r'^camdepth_http_requests_total\{endpoint="predict",status="\d+"\} (\d+)$', text, re.M))


class Load:
    def __init__(self, args, images):
        self.args, self.images = args, images
        self.lock = threading.Lock()
        self.sent = 0
        self.latencies, self.statuses, self.failures = [], {}, []
        self.connection_errors = []
        self.end = time.time() + args.seconds

    def take(self):
        with self.lock:
            if self.sent >= self.args.requests or time.time() >= self.end:
                return None
            self.sent += 1
            return self.sent - 1

    def record(self, status, seconds, failure=None):
        with self.lock:
            self.statuses[str(status)] = self.statuses.get(str(status), 0) + 1
            if status == 200:
                self.latencies.append(seconds)
            if failure:
                self.failures.append(failure)

    def worker(self):
        conn = None
        while True:
            n = self.take()
            if n is None:
                break
            image = self.images[n % len(self.images)]
            request_id = "load-%d" % n
            start = time.time()
            try:
                if conn is None:
                    conn = http.client.HTTPConnection("127.0.0.1", self.args.port, timeout=120)
                conn.request("POST", "/v1/predict", body=image["form"], headers={
                    "Content-Type": image["type"], "Accept": "image/x-exr",
                    "X-Request-Id": request_id, "X-Deadline-Ms": str(self.args.deadline_ms)})
                r = conn.getresponse()
                data = r.read()
                headers = {k.lower(): v for k, v in r.getheaders()}
                if headers.get("connection", "").lower() == "close":
                    conn.close()
                    conn = None
            except (OSError, http.client.HTTPException) as e:
                # A failure of the run unless the daemon is meant to die (--daemon-may-die).
                self.record("connection-error", 0)
                self.connection_errors.append("%s: %s" % (request_id, e))
                if conn:
                    conn.close()
                conn = None
                time.sleep(0.05)  # a dead daemon refuses at once: no busy loop
                continue
            seconds = time.time() - start
            failure = None
            if headers.get("x-request-id") != request_id:
                failure = "%s: answered as %s" % (request_id, headers.get("x-request-id"))
            elif r.status == 200 and not same_map(exr_floats(data), image["reference"]):
                failure = "%s: the depth of another image (%dx%d sent)" % (
                    request_id, image["width"], image["height"])
            elif r.status == 503 and "retry-after" not in headers:
                failure = "%s: 503 without Retry-After" % request_id
            elif r.status not in (200, 503, 504):
                failure = "%s: status %d: %s" % (request_id, r.status, data[:200])
            self.record(r.status, seconds, failure)
        if conn:
            conn.close()


def percentile(values, p):
    values = sorted(values)
    return values[min(len(values) - 1, int(p / 100 * len(values)))] if values else None


def soak_report(samples, warm_up_s):
    start = samples[0]["t"]
    warm = [s for s in samples if s["t"] - start >= warm_up_s] or samples[-1:]
    return {"samples": len(samples), "rss_mb_after_warm_up": round(warm[0]["rss_mb"], 1),
            "rss_mb_end": round(samples[-1]["rss_mb"], 1),
            "rss_drift_percent": round(100 * (samples[-1]["rss_mb"] / warm[0]["rss_mb"] - 1), 2),
            "rss_mb_max": round(max(s["rss_mb"] for s in warm), 1),
            "threads": [min(s["threads"] for s in warm), max(s["threads"] for s in warm)],
            "fds": [min(s["fds"] for s in warm), max(s["fds"] for s in warm)]}


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--port", type=int, required=True)
    ap.add_argument("--connections", type=int, default=16)
    ap.add_argument("--requests", type=int, default=1000000, help="at most this many")
    ap.add_argument("--seconds", type=float, default=30, help="at most this long")
    ap.add_argument("--images", type=int, default=len(SIZES))
    ap.add_argument("--deadline-ms", type=int, default=30000)
    ap.add_argument("--pid", type=int, help="camdepthd's process id: sample its resources")
    ap.add_argument("--sample-every", type=float, default=10)
    ap.add_argument("--warm-up", type=float, default=60, help="seconds before RSS drift counts")
    ap.add_argument("--daemon-may-die", action="store_true",
                    help="the daemon is killed during the run: connection errors are expected "
                         "(wrong answers still fail the run) and /metrics is not read after")
    args = ap.parse_args()

    images = []
    before = predict_count(args.port)
    for i in range(args.images):
        w, h = SIZES[i % len(SIZES)]
        body, ctype = form(png_image(w, h, i), w, h)
        c = http.client.HTTPConnection("127.0.0.1", args.port, timeout=120)
        c.request("POST", "/v1/predict", body=body,
                  headers={"Content-Type": ctype, "Accept": "image/x-exr"})
        r = c.getresponse()
        data = r.read()
        c.close()
        if r.status != 200:
            sys.exit("the reference prediction of image %d got %d: %s" % (i, r.status, data[:300]))
        images.append({"form": body, "type": ctype, "width": w, "height": h,
                       "reference": exr_floats(data)})

    load = Load(args, images)
    samples, stop = [], threading.Event()

    def sample():
        while True:
            samples.append(process_state(args.pid))
            if stop.wait(args.sample_every):
                break
    sampler = threading.Thread(target=sample) if args.pid else None
    if sampler:
        sampler.start()
    start = time.time()
    workers = [threading.Thread(target=load.worker) for _ in range(args.connections)]
    for t in workers:
        t.start()
    for t in workers:
        t.join()
    elapsed = time.time() - start
    if sampler:
        stop.set()
        sampler.join()
        samples.append(process_state(args.pid))

    counted = None if args.daemon_may_die else predict_count(args.port) - before
    answered = sum(load.statuses.values())
    report = {
        "connections": args.connections, "sent": load.sent, "seconds": round(elapsed, 1),
        "statuses": load.statuses, "ok_per_s": round(load.statuses.get("200", 0) / elapsed, 2),
        "p50_s": percentile(load.latencies, 50), "p99_s": percentile(load.latencies, 99),
        "metrics_counted": counted, "expected_counted": answered + len(images)
        - load.statuses.get("connection-error", 0),
        "failures": load.failures[:20], "failure_count": len(load.failures),
        "connection_errors": load.connection_errors[:5]}
    for key in ("p50_s", "p99_s"):
        if report[key] is not None:
            report[key] = round(report[key], 3)
    if samples:
        report["soak"] = soak_report(samples, args.warm_up)
    print(json.dumps(report))
    errors = load.statuses.get("connection-error", 0)
    good = not load.failures and answered == load.sent
    if not args.daemon_may_die:
        good = good and not errors and counted == report["expected_counted"]
    return 0 if good else 1


if __name__ == "__main__":
    sys.exit(main())
