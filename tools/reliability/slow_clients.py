#!/usr/bin/env python3
"""Slow-loris against a running camdepthd on loopback, bounded in time: opens N connections
that send a request line and then one header line a second, and while they are held measures
what a well-behaved client gets (readiness five times, one prediction of the sample) and the
daemon's threads, descriptors and RSS (from /proc). Stops by itself.

  tools/reliability/slow_clients.py --port 8080 --pid $(pidof camdepthd) --connections 1000
"""
import argparse
import json
import os
import socket
import subprocess
import sys
import threading
import time

from load import process_state  # tools/reliability/load.py, beside this file


def timed_get(port, path, timeout):
    start = time.time()
    s = socket.create_connection(("127.0.0.1", port), timeout=timeout)
    try:
        s.sendall(("GET %s HTTP/1.1\r\nHost: x\r\nConnection: close\r\n\r\n" % path).encode())
        data = b""
        while True:
            chunk = s.recv(65536)
            if not chunk:
                break
            data += chunk
        return int(data.split()[1]), time.time() - start
    except socket.timeout:
        return None, time.time() - start
    finally:
        s.close()


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--port", type=int, required=True)
    ap.add_argument("--pid", type=int, required=True, help="camdepthd's process id")
    ap.add_argument("--connections", type=int, default=1000)
    ap.add_argument("--timeout", type=float, default=60, help="seconds a good request may take")
    ap.add_argument("--image", default=os.path.join(os.path.dirname(__file__), "..", "data",
                                                     "sample.png"))
    args = ap.parse_args()

    result = {"connections": args.connections, "before": process_state(args.pid)}
    socks = []
    for _ in range(args.connections):
        s = socket.create_connection(("127.0.0.1", args.port), timeout=10)
        s.sendall(b"GET /v1/health/live HTTP/1.1\r\nHost: x\r\n")
        socks.append(s)
    stop = threading.Event()

    def trickle():
        while not stop.wait(1.0):
            for s in socks:
                try:
                    s.sendall(b"X-Slow: 1\r\n")
                except OSError:
                    pass
    trickler = threading.Thread(target=trickle)
    trickler.start()
    try:
        time.sleep(2)
        result["held"] = process_state(args.pid)
        answers = [timed_get(args.port, "/v1/health/ready", args.timeout) for _ in range(5)]
        result["ready"] = [{"status": s, "ms": round(t * 1000, 1)} for s, t in answers]
        start = time.time()
        curl = subprocess.run(
            ["curl", "-s", "-o", "/dev/null", "-w", "%{http_code}", "-m", str(args.timeout),
             "-F", "image=@" + args.image, "-F", "f=500", "-F", "cx=320", "-F", "cy=240",
             "http://127.0.0.1:%d/v1/predict" % args.port], capture_output=True, text=True)
        result["predict"] = {"status": curl.stdout or None, "s": round(time.time() - start, 3)}
    finally:
        stop.set()
        trickler.join()
        for s in socks:
            s.close()
    time.sleep(3)
    result["after"] = process_state(args.pid)
    print(json.dumps(result))
    good = all(a["status"] == 200 for a in result["ready"]) and result["predict"]["status"] == "200"
    return 0 if good else 1


if __name__ == "__main__":
    sys.exit(main())
