#!/usr/bin/python3
"""Builds a few CAD-like parts with gmsh's OpenCASCADE kernel (surfaces of
revolution facing themselves, fillets, a cavity, holes), runs `hexsort
analyze` on each and prints a Markdown table: whether each ends clean and
what is left. None of them is in ../shared/models: they check the repair on
shapes the corpus lacks.
Needs Debian's python3-gmsh (apt-get install python3-gmsh).
usage: bench/shapes.py [--write DIR] [--hexsort build/hexsort] [-- extra analyze options]
--write DIR also keeps each part in DIR as NAME.stl (each run of other characters than letters and digits as _)."""
import json, math, os, shutil, subprocess, sys, tempfile

import bench_args
import outcome

try:
    import gmsh
except ImportError:
    sys.exit("bench/shapes.py: needs gmsh's Python module (apt-get install python3-gmsh)")


def fillet_edges(volume, radius, keep=lambda box: True):
    """Fillets the edges of `volume` whose bounding box `keep` accepts."""
    gmsh.model.occ.synchronize()
    edges = [tag for dim, tag in gmsh.model.getEntities(1) if keep(gmsh.model.getBoundingBox(1, tag))]
    gmsh.model.occ.fillet([volume], edges, [radius])


def box_four_fillets():
    fillet_edges(gmsh.model.occ.addBox(0, 0, 0, 4, 2, 1), 0.3,
                 keep=lambda b: abs(b[2] - b[5]) > 0.5)  # the four vertical edges


def box_all_fillets():
    fillet_edges(gmsh.model.occ.addBox(0, 0, 0, 4, 2, 1), 0.25)


def hollow_box():
    occ = gmsh.model.occ
    occ.cut([(3, occ.addBox(0, 0, 0, 4, 3, 2))], [(3, occ.addBox(0.2, 0.2, 0.2, 3.6, 2.6, 1.6))])


def plate_holes(n_x, n_y):
    occ = gmsh.model.occ
    plate = occ.addBox(0, 0, 0, 2.5 * n_x, 3 * n_y, 1)
    holes = [(3, occ.addCylinder(1.2 + 2.5 * i, 1.5 + 3 * j, -1, 0, 0, 3, 0.5))
             for i in range(n_x) for j in range(n_y)]
    occ.cut([(3, plate)], holes)


def l_with_fillet():
    occ = gmsh.model.occ
    occ.fuse([(3, occ.addBox(0, 0, 0, 6, 4, 1))], [(3, occ.addBox(0, 0, 0, 1, 4, 5))])
    occ.synchronize()
    volume = gmsh.model.getEntities(3)[0][1]
    inner = lambda b: all(abs(b[k] - 1) < 1e-6 for k in (0, 2, 3, 5))  # the edge x = z = 1
    fillet_edges(volume, 0.5, keep=inner)


def cut(outer, inner):
    """outer less inner; the volumes left."""
    return gmsh.model.occ.cut(outer, inner)[0]


def capsule(r):
    """A cylinder of radius r and length 3 with hemispherical ends, as one volume."""
    occ = gmsh.model.occ
    return occ.fuse([(3, occ.addCylinder(0, 0, 0, 0, 0, 3, r))],
                    [(3, occ.addSphere(0, 0, 0, r)), (3, occ.addSphere(0, 0, 3, r))])[0]


def pipe_tee():
    """Two pipes of wall 0.05 joined in a T, both ends open."""
    occ = gmsh.model.occ
    solid = occ.fuse([(3, occ.addCylinder(-2, 0, 0, 4, 0, 0, 0.5))], [(3, occ.addCylinder(0, 0, 0, 0, 0, 1.5, 0.4))])[0]
    bore = occ.fuse([(3, occ.addCylinder(-2.1, 0, 0, 4.2, 0, 0, 0.45))],
                    [(3, occ.addCylinder(0, 0, 0, 0, 0, 1.6, 0.35))])[0]
    occ.cut(solid, bore)


# Machined and cast parts (38th session): ribs, flanges, chamfers, slots, shafts.
def flange():
    occ = gmsh.model.occ
    body = occ.fuse([(3, occ.addCylinder(0, 0, 0, 0, 0, 2, 1))], [(3, occ.addCylinder(0, 0, 0, 0, 0, 0.4, 3))])[0]
    holes = [(3, occ.addCylinder(2.2 * math.cos(k * math.pi / 3), 2.2 * math.sin(k * math.pi / 3), -1, 0, 0, 3, 0.2))
             for k in range(6)]
    occ.cut(body, holes + [(3, occ.addCylinder(0, 0, -1, 0, 0, 4, 0.5))])


