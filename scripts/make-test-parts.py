#!/usr/bin/python3
"""Rebuilds the small test parts of the abstraction tests (binary STL, Gmsh's
OpenCASCADE kernel, Debian's python3-gmsh):
  data/plate_holes_small.stl  a 60 x 40 x 4 plate with four holes of radius 4:
                              one extrusion pair whose mid-sheet has four holes
  data/tee_small.stl          a T section (flange 60 x 30 x 6, web 6 x 30 x 24):
                              three sheets meeting along one prism centre line
  data/fin_small.stl          a 24 x 20 x 8 base with a fin 4 x 14 x 22, 4 from its side
                              (the heatsink's first fin): the prisms beside and
                              under the fin root lean on its concave edge
  data/cup_small.stl          a 24 x 16 x 12 box less a 20 x 12 x 10 one open at the
                              top: a cup of wall 2 meshed at 2, its rim one triangle
                              wide, where the rim grows no prism
  data/cup_knife_rim.stl      a 32 x 20 x 12 box less a 28 x 16 x 10 one, the same
                              wall and size: its rim grows knife prisms, so the
                              walls' two sides end as one edge patch
  data/gusset_small.stl       an L of plate 60 x 40 x 5 and wall 5 x 40 x 50 with a rib
                              5 thick and 30 x 30 in the corner between them: the
                              wall's outer face faces its inner one inside the
                              patch of the plate's top (the rib joins them), so
                              its partner is carved out of that extrusion patch
  data/keyed_shaft_small.stl  a shaft of radius 10 and length 60 with a keyway 5 wide
                              and 40 long, 3 deep: the middles of its end faces are
                              captive, facing the keyway's ends inside a side of
                              the sheet split of the rest, out of which the second
                              look carves them
  data/hub_arms_small.stl     a ring of mean radius 10, wall 1.6 with round rims and
                              height 12, with two round arms of radius 4.5 and length
                              20 with round ends across it and a 3-box on one arm: one
                              edge patch (the box's corners grow prisms with both rails
                              in it) in which the bore faces the ring's outer wall and
                              the arms face nothing squarely, so its split is
                              unbalanced and the ring is carved out of it as a sheet
  data/cup_drafted.stl        a 120 x 90 x 12 box less a cavity 2 above its floor whose
                              walls slope in by 37 degrees from a rim 2 wide, meshed at
                              3.5: the long walls' two sides, joined across the rim's
                              knife prisms, are an edge patch whose sides face each
                              other at about 145 degrees on average
and, written by bench/placements.py (not by this script):
  data/hub_arms_small_y45.stl data/hub_arms_small.stl in its y 45° placement, as
                              `python3 bench/placements.py data/hub_arms_small.stl`
                              writes it (float coordinates): repaired, a cut of its
                              ring would leave the arm without the box captive
and, on request only (not carried in data/):
  rounded_box.stl             the 100 x 60 x 40 box with every edge filleted at
                              radius 3: the smallest part showing the doubly
                              curved blend degeneracy of the CAD exports
                              (docs/repair.md)
usage: scripts/make-test-parts.py [OUTDIR [NAME...]]   (default: data, the carried parts)"""
import os
import sys

import gmsh


def plate_holes(occ):
    plate = occ.addBox(0, 0, 0, 60, 40, 4)
    holes = [occ.addCylinder(x, y, -1, 0, 0, 6, 4) for x, y in ((14, 11), (46, 11), (14, 29), (46, 29))]
    occ.cut([(3, plate)], [(3, h) for h in holes])
    return 1.5


def tee(occ):
    flange = occ.addBox(0, 0, 0, 60, 30, 6)
    web = occ.addBox(27, 0, 6, 6, 30, 24)
    occ.fuse([(3, flange)], [(3, web)])
    return 2.0


def fin(occ):
    base = occ.addBox(0, 0, 0, 24, 20, 8)
    web = occ.addBox(4, 3, 8, 4, 14, 22)
    occ.fuse([(3, base)], [(3, web)])
    return 1.2


def cup(occ):
    occ.cut([(3, occ.addBox(0, 0, 0, 24, 16, 12))], [(3, occ.addBox(2, 2, 2, 20, 12, 12))])
    return 2.0


def cup_knife_rim(occ):
    occ.cut([(3, occ.addBox(0, 0, 0, 32, 20, 12))], [(3, occ.addBox(2, 2, 2, 28, 16, 12))])
    return 2.0


