"""Helpers of the camdepthd integration tests: the real daemon as a subprocess, raw HTTP
requests, PNG and EXR headers, and responses checked against proto/openapi.yaml."""
import http.client
import json
import os
import re
import signal
import struct
import subprocess
import tempfile
import time
import uuid
import warnings
import zlib

import jsonschema
import yaml

CAMDEPTHD = os.environ["CAMDEPTHD"]
SOURCE_DIR = os.environ["SOURCE_DIR"]
WORK_DIR = os.environ["WORK_DIR"]
MODEL = os.environ["SHIPPED_MODEL"]
MODEL_ID = os.environ["SHIPPED_MODEL_ID"]
SAMPLE = os.path.join(SOURCE_DIR, "tools", "data", "sample.png")
CACHE_DIR = os.environ.get("KERNEL_CACHE", os.path.join(WORK_DIR, "kernel-cache"))


def request(port, method, path, body=None, headers=None, timeout=120, tls=None):
    """One request to 127.0.0.1:port (HTTPS with the ssl.SSLContext tls): (status, headers with
    lower-case names, body bytes)."""
    c = (http.client.HTTPSConnection("127.0.0.1", port, timeout=timeout, context=tls) if tls else
         http.client.HTTPConnection("127.0.0.1", port, timeout=timeout))
    try:
        c.request(method, path, body=body, headers=headers or {})
        r = c.getresponse()
        return r.status, {k.lower(): v for k, v in r.getheaders()}, r.read()
    finally:
        c.close()


class Daemon:
    """camdepthd on a free port of 127.0.0.1, with the shipped model (model=None: the
    binary's own default). tls: an ssl.SSLContext to speak HTTPS with (the daemon's flags
    name its certificate and key)."""

    def __init__(self, *flags, env=None, binary=None, model=MODEL, tls=None):
        self.tls = tls
        os.makedirs(WORK_DIR, exist_ok=True)
        self.log_path = tempfile.mktemp(prefix="camdepthd-", suffix=".log", dir=WORK_DIR)
        self.log = open(self.log_path, "wb")
        cmd = [binary or CAMDEPTHD, "--listen", "127.0.0.1:0", "--cache-dir", CACHE_DIR, *flags]
        if model:
            cmd += ["--model", model]
        self.proc = subprocess.Popen(cmd, stdout=self.log, stderr=self.log,
                                     env=dict(os.environ, **(env or {})))
        self.port = self._wait_for(r"listening on https?://127\.0\.0\.1:(\d+)", 60)
        deadline = time.time() + 300
        while self.request("GET", "/v1/health/ready")[0] != 200:
            if time.time() > deadline or self.proc.poll() is not None:
                raise RuntimeError("camdepthd did not get ready:\n" + self.log_text())
            time.sleep(0.1)

    def _wait_for(self, pattern, timeout):
        deadline = time.time() + timeout
        while time.time() < deadline:
            m = re.search(pattern, self.log_text())
            if m:
                return int(m.group(1))
            if self.proc.poll() is not None:
                break
            time.sleep(0.05)
        raise RuntimeError("camdepthd did not start:\n" + self.log_text())

    def log_text(self):
        with open(self.log_path, "rb") as f:
            return f.read().decode(errors="replace")

    def request(self, method, path, body=None, headers=None, timeout=120):
        """(status, headers with lower-case names, body bytes)."""
        return request(self.port, method, path, body, headers, timeout, self.tls)

    def terminate(self, timeout=60):
        self.proc.send_signal(signal.SIGTERM)
        code = self.proc.wait(timeout)
        self.log.close()
        return code

    def kill(self):
        if self.proc.poll() is None:
            self.proc.kill()
            self.proc.wait()
        self.log.close()


def multipart(fields, image=None, image_name="image.png"):
    """A multipart/form-data body: (body, content type)."""
    boundary = uuid.uuid4().hex
    out = b""
    for name, value in fields.items():
        out += (f"--{boundary}\r\nContent-Disposition: form-data; name=\"{name}\"\r\n\r\n"
                f"{value}\r\n").encode()
    if image is not None:
        out += (f"--{boundary}\r\nContent-Disposition: form-data; name=\"image\"; "
                f"filename=\"{image_name}\"\r\nContent-Type: application/octet-stream\r\n\r\n"
                ).encode() + image + b"\r\n"
    out += f"--{boundary}--\r\n".encode()
    return out, f"multipart/form-data; boundary={boundary}"


