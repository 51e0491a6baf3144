#!/usr/bin/python3
"""Builds a few CAD-like parts with gmsh's OpenCASCADE kernel (surfaces of
revolution facing themselves, fillets, a cavity, holes), runs `hexsort
analyze` on each and prints a Markdown table: whether each ends clean and
what is left. None of them is in ../shared/models: they check the repair on
shapes the corpus lacks.
Needs Debian's python3-gmsh (apt-get install python3-gmsh).
usage: bench/shapes.py [--hexsort build/hexsort] [-- extra analyze options]"""
import json, os, subprocess, sys, tempfile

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
    gmsh.model.occ.cut(outer, inner)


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
}

args, binary, extra = bench_args.parse(sys.argv[1:])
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
