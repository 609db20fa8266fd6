"""The Markdown tables of focal_response.sh from its JSON files: each model's focal exponent
per real source, then its abs.rel (scale-invariant error) per kind of view and field of view."""
import json
import math
import os
import sys

SCALES = ["0.67", "1", "1.5"]
BANDS = ["25,32", "40,48", "60,75", "85,100"]
VIEWS = [("tabletop", "table-top views"), ("shelf", "shelf views"), ("close", "room views")]


def load(out, model, name):
    with open(os.path.join(out, model, name)) as f:
        return json.load(f)


def exponent_rows(out, model):
    sources = sorted({f.split(".f")[0] for f in os.listdir(os.path.join(out, model))
                      if f.endswith(".f1.json")})
    for src in sources:
        ratios = [load(out, model, f"{src}.f{k}.json")["cameras"][0]["median_ratio"]
                  for k in SCALES]
        k = math.log(ratios[2] / ratios[0]) / math.log(1.5 / 0.67)
        cells = " | ".join(f"{r:.3f}" for r in ratios)
        print(f"| {model} | {src} | {cells} | {k:.2f} |")


def band_rows(out, model):
    for key, label in VIEWS:
        cells = []
        for b in BANDS:
            o = load(out, model, f"{key}.hfov{b}.json")["overall"]
            cells.append(f"{o['abs_rel']:.3f} ({o['sc_inv']:.3f})")
        print(f"| {model} | {label} | " + " | ".join(cells) + " |")


def main():
    out = sys.argv[1]
    models = [os.path.basename(m).removesuffix(".safetensors") for m in sys.argv[2:]]
    print("| model | source | ratio at 0.67 f | at f | at 1.5 f | exponent k |")
    print("| --- | --- | ---: | ---: | ---: | ---: |")
    for m in models:
        exponent_rows(out, m)
    print("\nratio: the median predicted/true depth of the full frames with fx and fy told "
          "0.67, 1 and 1.5 times their value; k: depth ∝ f^k between the two (1 is geometry).\n")
    print("| model | renders | " + " | ".join(f"hfov {b.replace(',', '-')}°" for b in BANDS) + " |")
    print("| --- | --- | " + " | ".join("---:" for _ in BANDS) + " |")
    for m in models:
        band_rows(out, m)
    print("\nabs.rel (scale-invariant error) on unseen furnished renders, 320x240, by horizontal "
          "field of view.")


if __name__ == "__main__":
    main()
