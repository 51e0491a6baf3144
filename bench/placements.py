#!/usr/bin/python3
"""Runs `hexsort analyze` on each part as given and placed otherwise (turned,
mirrored, scaled and moved), and prints a Markdown table: whether each ends
clean (the corpus table's rule) and what is left. A part's shape is the same
in every placement, so what changes is only where the Delaunay mesh's near
ties fall: this measures how much of a clean result is the repair's and how
much the placement's.
usage: bench/placements.py [PART.stl ...] [--random N [--seed S]] [--hexsort build/hexsort]
                           [-- extra analyze options]
(default parts: fandisk, wrench and rocker of ../shared/models). With --random,
each part is instead turned N times about its centre by angles drawn from a
seeded generator (seed 2026 unless given): the same N turns on every run.
"""
import json, math, os, random, struct, subprocess, sys, tempfile

import numpy as np

import bench_args
import outcome


def read_stl(path):
    """Triangles of an ASCII or binary STL as an (n, 3, 3) array."""
    data = open(path, "rb").read()
    if len(data) >= 84:
        n = struct.unpack_from("<I", data, 80)[0]
        if 84 + 50 * n == len(data):
            rec = np.dtype([("normal", "<f4", 3), ("v", "<f4", (3, 3)), ("attr", "<u2")])
            return np.frombuffer(data, rec, n, 84)["v"].astype(float)
    coords = [list(map(float, line.split()[1:4])) for line in data.decode().splitlines()
              if line.strip().startswith("vertex")]
    return np.array(coords, float).reshape(-1, 3, 3)


def write_stl(path, tris):
    with open(path, "wb") as f:
        f.write(b"hexsort placement".ljust(80, b" "))
        f.write(struct.pack("<I", len(tris)))
        rec = np.zeros(len(tris), np.dtype([("normal", "<f4", 3), ("v", "<f4", (3, 3)), ("attr", "<u2")]))
        rec["v"] = tris
        f.write(rec.tobytes())


def rotation(degrees_xyz):
    """Turns about x, then y, then z (degrees)."""
    m = np.eye(3)
    for axis, deg in enumerate(degrees_xyz):
        c, s = math.cos(math.radians(deg)), math.sin(math.radians(deg))
        i, j = [(1, 2), (2, 0), (0, 1)][axis]
        r = np.eye(3)
        r[i, i], r[i, j], r[j, i], r[j, j] = c, -s, s, c
        m = r @ m
    return m


# name → (3×3 matrix, shift as a share of the bounding-box diagonal)
PLACEMENTS = {
    "as given": (np.eye(3), 0.0),
    "z 90°": (rotation([0, 0, 90]), 0.0),
    "z 30°": (rotation([0, 0, 30]), 0.0),
    "y 45°": (rotation([0, 45, 0]), 0.0),
    "x 60°": (rotation([60, 0, 0]), 0.0),
    "x 90°, y 90°": (rotation([90, 90, 0]), 0.0),
    "10°, 20°, 30°": (rotation([10, 20, 30]), 0.0),
    "23°, −41°, 67°": (rotation([23, -41, 67]), 0.0),
    "−35°, 50°, −15°": (rotation([-35, 50, -15]), 0.0),
    "mirrored in x": (np.diag([-1.0, 1.0, 1.0]), 0.0),
    "×10, moved": (10.0 * np.eye(3), 3.0),
}

def random_turns(n, seed):
    """`n` placements like PLACEMENTS': turns about x, y and z by angles drawn
    uniformly from [-180, 180) degrees, the same ones for the same seed."""
    rng = random.Random(seed)
    turns = {}
    for _ in range(n):
        angles = [rng.uniform(-180.0, 180.0) for _ in range(3)]
        turns[", ".join(f"{a:.0f}°" for a in angles)] = (rotation(angles), 0.0)
    return turns


def placements_of(part, folder, placements=None):
    """(placement, path) for each of `placements` (default PLACEMENTS) of
    `part`: the file itself as given, the others written into `folder`."""
    tris = read_stl(part)
    centre = 0.5 * (tris.reshape(-1, 3).min(0) + tris.reshape(-1, 3).max(0))
    diag = float(np.linalg.norm(tris.reshape(-1, 3).max(0) - tris.reshape(-1, 3).min(0)))
    name = os.path.basename(part)[:-4]
    for k, (placement, (m, shift)) in enumerate((placements or PLACEMENTS).items()):
        if placement == "as given":
            yield placement, part  # the file itself, not a copy rounded again
            continue
        placed = (tris - centre) @ m.T + centre + shift * diag
        if np.linalg.det(m) < 0:  # a mirror turns the triangles inside out
            placed = placed[:, ::-1, :]
        path = os.path.join(folder, f"{name}_{k:02d}.stl")
        write_stl(path, placed)
        yield placement, path


def main():
    args, binary, extra = bench_args.parse(sys.argv[1:])
    count = bench_args.take(args, "--random", 0, int, "a whole number")
    seed = bench_args.take(args, "--seed", 2026, int, "a whole number")
    if count < 0:
        sys.exit(f"--random: {count} is below 0")
    chosen = random_turns(count, seed) if count > 0 else PLACEMENTS
    parts = args or [f"../shared/models/{p}.stl" for p in ("fandisk", "wrench", "rocker")]
    print(f"| part | placement | {outcome.HEADER} |")
    print("|" + "---|" * (3 + outcome.HEADER.count("|")))
    results = {}  # part → [clean or not, per placement]
    with tempfile.TemporaryDirectory() as tmp:
        for part in parts:
            name = os.path.basename(part)[:-4]
            results[name] = []
            for placement, spath in placements_of(part, tmp, chosen):
                rpath = os.path.join(tmp, "report.json")
                r = subprocess.run([binary, "analyze", spath, "--report", rpath, "-q"] + extra,
                                   capture_output=True, text=True)
                if r.returncode != 0:
                    print(f"| {name} | {placement} | failed: {r.stderr.strip()[:120]} |")
                    results[name].append(False)
                    continue
                d = json.load(open(rpath))
                results[name].append(d["clean"])  # the corpus table's rule, as the report states it
                print(f"| {name} | {placement} | {outcome.cells(d)} |")
    every = [c for cleans in results.values() for c in cleans]
    print(f"\n{sum(every)} of {len(every)} clean: " +
          ", ".join(f"{name} {sum(c)} of {len(c)}" for name, c in results.items()) + ".")


if __name__ == "__main__":
    main()
