#!/usr/bin/python3
"""Runs `hexsort analyze` on surfaces no CAD corpus part is like, written by
hand as exporters or users would have them, and prints a Markdown table:
how the surface was re-sized, the finer runs after an unclean end, and
whether it ends clean (docs/resize.md: "Re-meshing", the grid criterion,
"Finer retry").
- needle boxes of 12 triangles (10, 100 and 1000 long, 1 x 1 across);
- a 12-triangle cube, two cubes 1e-4 apart (a slot), a 3-box with a 1-box
  cavity, a 10-box with a 1e-5 box beside it;
- tori as parametric exporters write them (u-v quads, each split along one
  diagonal), and a sphere in lat-long quads.
usage: bench/odd_shapes.py [--hexsort build/hexsort] [-- extra analyze options]"""
import os, sys, tempfile

import numpy as np

import bench_args
import outcome
import placements

BOX_FACES = [(0, 2, 1), (0, 3, 2), (4, 5, 6), (4, 6, 7), (0, 1, 5), (0, 5, 4),
             (1, 2, 6), (1, 6, 5), (2, 3, 7), (2, 7, 6), (3, 0, 4), (3, 4, 7)]


def box(lo, hi):
    """The 12 outward triangles of the box [lo, hi]."""
    (x0, y0, z0), (x1, y1, z1) = lo, hi
    c = np.array([[x0, y0, z0], [x1, y0, z0], [x1, y1, z0], [x0, y1, z0],
                  [x0, y0, z1], [x1, y0, z1], [x1, y1, z1], [x0, y1, z1]], float)
    return np.array([[c[a], c[b], c[d]] for a, b, d in BOX_FACES])


def grid_torus(R, r, around, across):
    """A torus of `around` x `across` u-v quads, outward."""
    def p(i, k):
        phi, theta = 2 * np.pi * (i % around) / around, 2 * np.pi * (k % across) / across
        rho = R + r * np.cos(theta)
        return np.array([rho * np.cos(phi), rho * np.sin(phi), r * np.sin(theta)])
    tris = []
    for i in range(around):
        for k in range(across):
            a, b, c, d = p(i, k), p(i + 1, k), p(i + 1, k + 1), p(i, k + 1)
            tris += [[a, b, c], [a, c, d]]
    return np.array(tris)


def lat_long_sphere(around, across):
    """A unit sphere of `around` x `across` lat-long quads, fans at the poles, outward."""
    def p(i, j):
        if j in (0, across):  # the poles, one vertex each
            return np.array([0.0, 0.0, 1.0 if j == 0 else -1.0])
        theta, phi = np.pi * j / across, 2 * np.pi * (i % around) / around
        return np.array([np.sin(theta) * np.cos(phi), np.sin(theta) * np.sin(phi), np.cos(theta)])
    tris = []
    for i in range(around):
        for j in range(across):
            a, b, c, d = p(i, j), p(i, j + 1), p(i + 1, j + 1), p(i + 1, j)
            if j == 0:
                tris.append([a, b, c])
            elif j == across - 1:
                tris.append([a, b, d])
            else:
                tris += [[a, b, c], [a, c, d]]
    return np.array(tris)


def shapes():
    """(name, triangles) of every surface of the table."""
    yield "box 10 x 1 x 1", box((0, 0, 0), (10, 1, 1))
    yield "box 100 x 1 x 1", box((0, 0, 0), (100, 1, 1))
    yield "box 1000 x 1 x 1", box((0, 0, 0), (1000, 1, 1))
    yield "cube", box((0, 0, 0), (1, 1, 1))
    yield "two cubes 1e-4 apart", np.concatenate([box((0, 0, 0), (1, 1, 1)),
                                                  box((1.0001, 0, 0), (2, 1, 1))])
    yield "3-box with a 1-box cavity", np.concatenate([box((0, 0, 0), (3, 3, 3)),
                                                       box((1, 1, 1), (2, 2, 2))])
    yield "10-box and a 1e-5 box", np.concatenate([box((0, 0, 0), (10, 10, 10)),
                                                   box((20, 0, 0), (20.00001, 0.00001, 0.00001))])
    yield "torus R 2 r 0.5, 64 x 24 quads", grid_torus(2, 0.5, 64, 24)
    yield "torus R 2 r 0.5, 96 x 36 quads", grid_torus(2, 0.5, 96, 36)
    yield "torus R 2 r 0.5, 128 x 48 quads", grid_torus(2, 0.5, 128, 48)
    yield "torus R 3 r 1, 72 x 36 quads", grid_torus(3, 1, 72, 36)
    yield "sphere, 48 x 24 lat-long quads", lat_long_sphere(48, 24)


def main():
    args, binary, extra = bench_args.parse(sys.argv[1:])
    if args:
        sys.exit("odd_shapes.py: takes no parts, only --hexsort and -- options")
    print("| surface | triangles | re-sized | finer runs: size (left) | " + outcome.HEADER + " |")
    print("|---" * (4 + outcome.HEADER.count("|") + 1) + "|")
    with tempfile.TemporaryDirectory() as tmp:
        for i, (name, tris) in enumerate(shapes()):
            stl = os.path.join(tmp, f"shape{i}.stl")
            placements.write_stl(stl, tris)
            report = stl[:-4] + ".json"
            d, error = outcome.analyze(binary, stl, report, extra)
            if error:
                print(f"| {name} | {len(tris)} | failed: {error} |", flush=True)
                continue
            s = d["surface"]
            f = s.get("finer_retry", {})
            resized = f"at {s['target_size']:g}" if s["resized"] else "no"
            if not f.get("runs"):
                runs = "none"
            else:
                runs = f"from {f['from_size']:g} ({f['structural_before']}): {f['runs']}, " + (
                    f"kept {f['kept_size']:g}" if f["kept"] else "none kept")
                if f.get("why_not_kept"):
                    runs += f"; last at {f['to_size']:g}: {f['why_not_kept']}"
            print(f"| {name} | {len(tris)} | {resized} | {runs} | {outcome.cells(d)} |", flush=True)


if __name__ == "__main__":
    main()
