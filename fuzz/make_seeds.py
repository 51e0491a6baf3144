#!/usr/bin/env python3
"""Writes the seed corpus of the fuzz targets: a few small, valid and nearly
valid surfaces per format, into OUTDIR/{stl,obj,off,ply}/. Deterministic."""
import os
import struct
import sys

TET_V = [(0, 0, 0), (1, 0, 0), (0, 1, 0), (0, 0, 1)]
TET_F = [(0, 2, 1), (0, 1, 3), (0, 3, 2), (1, 2, 3)]
CUBE_V = [(x, y, z) for z in (0, 1) for y in (0, 1) for x in (0, 1)]
CUBE_Q = [(0, 2, 3, 1), (4, 5, 7, 6), (0, 1, 5, 4), (2, 6, 7, 3), (0, 4, 6, 2), (1, 3, 7, 5)]
CUBE_T = [t for q in CUBE_Q for t in ((q[0], q[1], q[2]), (q[0], q[2], q[3]))]


def ascii_stl(v, f, name="part", normal=True, upper=False):
    k = (lambda s: s.upper()) if upper else (lambda s: s)
    out = [k("solid") + " " + name]
    for t in f:
        out.append(("  " + k("facet normal") + " 0 0 1") if normal else "  " + k("facet"))
        out.append("    " + k("outer loop"))
        for i in t:
            out.append("      " + k("vertex") + " %r %r %r" % tuple(float(c) for c in v[i]))
        out += ["    " + k("endloop"), "  " + k("endfacet")]
    out.append(k("endsolid") + " " + name)
    return ("\n".join(out) + "\n").encode()


def binary_stl(v, f, header=b"hexsort"):
    b = header.ljust(80, b"\0")[:80] + struct.pack("<I", len(f))
    for t in f:
        b += struct.pack("<3f", 0, 0, 0)
        for i in t:
            b += struct.pack("<3f", *v[i])
        b += b"\0\0"
    return b


def obj(v, faces, negative=False, slashes=False, extras=False):
    out = ["# seed", "o part"] if extras else []
    for p in v:
        out.append("v %r %r %r" % tuple(float(c) for c in p))
    if extras:
        out += ["vn 0 0 1", "vt 0 0", "g side", "usemtl m", "s off"]
    n = len(v)
    for q in faces:
        refs = [(i - n if negative else i + 1) for i in q]
        if slashes:
            words = ["%d/1/1" % r for r in refs]
        else:
            words = [str(r) for r in refs]
        out.append("f " + " ".join(words))
    if extras:
        out.insert(len(v) + 2, "f " + str(1) + " \\")
        out.insert(len(v) + 3, str(2) + " " + str(3))
    return ("\n".join(out) + "\n").encode()


def off(v, faces, keyword="OFF", same_line=False, comments=False):
    out = ["# seed"] if comments else []
    counts = "%d %d 0" % (len(v), len(faces))
    if keyword and same_line:
        out.append(keyword + " " + counts)
    else:
        if keyword:
            out.append(keyword)
        out.append(counts)
    for p in v:
        line = "%r %r %r" % tuple(float(c) for c in p)
        if keyword.startswith("C"):
            line += " 0.5 0.5 0.5 1"
        out.append(line)
    for q in faces:
        out.append(str(len(q)) + " " + " ".join(map(str, q)))
    return ("\n".join(out) + "\n").encode()


def ply_ascii(v, faces, extra=False):
    h = ["ply", "format ascii 1.0", "comment seed", "element vertex %d" % len(v),
         "property float x", "property float y", "property float z"]
    if extra:
        h.append("property uchar red")
    h += ["element face %d" % len(faces), "property list uchar int vertex_indices"]
    if extra:
        h += ["element edge 1", "property int vertex1", "property int vertex2"]
    h.append("end_header")
    body = []
    for p in v:
        body.append("%r %r %r" % tuple(float(c) for c in p) + (" 7" if extra else ""))
    for q in faces:
        body.append(str(len(q)) + " " + " ".join(map(str, q)))
    if extra:
        body.append("0 1")
    return ("\n".join(h + body) + "\n").encode()


def ply_binary(v, faces, double=False, extra=False):
    t = "double" if double else "float"
    h = ["ply", "format binary_little_endian 1.0", "element vertex %d" % len(v),
         "property %s x" % t, "property %s y" % t, "property %s z" % t]
    if extra:
        h += ["property list uchar float normal"]
    h += ["element face %d" % len(faces), "property list uchar int vertex_indices", "end_header"]
    b = ("\n".join(h) + "\n").encode()
    for p in v:
        b += struct.pack("<3d" if double else "<3f", *p)
        if extra:
            b += struct.pack("<B3f", 3, 0, 0, 1)
    for q in faces:
        b += struct.pack("<B", len(q)) + struct.pack("<%di" % len(q), *q)
    return b


def main():
    out = sys.argv[1] if len(sys.argv) > 1 else "seeds"
    seeds = {
        "stl": [ascii_stl(TET_V, TET_F), ascii_stl(CUBE_V, CUBE_T, normal=False, upper=True),
                ascii_stl(TET_V, TET_F, name="") + ascii_stl(TET_V, TET_F, name="b"),
                binary_stl(TET_V, TET_F), binary_stl(CUBE_V, CUBE_T, header=b"solid binary")],
        "obj": [obj(TET_V, TET_F), obj(CUBE_V, CUBE_Q, negative=True), obj(CUBE_V, CUBE_T, slashes=True, extras=True)],
        "off": [off(TET_V, TET_F), off(CUBE_V, CUBE_Q, keyword="COFF", comments=True),
                off(TET_V, TET_F, same_line=True), off(TET_V, TET_F, keyword="")],
        "ply": [ply_ascii(TET_V, TET_F), ply_ascii(CUBE_V, CUBE_Q, extra=True), ply_binary(TET_V, TET_F),
                ply_binary(CUBE_V, CUBE_Q, double=True, extra=True)],
    }
    for fmt, files in seeds.items():
        d = os.path.join(out, fmt)
        os.makedirs(d, exist_ok=True)
        for i, data in enumerate(files):
            with open(os.path.join(d, "seed%d.%s" % (i, fmt)), "wb") as f:
                f.write(data)


if __name__ == "__main__":
    main()
