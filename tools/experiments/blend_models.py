#!/usr/bin/env python3
"""Blends the weights of two camdepth model files of one architecture: (1 - t) A + t B.

Interpolating two networks trained from one start (a model and its fine-tune, say) tests
whether a point between them generalizes better than either end (weight-space ensembling).
The blend keeps A's metadata (architecture, id) under a version naming both ends, stores float32
and reads F16 or F32. Both files must have the same tensors, shapes and architecture.

usage: tools/experiments/blend_models.py A.safetensors B.safetensors T OUT.safetensors
"""
import json
import struct
import sys

FORMATS = {"F16": ("e", 2), "F32": ("f", 4)}


def die(message):
    print(f"blend_models.py: {message}", file=sys.stderr)
    sys.exit(2)


def read(path):
    with open(path, "rb") as f:
        (size,) = struct.unpack("<Q", f.read(8))
        header = json.loads(f.read(size))
        data = f.read()
    meta = header.pop("__metadata__", {})
    tensors = {}
    for name, info in header.items():
        if info["dtype"] not in FORMATS:
            die(f"{path}: {name} is {info['dtype']}, not F16 or F32")
        code, width = FORMATS[info["dtype"]]
        begin, end = info["data_offsets"]
        count = (end - begin) // width
        tensors[name] = (info["shape"], struct.unpack(f"<{count}{code}", data[begin:end]))
    return meta, tensors


def write(path, meta, tensors):
    header, blobs, offset = {"__metadata__": meta}, [], 0
    for name in sorted(tensors):
        shape, values = tensors[name]
        blob = struct.pack(f"<{len(values)}f", *values)
        header[name] = {"dtype": "F32", "shape": shape, "data_offsets": [offset, offset + len(blob)]}
        blobs.append(blob)
        offset += len(blob)
    text = json.dumps(header, separators=(",", ":")).encode()
    text += b" " * (-len(text) % 8)  # the data starts 8-byte aligned
    with open(path, "wb") as f:
        f.write(struct.pack("<Q", len(text)) + text + b"".join(blobs))


def main():
    if len(sys.argv) != 5:
        die(__doc__.strip().splitlines()[-1])
    a_path, b_path, t_text, out = sys.argv[1:]
    try:
        t = float(t_text)
    except ValueError:
        die(f"the weight of B is a number, not {t_text}")
    meta_a, a = read(a_path)
    meta_b, b = read(b_path)
    if json.loads(meta_a.get("architecture", "{}")) != json.loads(meta_b.get("architecture", "{}")):
        die("the two models have different architectures")
    if a.keys() != b.keys() or any(a[k][0] != b[k][0] for k in a):
        die("the two models have different tensors or shapes")
    blended = {k: (a[k][0], [(1 - t) * x + t * y for x, y in zip(a[k][1], b[k][1])]) for k in a}
    meta = dict(meta_a)
    meta["version"] = f"blend-{meta_a.get('version', 'a')}-{meta_b.get('version', 'b')}-{t:g}"
    write(out, meta, blended)


if __name__ == "__main__":
    main()
