"""camdepthd when its OpenCL device fails: failures injected through the engine's test hook
(CAMDEPTH_INJECT_FAULTS, engine/faults.h) into the real daemon. The affected requests get
problem bodies, the worker recovers or its engine is rebuilt, the daemon stays up, and
/v1/health/ready tells the truth throughout. Run by ctest (tests/CMakeLists.txt)."""
import json
import os
import re
import signal
import subprocess
import sys
import time
import unittest

from daemon import (CACHE_DIR, CAMDEPTHD, MODEL, SAMPLE, SOURCE_DIR, Contract, Daemon,
                    multipart)

CONTRACT = Contract()


def read_sample():
    with open(SAMPLE, "rb") as f:
        return f.read()


class DeviceFaults(unittest.TestCase):
    def predict(self, d):
        body, ctype = multipart({"f": 500, "cx": 320, "cy": 240, "outputs": "depth"},
                                read_sample())
        status, headers, data = d.request("POST", "/v1/predict", body, {"Content-Type": ctype})
        CONTRACT.check("POST", "/v1/predict", status, headers, data)
        return status, headers, json.loads(data)

    def assert_device_error(self, answer):
        status, headers, problem = answer
        self.assertEqual(status, 503, problem)
        self.assertEqual(problem["type"], "urn:camdepth:problem:device-error")
        self.assertIn("injected fault", problem["detail"])
        self.assertGreaterEqual(int(headers["retry-after"]), 1)

    def test_a_failing_kernel_build_stops_the_start(self):
        p = subprocess.run([CAMDEPTHD, "--listen", "127.0.0.1:0", "--cache-dir", CACHE_DIR,
                            "--model", MODEL], capture_output=True, text=True, timeout=300,
                           env={"CAMDEPTH_INJECT_FAULTS": "build@1"})
        self.assertEqual(p.returncode, 1, p.stderr)
        self.assertIn("injected fault build@1", p.stderr)

    def test_a_failed_enqueue_or_allocation_fails_one_request(self):
        # Runs: 1 the warm-up, 2 the first request, 3 the second (fails), 4 the probe after
        # it, 5 the third (fails), 6 its probe, 7 the fourth.
        d = Daemon(env={"CAMDEPTH_INJECT_FAULTS": "enqueue@3,oom@5"})
        try:
            self.assertEqual(self.predict(d)[0], 200)
            self.assert_device_error(self.predict(d))
            self.assertEqual(d.request("GET", "/v1/health/ready")[0], 200)
            self.assert_device_error(self.predict(d))
            self.assertEqual(d.request("GET", "/v1/health/ready")[0], 200)
            self.assertEqual(self.predict(d)[0], 200)
            self.assertNotIn("rebuilding", d.log_text())  # the probes passed
        finally:
            self.assertEqual(d.terminate(), 0)

    def test_a_lost_device_is_rebuilt_and_readiness_tells_the_truth(self):
        # The device is lost at the second request; the first rebuild fails too (build@2), the
        # second works (creation 3).
        d = Daemon(env={"CAMDEPTH_INJECT_FAULTS": "lost@3,build@2"})
        try:
            self.assertEqual(self.predict(d)[0], 200)
            self.assert_device_error(self.predict(d))
            seen, refused = [], None
            deadline = time.time() + 120
            while time.time() < deadline:
                status = d.request("GET", "/v1/health/ready")[0]
                if not seen or seen[-1] != status:
                    seen.append(status)
                if status == 503 and refused is None:
                    refused = self.predict(d)  # no worker: refused at once, not queued
                if status == 200 and 503 in seen:
                    break
                time.sleep(0.05)
            self.assertIn(503, seen, "readiness never showed the lost device")
            self.assertEqual(seen[-1], 200, seen)
            if refused is not None:
                self.assertEqual(refused[0], 503, refused)
                self.assertIn("being rebuilt", refused[2]["detail"])
            self.assertEqual(self.predict(d)[0], 200)
            log = d.log_text()
            self.assertIn("rebuilding its engine", log)
            self.assertIn("rebuilding failed", log)
            self.assertIn("back in service", log)
        finally:
            self.assertEqual(d.terminate(), 0)



class Kill(unittest.TestCase):
    def test_kill_9_under_load_gives_connection_errors_never_wrong_answers(self):
        d = Daemon()
        tool = os.path.join(SOURCE_DIR, "tools", "reliability", "load.py")
        load = subprocess.Popen([sys.executable, tool, "--port", str(d.port), "--connections",
                                 "8", "--seconds", "12", "--daemon-may-die"],
                                stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        time.sleep(5)
        os.kill(d.proc.pid, signal.SIGKILL)
        out, err = load.communicate(timeout=120)
        d.kill()
        self.assertEqual(load.returncode, 0, out + err)  # no answer was another request's
        report = json.loads(out)
        self.assertGreater(report["statuses"].get("200", 0), 0, report)
        self.assertGreater(report["statuses"].get("connection-error", 0), 0, report)
        self.assertEqual(report["failure_count"], 0, report)

    def test_the_unit_restarts_a_killed_daemon_but_not_a_bad_config(self):
        # systemd's Restart=on-failure restarts after a signal or a non-zero exit; exit 2 (bad
        # configuration) is kept from restarting, exit 0 (a clean stop) does not restart.
        with open(os.path.join(SOURCE_DIR, "deploy", "camdepthd.service.in")) as f:
            unit = f.read()
        self.assertRegex(unit, r"(?m)^Restart=on-failure$")
        self.assertRegex(unit, r"(?m)^RestartPreventExitStatus=2$")
        self.assertRegex(unit, r"(?m)^RestartSec=\d+$")
        d = Daemon()
        self.assertEqual(d.terminate(), 0)  # SIGTERM: exit 0, so no restart


if __name__ == "__main__":
    unittest.main(verbosity=2)
