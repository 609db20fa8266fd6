"""The Open Inference Protocol (KServe v2) of camdepthd, with requests built as the protocol's
published examples build them (a JSON request with "id", "inputs" of name, shape, datatype and
data, and "outputs" by name; the same with the binary tensor data extension). Every response is
checked against proto/openapi.yaml, and the tensors against /v1/predict's maps."""
import base64
import json
import struct
import unittest
import zlib

from daemon import Contract, Daemon, multipart, png_rgb

CONTRACT = Contract()
INFER = "/v2/models/camdepth/infer"
W, H = 96, 72
K = [90.0, 92.0, 48.0, 36.0]  # fx, fy, cx, cy


def pixels(seed):
    """The RGB bytes of png_rgb(W, H, seed), row-major, as the UINT8 tensor [H,W,3]."""
    return bytes(((x * 7 + seed * 31) % 256, (y * 5 + seed * 17) % 256,
                  ((x + y) * 3 + seed * 11) % 256)[c]
                 for y in range(H) for x in range(W) for c in range(3))


def png16(data):
    """The values of a 16-bit grayscale PNG (the daemon's encoder: no interlace)."""
    pos, idat, width, height = 8, b"", 0, 0
    while pos < len(data):
        (length,), kind = struct.unpack(">I", data[pos:pos + 4]), data[pos + 4:pos + 8]
        body = data[pos + 8:pos + 8 + length]
        if kind == b"IHDR":
            width, height = struct.unpack(">II", body[:8])
            assert body[8:10] == b"\x10\x00", "not 16-bit grayscale"
        elif kind == b"IDAT":
            idat += body
        pos += 12 + length
    raw, stride, bpp = zlib.decompress(idat), width * 2, 2
    rows, previous = [], bytearray(stride)
    for y in range(height):
        kind, line = raw[y * (stride + 1)], bytearray(raw[y * (stride + 1) + 1:(y + 1) * (stride + 1)])
        for i in range(stride):
            a = line[i - bpp] if i >= bpp else 0
            b, c = previous[i], previous[i - bpp] if i >= bpp else 0
            if kind == 1:
                line[i] = (line[i] + a) & 255
            elif kind == 2:
                line[i] = (line[i] + b) & 255
            elif kind == 3:
                line[i] = (line[i] + (a + b) // 2) & 255
            elif kind == 4:
                p = a + b - c
                pa, pb, pc = abs(p - a), abs(p - b), abs(p - c)
                line[i] = (line[i] + (a if pa <= pb and pa <= pc else b if pb <= pc else c)) & 255
        rows.extend(struct.unpack(f">{width}H", bytes(line)))
        previous = line
    return rows


def f32(v):
    return struct.unpack("<f", struct.pack("<f", v))[0]


class OpenInference(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.d = Daemon("--max-batch", "2")

    @classmethod
    def tearDownClass(cls):
        assert cls.d.terminate() == 0, cls.d.log_text()

    def call(self, method, path, body=None, headers=None):
        status, h, data = self.d.request(method, path, body, headers)
        return status, h, CONTRACT.check(method, path, status, h, data)

    def infer_json(self, request):
        s, h, r = self.call("POST", INFER, json.dumps(request), {"Content-Type": "application/json"})
        return s, h, r

    def infer_binary(self, header, tensors):
        """A request with the binary extension: (status, JSON header of the answer, its tensors
        by name as bytes)."""
        text = json.dumps(header).encode()
        s, h, body = self.d.request("POST", INFER, text + tensors, {
            "Content-Type": "application/octet-stream",
            "Inference-Header-Content-Length": str(len(text))})
        CONTRACT.check("POST", INFER, s, h, body if h["content-type"].endswith("json") else b"")
        if h["content-type"] != "application/octet-stream":
            return s, json.loads(body), {}
        n = int(h["inference-header-content-length"])
        answer, rest, out = json.loads(body[:n]), body[n:], {}
        for o in answer["outputs"]:
            size = o["parameters"]["binary_data_size"]
            out[o["name"]], rest = rest[:size], rest[size:]
        self.assertEqual(rest, b"")
        return s, answer, out

    def test_metadata_and_health(self):
        s, _, r = self.call("GET", "/v2")
        self.assertEqual((s, r["name"]), (200, "camdepthd"))
        self.assertIn("binary_tensor_data", r["extensions"])
        for path in ["/v2/health/live", "/v2/health/ready", "/v2/models/camdepth/ready"]:
            s, h, body = self.call("GET", path)
            self.assertEqual((s, body), (200, b""), path)
        s, _, m = self.call("GET", "/v2/models/camdepth")
        self.assertEqual(s, 200)
        self.assertEqual({t["name"]: t["datatype"] for t in m["inputs"]},
                         {"image": "UINT8", "intrinsics": "FP32"})
        self.assertEqual([t["name"] for t in m["outputs"]], ["inverse_depth", "confidence", "normals"])
        _, _, v1 = self.call("GET", "/v1/model")
        self.assertEqual(m["versions"], [v1["version"]])
        # A model camdepth does not serve is not there.
        self.assertEqual(self.d.request("GET", "/v2/models/other")[0], 404)

    def test_json_request_as_the_protocol_example(self):
        s, _, r = self.infer_json({
            "id": "42",
            "inputs": [{"name": "image", "shape": [1, H, W, 3], "datatype": "UINT8",
                        "data": list(pixels(0))},
                       {"name": "intrinsics", "shape": [1, 4], "datatype": "FP32", "data": K}],
            "outputs": [{"name": "inverse_depth"}, {"name": "normals"}]})
        self.assertEqual(s, 200, r)
        self.assertEqual((r["id"], r["model_name"]), ("42", "camdepth"))
        inv, normals = r["outputs"]
        self.assertEqual((inv["name"], inv["shape"]), ("inverse_depth", [1, H, W]))
        self.assertEqual((normals["name"], normals["shape"]), ("normals", [1, H, W, 3]))
        self.assertEqual(len(inv["data"]), H * W)
        self.assertEqual(len(normals["data"]), H * W * 3)
        for i in range(0, H * W * 3, 3):
            n = normals["data"][i:i + 3]
            self.assertAlmostEqual(sum(v * v for v in n), 1.0, places=3)

        # The same image through /v1/predict: its 16-bit PNG holds inverse depth x 1000.
        body, ctype = multipart({"fx": K[0], "fy": K[1], "cx": K[2], "cy": K[3],
                                 "outputs": "inverse_depth", "format": "png"}, png_rgb(W, H, 0))
        s, _, v1 = self.call("POST", "/v1/predict", body, {"Content-Type": ctype})
        self.assertEqual(s, 200)
        reference = png16(base64.b64decode(v1["outputs"]["inverse_depth"]["data"]))
        worst = max(abs(a - b / 1000) for a, b in zip(inv["data"], reference))
        self.assertLess(worst, 0.0006)  # the PNG's 0.001 1/m steps

        # Binary: the same request with the binary tensor data extension, every output binary.
        image = pixels(0)
        s, answer, tensors = self.infer_binary({
            "inputs": [{"name": "image", "shape": [1, H, W, 3], "datatype": "UINT8",
                        "parameters": {"binary_data_size": len(image)}},
                       {"name": "intrinsics", "shape": [1, 4], "datatype": "FP32",
                        "parameters": {"binary_data_size": 16}}],
            "outputs": [{"name": "inverse_depth", "parameters": {"binary_data": True}},
                        {"name": "confidence", "parameters": {"binary_data": True}}]},
            image + struct.pack("<4f", *K))
        self.assertEqual(s, 200, answer)
        self.assertEqual([o["shape"] for o in answer["outputs"]], [[1, H, W], [1, H, W]])
        binary_inv = struct.unpack(f"<{H * W}f", tensors["inverse_depth"])
        self.assertEqual(list(binary_inv), [f32(v) for v in inv["data"]])
        confidence = struct.unpack(f"<{H * W}f", tensors["confidence"])
        self.assertTrue(all(0 <= c <= 1 for c in confidence))

    def test_encoded_images_as_bytes_and_a_batch(self):
        files = [png_rgb(W, H, seed) for seed in (0, 1)]
        # BYTES in binary: each element a 4-byte little-endian length and the file.
        elements = b"".join(struct.pack("<I", len(f)) + f for f in files)
        s, answer, tensors = self.infer_binary({
            "inputs": [{"name": "image", "shape": [2], "datatype": "BYTES",
                        "parameters": {"binary_data_size": len(elements)}},
                       {"name": "intrinsics", "shape": [2, 4], "datatype": "FP32",
                        "data": [K, K]}],
            "parameters": {"binary_data_output": True},
            "outputs": [{"name": "inverse_depth"}]}, elements)
        self.assertEqual(s, 200, answer)
        self.assertEqual(answer["outputs"][0]["shape"], [2, H, W])
        batch = struct.unpack(f"<{2 * H * W}f", tensors["inverse_depth"])
        # Each image alone, as UINT8 pixels in JSON, gives what its slice of the batch holds.
        for i, seed in enumerate((0, 1)):
            s, _, r = self.infer_json({
                "inputs": [{"name": "image", "shape": [1, H, W, 3], "datatype": "UINT8",
                            "data": list(pixels(seed))},
                           {"name": "intrinsics", "shape": [1, 4], "datatype": "FP32",
                            "data": K}],
                "outputs": [{"name": "inverse_depth"}]})
            self.assertEqual(s, 200, r)
            alone = r["outputs"][0]["data"]
            part = batch[i * H * W:(i + 1) * H * W]
            self.assertLess(max(abs(a - b) for a, b in zip(alone, part)), 1e-4 * max(alone))
        # BYTES in JSON: camdepth reads each string as base64.
        s, _, r = self.infer_json({
            "inputs": [{"name": "image", "shape": [1], "datatype": "BYTES",
                        "data": [base64.b64encode(files[1]).decode()]},
                       {"name": "intrinsics", "shape": [1, 4], "datatype": "FP32", "data": [K]}],
            "outputs": [{"name": "inverse_depth"}]})
        self.assertEqual(s, 200, r)
        self.assertEqual(r["outputs"][0]["shape"], [1, H, W])

    def test_bad_requests_get_the_protocols_error(self):
        image = {"name": "image", "shape": [1, 4, 4, 3], "datatype": "UINT8", "data": [0] * 48}
        k = {"name": "intrinsics", "shape": [1, 4], "datatype": "FP32", "data": [5, 5, 2, 2]}
        cases = [
            (400, {"inputs": [image]}, "intrinsics"),
            (400, {"inputs": [image, k], "outputs": [{"name": "depth_map"}]}, "depth_map"),
            (400, {"inputs": [dict(image, shape=[1, 4, 4]), k]}, "[N,H,W,3]"),
            (400, {"inputs": [dict(image, data=[0] * 47), k]}, "47 elements"),
            (400, {"inputs": [dict(image, data=[300] * 48), k]}, "300"),
            (400, {"inputs": [dict(image, datatype="FP32"), k]}, "UINT8"),
            (400, {"inputs": [image, dict(k, shape=[2, 4], data=[5, 5, 2, 2] * 2)]}, "rows"),
            (400, {"inputs": [dict(image, shape=[3, 4, 4, 3], data=[0] * 144),
                              dict(k, shape=[3, 4], data=[5, 5, 2, 2] * 3)]}, "max_batch"),
            (400, {"inputs": [image, k, dict(k, name="extra")]}, "extra"),
            (400, {"inputs": [image, k], "outputs": [{"name": "normals",
                                                      "parameters": {"binary_data": "yes"}}]},
             "protocol"),
            (422, {"inputs": [image, dict(k, data=[-5, 5, 2, 2])]}, "focal"),
        ]
        for status, request, says in cases:
            s, _, r = self.infer_json(request)
            self.assertEqual(s, status, (request, r))
            self.assertIn(says, r["error"], request)
        s, _, r = self.call("POST", INFER, "{not json", {"Content-Type": "application/json"})
        self.assertEqual(s, 400)
        self.assertIn("not valid JSON", r["error"])
        # The binary part must be what the inputs claim, no more and no less.
        text = json.dumps({"inputs": [dict(image, data=None, parameters={"binary_data_size": 48}),
                                      k]}).replace('"data": null, ', "").encode()
        for extra, says in [(b"\0" * 47, "within the body"), (b"\0" * 49, "no input")]:
            s, h, body = self.d.request("POST", INFER, text + extra, {
                "Inference-Header-Content-Length": str(len(text))})
            r = CONTRACT.check("POST", INFER, s, h, body)
            self.assertEqual(s, 400, r)
            self.assertIn(says, r["error"])


if __name__ == "__main__":
    unittest.main(verbosity=2)