def png_rgb(width, height, seed=0):
    """An 8-bit RGB PNG with a pattern that depends on seed."""
    rows = b""
    for y in range(height):
        row = bytearray([0])
        for x in range(width):
            row += bytes(((x * 7 + seed * 31) % 256, (y * 5 + seed * 17) % 256,
                          ((x + y) * 3 + seed * 11) % 256))
        rows += bytes(row)

    def chunk(kind, data):
        return (struct.pack(">I", len(data)) + kind + data +
                struct.pack(">I", zlib.crc32(kind + data) & 0xFFFFFFFF))
    ihdr = struct.pack(">IIBBBBB", width, height, 8, 2, 0, 0, 0)
    return (b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", ihdr) + chunk(b"IDAT", zlib.compress(rows)) +
            chunk(b"IEND", b""))


def png_with_declared_size(width, height):
    """A PNG whose header claims width x height but holds one row of data."""
    good = png_rgb(2, 1)
    ihdr = struct.pack(">IIBBBBB", width, height, 8, 2, 0, 0, 0)
    crc = struct.pack(">I", zlib.crc32(b"IHDR" + ihdr) & 0xFFFFFFFF)
    return good[:16] + ihdr + crc + good[33:]


def png_info(data):
    """(width, height, bit depth, colour type) of a PNG."""
    assert data[:8] == b"\x89PNG\r\n\x1a\n", "not a PNG"
    w, h, depth, colour = struct.unpack(">IIBB", data[16:26])
    return w, h, depth, colour


def exr_info(data):
    """(width, height, channel names) from an OpenEXR header."""
    assert data[:4] == b"\x76\x2f\x31\x01", "not an EXR"
    at, size, channels = 8, None, []
    while data[at] != 0:
        name_end = data.index(b"\0", at)
        name = data[at:name_end].decode()
        type_end = data.index(b"\0", name_end + 1)
        (length,) = struct.unpack("<i", data[type_end + 1:type_end + 5])
        value = data[type_end + 5:type_end + 5 + length]
        if name == "dataWindow":
            x0, y0, x1, y1 = struct.unpack("<iiii", value)
            size = (x1 - x0 + 1, y1 - y0 + 1)
        if name == "channels":
            channels = [c.decode() for c in value.split(b"\0") if c and c.isalpha()]
        at = type_end + 5 + length
    return size[0], size[1], channels


def ply_vertices(data):
    header_end = data.index(b"end_header\n") + len(b"end_header\n")
    header = data[:header_end].decode()
    count = int(re.search(r"element vertex (\d+)", header).group(1))
    assert len(data) - header_end == count * 15, "PLY body size does not match its header"
    return count


class Contract:
    """Checks responses against proto/openapi.yaml."""

    def __init__(self):
        with open(os.path.join(SOURCE_DIR, "proto", "openapi.yaml")) as f:
            self.spec = yaml.safe_load(f)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", DeprecationWarning)
            self.resolver = jsonschema.RefResolver.from_schema(self.spec)

    def deref(self, node):
        while isinstance(node, dict) and "$ref" in node:
            target = self.spec
            for part in node["$ref"].lstrip("#/").split("/"):
                target = target[part]
            node = target
        return node

    def check(self, method, path, status, headers, body):
        op = self.spec["paths"][path][method.lower()]
        declared = op["responses"]
        assert str(status) in declared, f"{method} {path}: status {status} is not in the contract"
        response = self.deref(declared[str(status)])
        media = headers.get("content-type", "").split(";")[0].strip()
        assert media in response["content"], (
            f"{method} {path} {status}: content type {media} is not in the contract")
        for name in response.get("headers", {}):
            assert name.lower() in headers, f"{method} {path} {status}: header {name} missing"
        if media.endswith("json"):
            schema = response["content"][media]["schema"]
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", DeprecationWarning)
                jsonschema.Draft202012Validator(schema, resolver=self.resolver).validate(
                    json.loads(body))
        return json.loads(body) if media.endswith("json") else body

    def check_document(self):
        """Every schema is a valid JSON Schema and every $ref resolves."""
        for name, schema in self.spec["components"]["schemas"].items():
            jsonschema.Draft202012Validator.check_schema(schema)

        def walk(node):
            if isinstance(node, dict):
                if "$ref" in node:
                    self.deref(node)
                for v in node.values():
                    walk(v)
            elif isinstance(node, list):
                for v in node:
                    walk(v)
        walk(self.spec)
        for path, ops in self.spec["paths"].items():
            for method, op in ops.items():
                assert op.get("responses"), f"{method} {path} declares no responses"
