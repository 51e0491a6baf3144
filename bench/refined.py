#!/usr/bin/python3
"""Runs `hexsort analyze` on each part refined by midpoint subdivision (each
triangle into 4, LEVELS times: the shape unchanged, 4^LEVELS times the
triangles) and prints a Markdown table: the triangles in and sorted, why the
surface was re-sized, whether it ends clean and what is left. It measures how
the analysis copes with surfaces finer than the parts' own (docs/resize.md,
"Too fine").
usage: bench/refined.py [PART.stl ...] [--levels N] [--hexsort build/hexsort]
                        [-- extra analyze options]
(default parts: every .stl of ../shared/models; default 1 level)"""
import os, sys, tempfile

import numpy as np

import bench_args
import outcome
import placements


def refined(tris, levels):
    """Each triangle (a, b, c) into (a, ab, ca), (ab, b, bc), (ca, bc, c) and
    (ab, bc, ca), `levels` times. A midpoint is computed alike from both
    triangles of its edge, so the shared vertices merge exactly."""
    for _ in range(levels):
        a, b, c = tris[:, 0], tris[:, 1], tris[:, 2]
        ab, bc, ca = (a + b) / 2, (b + c) / 2, (c + a) / 2
        tris = np.concatenate([np.stack(t, axis=1) for t in
                               ((a, ab, ca), (ab, b, bc), (ca, bc, c), (ab, bc, ca))])
    return tris


def main():
    args, binary, extra = bench_args.parse(sys.argv[1:])
    levels = bench_args.take(args, "--levels", 1, int, "a whole number")
    parts = args or sorted(os.path.join("../shared/models", f)
                           for f in os.listdir("../shared/models") if f.endswith(".stl"))
    print(f"| part ×{4 ** levels} | triangles | sorted | re-sized | " + outcome.HEADER + " |")
    print("|---" * (4 + outcome.HEADER.count("|") + 1) + "|")
    with tempfile.TemporaryDirectory() as tmp:
        for part in parts:
            name = os.path.splitext(os.path.basename(part))[0]
            tris = refined(placements.read_stl(part), levels)
            stl = os.path.join(tmp, name + ".stl")
            placements.write_stl(stl, tris)
            report = os.path.join(tmp, name + ".json")
            d, error = outcome.analyze(binary, stl, report, extra)
            if error:
                print(f"| {name} | {len(tris)} | failed: {error} |")
                continue
            s = d["surface"]
            why = "too fine" if s.get("too_fine") else ("yes" if s["resized"] else "no")
            print(f"| {name} | {len(tris)} | {s['triangles']} | {why} | {outcome.cells(d)} |",
                  flush=True)


if __name__ == "__main__":
    main()