def gusset(occ):
    plate = occ.addBox(0, 0, 0, 60, 40, 5)
    wall = occ.addBox(0, 0, 0, 5, 40, 50)
    rib = occ.addWedge(5, 17.5, 5, 30, 5, 30)  # right angle at the plate-wall corner
    occ.fuse([(3, plate)], [(3, wall), (3, rib)])
    return 2.2


def keyed_shaft(occ):
    shaft = occ.addCylinder(0, 0, 0, 0, 0, 60, 10)
    keyway = occ.addBox(-2.5, 7, 10, 5, 5, 40)
    occ.cut([(3, shaft)], [(3, keyway)])
    return 2.0


def hub_arms(occ):
    # The ring: a tube between the rims' centre circles, and a torus on each rim.
    rc, wall, height, arm, length, bump = 10, 1.6, 12, 4.5, 20, 3
    a = wall / 2
    outer = occ.addCylinder(0, 0, -height / 2 + a, 0, 0, height - 2 * a, rc + a)
    inner = occ.addCylinder(0, 0, -height / 2 + a - 1, 0, 0, height - 2 * a + 2, rc - a)
    tube, _ = occ.cut([(3, outer)], [(3, inner)])
    rims = [(3, occ.addTorus(0, 0, z, rc, a)) for z in (height / 2 - a, -height / 2 + a)]
    ring, _ = occ.fuse(tube, rims)
    arms = []
    for sign in (1, -1):
        arms.append((3, occ.addCylinder(sign * rc, 0, 0, sign * length, 0, 0, arm)))
        arms.append((3, occ.addSphere(sign * (rc + length), 0, 0, arm)))
    arms.append((3, occ.addBox(rc + length / 2 - bump / 2, -bump / 2, arm - 0.5, bump, bump, bump)))
    occ.fuse(ring, arms)
    return 1.5


def cup_drafted(occ):
    import math
    length, width, height, floor, rim, draft = 120, 90, 12, 2, 2, 37
    outer = occ.addBox(0, 0, 0, length, width, height)
    slope = math.tan(math.radians(draft))

    def rectangle(z, inset):
        corners = ((inset, inset), (length - inset, inset), (length - inset, width - inset),
                   (inset, width - inset))
        points = [occ.addPoint(x, y, z) for x, y in corners]
        return occ.addCurveLoop([occ.addLine(points[i], points[(i + 1) % 4]) for i in range(4)])

    # The cavity's sides run on 1 above the rim, so that the cut opens it.
    bottom = rectangle(floor, rim + (height - floor) * slope)
    top = rectangle(height + 1, rim - slope)
    cavity = occ.addThruSections([bottom, top], makeSolid=True, makeRuled=True)
    occ.cut([(3, outer)], cavity)
    return 3.5


def rounded_box(occ):
    box = occ.addBox(0, 0, 0, 100, 60, 40)
    occ.synchronize()
    occ.fillet([box], [e[1] for e in gmsh.model.getEntities(1)], [3])
    return 2.5


PARTS = {"plate_holes_small": plate_holes, "tee_small": tee, "fin_small": fin, "cup_small": cup,
         "gusset_small": gusset, "keyed_shaft_small": keyed_shaft, "hub_arms_small": hub_arms,
         "cup_drafted": cup_drafted,
         "cup_knife_rim": cup_knife_rim}
ON_REQUEST = {"rounded_box": rounded_box}


def build(name, outdir):
    gmsh.initialize()
    gmsh.option.setNumber("General.Terminal", 0)
    gmsh.model.add(name)
    size = {**PARTS, **ON_REQUEST}[name](gmsh.model.occ)
    gmsh.model.occ.synchronize()
    gmsh.option.setNumber("Mesh.MeshSizeMax", size)
    gmsh.option.setNumber("Mesh.MeshSizeMin", 0.5 * size)
    gmsh.option.setNumber("Mesh.Binary", 1)
    gmsh.model.mesh.generate(2)
    path = os.path.join(outdir, name + ".stl")
    gmsh.write(path)
    gmsh.finalize()
    return path


if __name__ == "__main__":
    out = sys.argv[1] if len(sys.argv) > 1 else "data"
    os.makedirs(out, exist_ok=True)
    for name in sys.argv[2:] or PARTS:
        path = build(name, out)
        print(path, os.path.getsize(path), "bytes")