def gusset(ribs):
    """An L of plate 6 x 4 x 0.5 and wall 0.5 x 4 x 5 with triangular ribs 0.5 thick at `ribs` (y)."""
    occ = gmsh.model.occ
    occ.fuse([(3, occ.addBox(0, 0, 0, 6, 4, 0.5))],
             [(3, occ.addBox(0, 0, 0, 0.5, 4, 5))] + [(3, occ.addWedge(0.5, y, 0.5, 3, 0.5, 3)) for y in ribs])


def chamfered_box():
    occ = gmsh.model.occ
    box = occ.addBox(0, 0, 0, 4, 3, 2)
    occ.synchronize()
    edges = [tag for dim, tag in gmsh.model.getEntities(1)]
    faces = [gmsh.model.getAdjacencies(1, e)[0][0] for e in edges]
    occ.chamfer([box], edges, faces, [0.3])


def wheel():
    occ = gmsh.model.occ
    rim = occ.cut([(3, occ.addCylinder(0, 0, 0, 0, 0, 0.6, 3))], [(3, occ.addCylinder(0, 0, -1, 0, 0, 3, 2.6))])[0]
    spokes = [(3, occ.addBox(0.5, -0.15, 0.15, 2.2, 0.3, 0.3))]
    for k in range(1, 4):
        turned = occ.copy(spokes[:1])
        occ.rotate(turned, 0, 0, 0, 0, 0, 1, k * math.pi / 2)
        spokes += turned
    occ.fuse(rim, [(3, occ.addCylinder(0, 0, 0, 0, 0, 0.6, 0.6))] + spokes)


def filleted_pocket():
    occ = gmsh.model.occ
    occ.cut([(3, occ.addBox(0, 0, 0, 5, 4, 2))], [(3, occ.addBox(1, 1, 0.8, 3, 2, 2))])
    occ.synchronize()
    volume = gmsh.model.getEntities(3)[0][1]
    # the pocket's four vertical edges
    inner = lambda b: 0.9 < b[0] < 4.1 and 0.9 < b[1] < 3.1 and b[2] > 0.7 and b[5] - b[2] > 0.5
    fillet_edges(volume, 0.3, keep=inner)


def hex_nut():
    occ = gmsh.model.occ
    corners = [occ.addPoint(1.5 * math.cos(k * math.pi / 3), 1.5 * math.sin(k * math.pi / 3), 0) for k in range(6)]
    lines = [occ.addLine(corners[k], corners[(k + 1) % 6]) for k in range(6)]
    face = occ.addPlaneSurface([occ.addCurveLoop(lines)])
    prism = [e for e in occ.extrude([(2, face)], 0, 0, 1.2) if e[0] == 3]
    occ.cut(prism, [(3, occ.addCylinder(0, 0, -1, 0, 0, 3, 0.7))])


def fused(*volumes):
    """The union of the volumes; the volumes left."""
    return gmsh.model.occ.fuse([volumes[0]], list(volumes[1:]))[0]


def only_volume():
    gmsh.model.occ.synchronize()
    return gmsh.model.getEntities(3)[0][1]


def rib_filleted_root():
    gusset([1.75])
    # the plate-wall corner's concave edge, x = z = 0.5
    fillet_edges(only_volume(), 0.2, keep=lambda b: all(abs(b[k] - 0.5) < 1e-6 for k in (0, 2, 3, 5)))


def boss_filleted():
    occ = gmsh.model.occ
    fused((3, occ.addBox(-3, -3, 0, 6, 6, 0.6)), (3, occ.addCylinder(0, 0, 0.6, 0, 0, 1.2, 0.8)))
    # the boss's foot, a circle on the plate's top
    fillet_edges(only_volume(), 0.2, keep=lambda b: abs(b[2] - 0.6) < 1e-6 and abs(b[5] - 0.6) < 1e-6 and b[3] - b[0] < 2)


def stadium_slot():
    occ = gmsh.model.occ
    slot = fused((3, occ.addBox(2, 1.2, -1, 2, 0.6, 3)), (3, occ.addCylinder(2, 1.5, -1, 0, 0, 3, 0.3)),
                 (3, occ.addCylinder(4, 1.5, -1, 0, 0, 3, 0.3)))
    cut([(3, occ.addBox(0, 0, 0, 6, 3, 0.6))], slot)


def housing():
    """A box of wall 0.2 open at the top, two ribs across its floor."""
    occ = gmsh.model.occ
    shell = cut([(3, occ.addBox(0, 0, 0, 6, 4, 2))], [(3, occ.addBox(0.2, 0.2, 0.2, 5.6, 3.6, 2))])
    occ.fuse(shell, [(3, occ.addBox(x, 0.2, 0.2, 0.2, 3.6, 1.2)) for x in (2, 4)])


