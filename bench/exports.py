#!/usr/bin/python3
"""Runs `hexsort analyze` on the corpus parts as other exporters would write
them, and prints a Markdown table: the triangles in and sorted, whether the
surface was re-sized, whether it ends clean and what is left.
- `gmsh`: the nine Gmsh parts of ../shared/tools/make_models.py meshed again,
  at 0.75, 1.5 and 2 times their mesh size (Gmsh's Frontal-Delaunay, as the
  corpus), and at their own size with MeshAdapt and with Delaunay (Gmsh's
  algorithms 1 and 5): coarser, finer and otherwise shaped triangles of the
  same shapes. Needs Gmsh's Python module (Debian: python3-gmsh).
- `rounded`: every part of ../shared/models written as ASCII STL with its
  coordinates rounded to 6 and to 4 significant digits, as exporters print
  them ("%g" and coarser): vertices that move a little, triangles that tilt.
usage: bench/exports.py [gmsh] [rounded] [--hexsort build/hexsort] [-- extra analyze options]
(default: both)"""
import os, sys, tempfile

import numpy as np

import bench_args
import outcome
import placements

MODELS = "../shared/models"
TOOLS = "../shared/tools"
GMSH_VARIANTS = [(0.75, 6), (1.5, 6), (2.0, 6), (1.0, 1), (1.0, 5)]  # (size factor, algorithm)
ALGORITHMS = {1: "MeshAdapt", 5: "Delaunay", 6: "Frontal-Delaunay"}


def gmsh_exports(folder):
    """(part, variant, path) of each Gmsh part meshed at each GMSH_VARIANTS."""
    try:
        import gmsh
    except ImportError:
        sys.exit("exports.py gmsh: needs Gmsh's Python module (apt-get install python3-gmsh)")
    sys.path.insert(0, TOOLS)
    import make_models
    for name, build in sorted(make_models.MODELS.items()):
        for factor, algorithm in GMSH_VARIANTS:
            path = os.path.join(folder, f"{name}_x{factor}_a{algorithm}.stl")
            gmsh.initialize()
            gmsh.option.setNumber("General.Terminal", 0)
            gmsh.model.add(name)
            h = build(gmsh.model.occ) * factor
            gmsh.model.occ.synchronize()
            gmsh.option.setNumber("Mesh.MeshSizeMax", h)
            gmsh.option.setNumber("Mesh.MeshSizeMin", 0.5 * h)
            gmsh.option.setNumber("Mesh.Algorithm", algorithm)
            gmsh.option.setNumber("Mesh.Binary", 1)
            gmsh.model.mesh.generate(2)
            gmsh.write(path)
            gmsh.finalize()
            yield name, f"size x{factor}, {ALGORITHMS[algorithm]}", path


def write_rounded(path, tris, digits):
    """`tris` as ASCII STL, every number printed with `digits` significant digits."""
    g = f"{{:.{digits}g}}"
    with open(path, "w") as f:
        f.write("solid rounded\n")
        for a, b, c in tris:
            n = np.cross(b - a, c - a)
            length = np.linalg.norm(n)
            n = n / length if length > 0 else n
            f.write(" facet normal " + " ".join(g.format(x) for x in n) + "\n  outer loop\n")
            for v in (a, b, c):
                f.write("   vertex " + " ".join(g.format(x) for x in v) + "\n")
            f.write("  endloop\n endfacet\n")
        f.write("endsolid rounded\n")


def rounded_exports(folder):
    """(part, variant, path) of each corpus part rounded to 6 and 4 digits."""
    for part in sorted(f for f in os.listdir(MODELS) if f.endswith(".stl")):
        name = part[:-4]
        tris = placements.read_stl(os.path.join(MODELS, part))
        for digits in (6, 4):
            path = os.path.join(folder, f"{name}_g{digits}.stl")
            write_rounded(path, tris, digits)
            yield name, f"{digits} digits", path


def main():
    args, binary, extra = bench_args.parse(sys.argv[1:])
    families = args or ["gmsh", "rounded"]
    for f in families:
        if f not in ("gmsh", "rounded"):
            sys.exit(f"exports.py: unknown family '{f}' (gmsh, rounded)")
    print("| part | export | triangles | sorted | re-sized | " + outcome.HEADER + " |")
    print("|---" * (5 + outcome.HEADER.count("|") + 1) + "|")
    with tempfile.TemporaryDirectory() as tmp:
        for family in families:
            exports = gmsh_exports(tmp) if family == "gmsh" else rounded_exports(tmp)
            for name, variant, stl in exports:
                report = stl[:-4] + ".json"
                d, error = outcome.analyze(binary, stl, report, extra)
                if error:
                    print(f"| {name} | {variant} | | failed: {error} |", flush=True)
                    continue
                s = d["surface"]
                print(f"| {name} | {variant} | {d['input']['triangles']} | {s['triangles']} | "
                      f"{'yes' if s['resized'] else 'no'} | {outcome.cells(d)} |", flush=True)


if __name__ == "__main__":
    main()
