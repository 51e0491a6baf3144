#!/usr/bin/python3
"""Rebuilds data/bracket.stl, the bundled default part: an L bracket with a hole,
meshed by Gmsh's OpenCASCADE kernel at size 3 (binary STL).
usage: scripts/make-default-part.py [OUT.stl]  (needs Debian's python3-gmsh)"""
import sys
import gmsh

out = sys.argv[1] if len(sys.argv) > 1 else "data/bracket.stl"
gmsh.initialize()
gmsh.option.setNumber("General.Terminal", 0)
occ = gmsh.model.occ
foot = occ.addBox(0, 0, 0, 80, 40, 10)
wall = occ.addBox(0, 0, 0, 10, 40, 60)
body = occ.fuse([(3, foot)], [(3, wall)])[0]
hole = occ.addCylinder(50, 20, -1, 0, 0, 12, 7)
occ.cut(body, [(3, hole)])
occ.synchronize()
gmsh.option.setNumber("Mesh.MeshSizeMax", 3.0)
gmsh.option.setNumber("Mesh.MeshSizeMin", 1.5)
gmsh.option.setNumber("Mesh.Binary", 1)
gmsh.model.mesh.generate(2)
gmsh.write(out)
gmsh.finalize()