def tube_flange():
    occ = gmsh.model.occ
    bore = lambda: [(3, occ.addCylinder(0, 0, -1, 0, 0, 6, 0.8))]
    occ.fuse(cut([(3, occ.addCylinder(0, 0, 0, 0, 0, 4, 1))], bore()),
             cut([(3, occ.addCylinder(0, 0, 0, 0, 0, 0.3, 2))], bore()))


# name → (builder, mesh size)
SHAPES = {
    "sphere": (lambda: gmsh.model.occ.addSphere(0, 0, 0, 1), 0.1),
    "torus": (lambda: gmsh.model.occ.addTorus(0, 0, 0, 2, 0.5), 0.1),
    "cone": (lambda: gmsh.model.occ.addCone(0, 0, 0, 0, 0, 2, 1, 0.3), 0.1),
    "box, 4 edges filleted": (box_four_fillets, 0.15),
    "box, 12 edges filleted": (box_all_fillets, 0.12),
    "hollow box": (hollow_box, 0.15),
    "plate, 1 hole": (lambda: plate_holes(1, 1), 0.2),
    "plate, 8 holes": (lambda: plate_holes(4, 2), 0.2),
    "L, inner edge filleted": (l_with_fillet, 0.2),
    # Thin walls (33rd session): closed vessels have no rail at all, their two
    # walls pair as one sheet; Gmsh orients the cup's faces each its own way.
    "hollow sphere, wall 0.1": (lambda: cut([(3, gmsh.model.occ.addSphere(0, 0, 0, 1))],
                                            [(3, gmsh.model.occ.addSphere(0, 0, 0, 0.9))]), 0.1),
    "capsule shell, wall 0.1": (lambda: cut(capsule(1), capsule(0.9)), 0.1),
    "hollow torus, wall 0.1": (lambda: cut([(3, gmsh.model.occ.addTorus(0, 0, 0, 2, 0.5))],
                                           [(3, gmsh.model.occ.addTorus(0, 0, 0, 2, 0.4))]), 0.1),
    "cup, wall 0.1": (lambda: cut([(3, gmsh.model.occ.addBox(0, 0, 0, 3, 2, 1.5))],
                                  [(3, gmsh.model.occ.addBox(0.1, 0.1, 0.1, 2.8, 1.8, 2))]), 0.1),
    "pipe tee, wall 0.05": (pipe_tee, 0.05),
    "flange, 6 bolt holes": (flange, 0.15),
    "L with a rib": (lambda: gusset([1.75]), 0.2),
    "L with two ribs": (lambda: gusset([0.75, 2.75]), 0.2),
    "box, 12 edges chamfered": (chamfered_box, 0.15),
    "shaft with a keyway": (lambda: cut([(3, gmsh.model.occ.addCylinder(0, 0, 0, 0, 0, 6, 1))],
                                        [(3, gmsh.model.occ.addBox(-0.25, 0.7, 1, 0.5, 0.5, 4))]), 0.15),
    "bowl, wall 0.2": (lambda: cut(cut([(3, gmsh.model.occ.addSphere(0, 0, 0, 2))],
                                       [(3, gmsh.model.occ.addSphere(0, 0, 0, 1.8))]),
                                   [(3, gmsh.model.occ.addBox(-3, -3, 0, 6, 6, 3))]), 0.1),
    "wheel, 4 spokes": (wheel, 0.1),
    "pocket, filleted": (filleted_pocket, 0.15),
    "boss at 45°": (lambda: fused((3, gmsh.model.occ.addBox(-2, -2, 0, 4, 4, 1)),
                                  (3, gmsh.model.occ.addCylinder(0, 0, 0, 0, 1.5, 1.5, 0.5))), 0.12),
    "plate, 3 ribs": (lambda: fused((3, gmsh.model.occ.addBox(0, 0, 0, 10, 6, 0.5)),
                                    *[(3, gmsh.model.occ.addBox(1 + 3 * k, 0, 0.5, 0.4, 6, 1.5)) for k in range(3)]), 0.15),
    "plate, crossed ribs": (lambda: fused((3, gmsh.model.occ.addBox(0, 0, 0, 6, 6, 0.5)),
                                          (3, gmsh.model.occ.addBox(0, 2.8, 0.5, 6, 0.4, 1.5)),
                                          (3, gmsh.model.occ.addBox(2.8, 0, 0.5, 0.4, 6, 1.5))), 0.15),
    "box, through slot": (lambda: cut([(3, gmsh.model.occ.addBox(0, 0, 0, 5, 3, 2))],
                                      [(3, gmsh.model.occ.addBox(1, 1, -1, 3, 1, 4))]), 0.15),
    "U channel": (lambda: cut([(3, gmsh.model.occ.addBox(0, 0, 0, 8, 3, 2))],
                              [(3, gmsh.model.occ.addBox(-1, 0.4, 0.4, 10, 2.2, 3))]), 0.15),
    "hex nut": (hex_nut, 0.1),
    "stepped shaft": (lambda: fused((3, gmsh.model.occ.addCylinder(0, 0, 0, 0, 0, 2, 1)),
                                    (3, gmsh.model.occ.addCylinder(0, 0, 2, 0, 0, 2, 0.7)),
                                    (3, gmsh.model.occ.addCylinder(0, 0, 4, 0, 0, 2, 0.4))), 0.1),
    "I beam": (lambda: fused((3, gmsh.model.occ.addBox(0, 0, 0, 10, 3, 0.4)),
                             (3, gmsh.model.occ.addBox(0, 0, 2.6, 10, 3, 0.4)),
                             (3, gmsh.model.occ.addBox(0, 1.3, 0.4, 10, 0.4, 2.2))), 0.15),
    "shaft, cross hole": (lambda: cut([(3, gmsh.model.occ.addCylinder(0, 0, 0, 0, 0, 5, 1))],
                                      [(3, gmsh.model.occ.addCylinder(-2, 0, 2.5, 4, 0, 0, 0.4))]), 0.12),
    "L with a rib, root filleted": (rib_filleted_root, 0.15),
    "boss, foot filleted": (boss_filleted, 0.12),
    "countersunk hole": (lambda: cut([(3, gmsh.model.occ.addBox(-2, -2, 0, 4, 4, 1))],
                                     [(3, gmsh.model.occ.addCylinder(0, 0, -1, 0, 0, 3, 0.3)),
                                      (3, gmsh.model.occ.addCone(0, 0, 0.6, 0, 0, 0.41, 0.3, 0.7))]), 0.08),
    "shaft, ring groove": (lambda: cut([(3, gmsh.model.occ.addCylinder(0, 0, 0, 0, 0, 5, 1))],
                                       [(3, gmsh.model.occ.addTorus(0, 0, 2.5, 1, 0.15))]), 0.1),
    "plate, stadium slot": (stadium_slot, 0.1),
    "housing, wall 0.2, 2 ribs": (housing, 0.1),
    "fork": (lambda: fused((3, gmsh.model.occ.addBox(0, 0, 0, 2, 3, 0.8)),
                           (3, gmsh.model.occ.addBox(2, 0, 0, 4, 0.8, 0.8)),
                           (3, gmsh.model.occ.addBox(2, 2.2, 0, 4, 0.8, 0.8))), 0.15),
    "tube with a flange": (tube_flange, 0.08),
}

