#!/usr/bin/python3
"""Acceptance figures of a 2D abstraction against its ideal mid-surface, a plane
z = Z or a cylinder of radius R about the z axis (Debian's python3-meshio).

usage: scripts/check-abstraction.py OUT.vtu [--midmesh STAGES/midmeshes.vtu]
                                    (--z Z | --radius R) [--thickness T]
e.g.   build/hexsort abstract ../shared/models/plate_holes.stl -o out/p.vtu --stages out/p
       scripts/check-abstraction.py out/p.vtu --midmesh out/p/midmeshes.vtu --z 4 --thickness 8
Prints the share of vertices within 0.1 mm, the largest distance, the same per
vertex kind, the rung vertices' thickness range and, for the raw mid-mesh, the
largest distance relative to Z or R."""
import argparse

import meshio
import numpy as np

KINDS = ("rung midpoints", "section centres", "tet centres")


def distance(points, args):
    if args.z is not None:
        return np.abs(points[:, 2] - args.z), abs(args.z)
    return np.abs(np.hypot(points[:, 0], points[:, 1]) - args.radius), args.radius


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("vtu")
    p.add_argument("--midmesh")
    g = p.add_mutually_exclusive_group(required=True)
    g.add_argument("--z", type=float)
    g.add_argument("--radius", type=float)
    p.add_argument("--thickness", type=float)
    args = p.parse_args()

    m = meshio.read(args.vtu)
    d, _ = distance(m.points, args)
    kind = np.ravel(m.point_data["kind"]).astype(int)
    print(f"{args.vtu}: {len(d)} vertices, {100 * np.mean(d <= 0.1):.2f}% within 0.1 mm, "
          f"largest {d.max():.4f} mm")
    for k, name in enumerate(KINDS):
        s = kind == k
        if s.any():
            print(f"  {name}: {s.sum()}, {100 * np.mean(d[s] <= 0.1):.2f}% within 0.1 mm, "
                  f"largest {d[s].max():.4f} mm")
    thick = np.ravel(m.point_data["thickness"])[kind == 0]
    line = f"  thickness at rung midpoints: {thick.min():.4f} .. {thick.max():.4f}"
    if args.thickness is not None:
        line += f" (largest deviation from {args.thickness}: {np.abs(thick - args.thickness).max():.4f})"
    print(line)
    if args.midmesh:
        mm = meshio.read(args.midmesh)
        dm, ref = distance(mm.points, args)
        print(f"  raw mid-mesh: {len(dm)} rung midpoints, largest distance {dm.max():.3e} mm "
              f"({dm.max() / ref:.3e} relative)")


if __name__ == "__main__":
    main()
