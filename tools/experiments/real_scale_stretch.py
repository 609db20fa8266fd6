#!/usr/bin/python3
"""Is a model's error on real cameras a compressed depth range that one law would undo?

Predicts every frame of ../shared/data/real with the model (camdepth predict, the source's
intrinsics), then scores each source (SUN3D split by fragment) three ways, 0.2 to 10 m:
as it is, after one depth scale, and after a log-affine stretch, log z' = a + b log z. The
scale and the stretch are fitted on the other three sources (leave one source out; each source
weighs the same, its frames' mean log depths), so no source is scored with a law fitted on it.
If the rooms' and the close cameras' errors were one compression, the stretch would mend every
source it is held out from. It is a diagnostic, not a calibration to ship: fitting on these
frames takes their licences (docs/EXPERIMENTS.md).

Needs python3-numpy and python3-opencv (tools/install-deps.sh installs both).
usage: tools/experiments/real_scale_stretch.py MODEL.safetensors PREDICTIONS_DIR [--limit N]
       [--longest-side N]
--limit N: the first N frames of each source (the tests). --longest-side N: the network's
input size (camdepth predict's option; its default, 320, otherwise). PREDICTIONS_DIR keeps the
predicted depth maps, so that a second run only scores.
CAMDEPTH_BIN (the build folder) and CAMDEPTH_SHARED_DIR (../shared) point elsewhere.
"""
import json
import os
import subprocess
import sys

import cv2
import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
MIN_DEPTH, MAX_DEPTH = 0.2, 10.0


def die(message):
    print(f"real_scale_stretch.py: {message}", file=sys.stderr)
    sys.exit(2)


def source_name(frame):
    if frame["source"] == "sun3d_xtion":  # two sequences of one office: held out apart
        return "sun3d-" + frame["name"].split("_")[0]
    return frame["source"]


def predicted_depth(camdepth, model, real, frame, out, size):
    if not os.path.exists(os.path.join(out, "depth.exr")):
        cam = [f"--{k}={frame[k]}" for k in ("fx", "fy", "cx", "cy")]
        command = [camdepth, "predict", os.path.join(real, frame["rgb"]), *cam, "--out", out,
                   "--outputs", "depth", "--model", model, *size]
        done = subprocess.run(command, capture_output=True, text=True)
        if done.returncode != 0:
            die(f"camdepth predict failed on {frame['rgb']}: {done.stderr.strip()}")
    depth = cv2.imread(os.path.join(out, "depth.exr"), cv2.IMREAD_UNCHANGED)
    if depth is None:
        die(f"cannot read {out}/depth.exr")
    return depth[..., 0] if depth.ndim == 3 else depth


def log_depths(camdepth, model, real, frame, out, size):
    """The log predicted and log true depth of a frame's valid pixels."""
    predicted = predicted_depth(camdepth, model, real, frame, out, size).astype(np.float64)
    true = cv2.imread(os.path.join(real, frame["depth"]), cv2.IMREAD_UNCHANGED)
    if true is None or true.shape != predicted.shape:
        die(f"{frame['depth']} is missing or not the size of its prediction")
    true = true.astype(np.float64) * frame["depth_scale"]
    valid = (true >= MIN_DEPTH) & (true <= MAX_DEPTH) & np.isfinite(predicted) & (predicted > 0)
    return np.log(predicted[valid]), np.log(true[valid])


def median_ratio(frames):
    """The typical full-frame scale: the geometric mean over frames of median(predicted / true)."""
    return np.exp(np.mean([np.median(p - t) for p, t in frames]))


def abs_rel(frames, a, b):
    return np.mean([np.mean(np.abs(np.exp(a + b * p - t) - 1)) for p, t in frames])


def fit(sources, with_slope):
    """a (and b) minimising the squared log error of the frames' mean log depths."""
    p = np.concatenate([[f[0].mean() for f in s] for s in sources])
    t = np.concatenate([[f[1].mean() for f in s] for s in sources])
    w = np.concatenate([np.full(len(s), 1.0 / len(s)) for s in sources])
    if not with_slope:
        return np.sum(w * (t - p)) / np.sum(w), 1.0
    design = np.stack([np.ones_like(p), p], 1) * np.sqrt(w)[:, None]
    a, b = np.linalg.lstsq(design, t * np.sqrt(w), rcond=None)[0]
    return a, b


def main():
    usage = "usage: real_scale_stretch.py MODEL.safetensors PREDICTIONS_DIR [--limit N] [--longest-side N]"
    args, options = sys.argv[1:3], sys.argv[3:]
    if len(args) != 2 or len(options) % 2:
        die(usage)
    limit, size = None, []
    for name, value in zip(options[::2], options[1::2]):
        if not value.isdigit() or int(value) <= 0:
            die(f"{name} needs a positive number, not {value}")
        if name == "--limit":
            limit = int(value)
        elif name == "--longest-side":
            size = ["--longest-side", value]
        else:
            die(usage)
    model, cache = args
    camdepth = os.path.join(os.environ.get("CAMDEPTH_BIN", os.path.join(ROOT, "build")), "camdepth")
    real = os.path.join(os.environ.get("CAMDEPTH_SHARED_DIR", os.path.join(ROOT, "..", "shared")),
                        "data", "real")
    if not os.path.exists(model):
        die(f"{model} is missing")
    if not os.path.exists(os.path.join(real, "index.json")):
        die(f"{real}/index.json is missing")
    with open(os.path.join(real, "index.json")) as f:
        index = json.load(f)["frames"]
    sources = {}
    for frame in index:
        if limit and len(sources.get(source_name(frame), [])) >= limit:
            continue
        out = os.path.join(cache, source_name(frame), frame["name"])
        sources.setdefault(source_name(frame), []).append(
            log_depths(camdepth, model, real, frame, out, size))
    print("| source | frames | median ratio | abs.rel | after one scale | after a stretch | "
          "a, b of the stretch |")
    print("| --- | ---: | ---: | ---: | ---: | ---: | --- |")
    for name in sorted(sources):
        others = [frames for other, frames in sources.items() if other != name]
        scale, _ = fit(others, False)
        a, b = fit(others, True)
        frames = sources[name]
        print(f"| {name} | {len(frames)} | {median_ratio(frames):.2f} | {abs_rel(frames, 0, 1):.3f} | "
              f"{abs_rel(frames, scale, 1):.3f} | {abs_rel(frames, a, b):.3f} | {a:.2f}, {b:.2f} |")
    a, b = fit(list(sources.values()), True)
    print(f"\nThe stretch fitted on all four sources: a = {a:.2f}, b = {b:.2f}.")


if __name__ == "__main__":
    main()
