#!/usr/bin/env python3
"""Mean luminance by band for docs/fidelity.md ("Every bounce"), from the EXRs that
scripts/fidelity-bounces.sh writes.

The bands are quantiles of the all-bounce reference's full image over the pixels it covers
(alpha > 0): the darkest tenth, the next 15%, the next quarter, and the two brightest quarters.
Over the same pixels it prints the mean luminance of the raster frame and of the three
references (the raster path's unoccluded model, one bounce, every bounce), then, per term (the
punctual lights, the environment's diffuse and specular lobes), raster against every bounce, so
that the difference in the dark bands is read term by term.

EXRs are read with Mitsuba's Bitmap (`pip install mitsuba`, as tools/mitsuba/ uses).
Usage: scripts/fidelity-bands.py OUT_DIR
"""

import sys

import numpy as np
import mitsuba as mi

mi.set_variant("scalar_rgb")

QUANTILES = [0.0, 0.1, 0.25, 0.5, 0.75, 1.0]
LIGHTS = ["unoccluded", "one", "all"]
TERMS = ["direct", "ibl-diffuse", "ibl-specular"]


def load(path):
    return np.array(mi.Bitmap(path), dtype=np.float64)


def luminance(rgba):
    return 0.2126 * rgba[..., 0] + 0.7152 * rgba[..., 1] + 0.0722 * rgba[..., 2]


def main(out):
    for scene in ["helmet", "grid"]:
        truth = load(f"{out}/{scene}-full-all.exr")
        covered = truth[..., 3] > 0
        order = np.argsort(luminance(truth)[covered])
        n = len(order)
        bands = [order[int(a * n):int(b * n)] for a, b in zip(QUANTILES, QUANTILES[1:])]
        rows = {"raster": luminance(load(f"{out}/{scene}-full-raster.exr"))[covered]}
        for light in LIGHTS:
            rows[f"reference, {light}"] = luminance(load(f"{out}/{scene}-full-{light}.exr"))[covered]
        for term in TERMS:
            rows[f"{term}: raster"] = luminance(load(f"{out}/{scene}-{term}-raster.exr"))[covered]
            rows[f"{term}: every bounce"] = luminance(load(f"{out}/{scene}-{term}-all.exr"))[covered]
        header = " | ".join(f"{int(a * 100)}-{int(b * 100)}%" for a, b in zip(QUANTILES, QUANTILES[1:]))
        print(f"\n{scene}: {n} covered pixels\n")
        print(f"| image | {header} |")
        print("|---|" + "---:|" * len(bands))
        for name, values in rows.items():
            cells = " | ".join(f"{values[b].mean():.4f}" for b in bands)
            print(f"| {name} | {cells} |")


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else "/tmp/fid")