args, binary, extra = bench_args.parse(sys.argv[1:])
keep_dir = bench_args.take(args, "--write", None, what="a directory")
if keep_dir:
    os.makedirs(keep_dir, exist_ok=True)
gmsh.initialize()
gmsh.option.setNumber("General.Terminal", 0)
print(f"| shape | triangles | {outcome.HEADER} |")
print("|" + "---|" * (3 + outcome.HEADER.count("|")))
cleans = []
with tempfile.TemporaryDirectory() as tmp:
    for name, (build, size) in SHAPES.items():
        spath, rpath = os.path.join(tmp, "shape.stl"), os.path.join(tmp, "report.json")
        gmsh.model.add("shape")
        build()
        gmsh.model.occ.synchronize()
        gmsh.option.setNumber("Mesh.MeshSizeMax", size)
        gmsh.option.setNumber("Mesh.MeshSizeMin", 0.3 * size)
        gmsh.model.mesh.generate(2)
        gmsh.write(spath)
        gmsh.model.remove()
        if keep_dir:
            stem = "_".join("".join(c if c.isalnum() else " " for c in name).split())
            shutil.copyfile(spath, os.path.join(keep_dir, stem + ".stl"))
        r = subprocess.run([binary, "analyze", spath, "--report", rpath, "-q"] + extra,
                           capture_output=True, text=True)
        if r.returncode != 0:
            print(f"| {name} | failed: {r.stderr.strip()[:120]} |")
            cleans.append(False)
            continue
        d = json.load(open(rpath))
        cleans.append(d["clean"])
        print(f"| {name} | {d['input']['triangles']:,} | {outcome.cells(d)} |")
gmsh.finalize()
print(f"\n{sum(cleans)} of {len(cleans)} clean.")
