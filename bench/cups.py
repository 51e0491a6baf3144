#!/usr/bin/python3
"""Builds open cups (a box less a box, open at the top, as Gmsh's OpenCASCADE
kernel cuts them; Debian's python3-gmsh) whose wall is about as thick as
their mesh size, so that the rim is one or two triangles wide, and runs
`hexsort abstract` on each. Prints a Markdown table: the sorting's patches and
shares, and the abstraction against the cup's mid-surface (the open box at
mid-wall): its area and share of that, its sheets, fold-overs and thickness
(docs/repair.md, "A side that faces itself").
usage: bench/cups.py [--hexsort build/hexsort] [-- extra abstract options]"""
import json
import os
import subprocess
import sys
import tempfile

import bench_args

# (length, width, height, wall, mesh size)
CUPS = [(60, 40, 30, 2, 2), (30, 20, 15, 2, 2), (24, 16, 12, 2, 2), (30, 20, 15, 1, 1), (40, 30, 20, 2, 2)]


def write_cup(path, length, width, height, wall, size):
    import gmsh
    gmsh.initialize()
    gmsh.option.setNumber("General.Terminal", 0)
    gmsh.model.add("cup")
    occ = gmsh.model.occ
    occ.cut([(3, occ.addBox(0, 0, 0, length, width, height))],
            [(3, occ.addBox(wall, wall, wall, length - 2 * wall, width - 2 * wall, height))])
    occ.synchronize()
    gmsh.option.setNumber("Mesh.MeshSizeMax", size)
    gmsh.option.setNumber("Mesh.MeshSizeMin", 0.3 * size)
    gmsh.model.mesh.generate(2)
    gmsh.write(path)
    gmsh.finalize()


def mid_surface_area(length, width, height, wall):
    """The open box at mid-wall: its bottom and four sides up to the rim."""
    l, w, h = length - wall, width - wall, height - wall / 2
    return l * w + 2 * (l + w) * h


def main():
    args, binary, extra = bench_args.parse(sys.argv[1:])
    if args:
        sys.exit("cups.py: takes no parts, only --hexsort and -- options")
    try:
        import gmsh  # noqa: F401
    except ImportError:
        sys.exit("cups.py: needs Gmsh's Python module (apt-get install python3-gmsh)")
    print("| cup | wall | size | triangles | patches | largest patch % | paired % | "
          "sheet splits | mid-surface area | of the cup's | sheets | fold-overs | mean thickness | s |")
    print("|---" * 14 + "|")
    with tempfile.TemporaryDirectory() as tmp:
        for length, width, height, wall, size in CUPS:
            stl, report = os.path.join(tmp, "cup.stl"), os.path.join(tmp, "cup.json")
            write_cup(stl, length, width, height, wall, size)
            name = f"{length} × {width} × {height}"
            r = subprocess.run([binary, "abstract", stl, "-o", os.path.join(tmp, "cup.obj"),
                                "--report", report, "-q"] + extra, capture_output=True, text=True)
            if r.returncode != 0:
                print(f"| {name} | {wall} | {size} | failed: {r.stderr.strip()[:100]} |", flush=True)
                continue
            d = json.load(open(report))
            p, a = d["patches"], d["abstraction"]
            expected = mid_surface_area(length, width, height, wall)
            print(f"| {name} | {wall} | {size} | {d['input']['triangles']:,} | {p['total']} | "
                  f"{100 * p['largest_area_share']:.0f} | {100 * p['paired_area_share']:.0f} | "
                  f"{p['sheet_splits']} | {a['area']:,.0f} of {expected:,.0f} | "
                  f"{100 * a['area'] / expected:.0f}% | {a['sheets']} | {a['fold_overs']} | "
                  f"{a['midmeshes']['thickness']['mean']:.2f} | {d['timings']['total']:.1f} |",
                  flush=True)


if __name__ == "__main__":
    main()
