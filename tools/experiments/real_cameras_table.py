"""The Markdown table of real_cameras.sh from its JSON files: per source, each model's abs.rel,
delta<1.25 and camera consistency, then the two floors (measured on the same frames)."""
import json
import os
import sys


def main():
    out, models = sys.argv[1], [os.path.basename(m).removesuffix(".safetensors") for m in sys.argv[2:]]
    sources = sorted({f.split(".")[0] for m in models for f in os.listdir(os.path.join(out, m))
                      if f.endswith(".eval.json")})
    print("| source | frames | predictor | abs.rel | δ<1.25 | rmse (m) | consistency |")
    print("| --- | ---: | --- | ---: | ---: | ---: | ---: |")
    for src in sources:
        floors = None
        for m in models:
            with open(os.path.join(out, m, src + ".eval.json")) as f:
                e = json.load(f)
            with open(os.path.join(out, m, src + ".consistency.json")) as f:
                c = json.load(f)
            o = e["overall"]
            print(f"| {src} | {o['images']} | {m} | {o['abs_rel']:.3f} | {o['delta_1.25']:.3f} "
                  f"| {o['rmse']:.3f} | {c['spread_of_means']:.3f} |")
            floors = e["floors"]
        for fl in floors:
            o = fl["overall"]
            print(f"| {src} | {o['images']} | *{fl['name']}* | {o['abs_rel']:.3f} "
                  f"| {o['delta_1.25']:.3f} | {o['rmse']:.3f} | |")
    print("\nconsistency: max/min over six crops and resizes of each frame of the geometric mean "
          "of the median predicted/true depth ratio (1 is perfect).")


if __name__ == "__main__":
    main()
