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
- `cracked`: every part of ../shared/models as an exporter that tessellates
  each CAD face alone writes it: the faces (split at the 30 degree feature
  lines) after the first get their own copies of their feature-line vertices,
  1e-7 of the diagonal off in a random direction (seed 1), as an OBJ. The
  analysis must refuse it as open and name the weld that closes it; the row is
  the analysis with that `--weld` (a part with no feature line has no crack).
- `t-junctions`: as `cracked`, and where two faces meet, the triangles of the
  one numbered higher divide their shared edge at its midpoint (each its first
  such edge), which the other face does not: a crack with T-junctions, as
  exporters that tessellate each face to its own tolerance write. The same
  refusal and row as `cracked`.
usage: bench/exports.py [gmsh] [rounded] [cracked] [t-junctions] [--hexsort build/hexsort] [-- extra analyze options]
(default: all four)"""
import os, re, sys, tempfile

import numpy as np

import bench_args
import outcome
import placements

MODELS = "../shared/models"
TOOLS = "../shared/tools"
GMSH_VARIANTS = [(0.75, 6), (1.5, 6), (2.0, 6), (1.0, 1), (1.0, 5)]  # (size factor, algorithm)
ALGORITHMS = {1: "MeshAdapt", 5: "Delaunay", 6: "Frontal-Delaunay"}
FAMILIES = ["gmsh", "rounded", "cracked", "t-junctions"]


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


def reader_numbered(tris):
    """Vertices and triangles of `tris` (n x 3 x 3) with equal points merged,
    numbered by first appearance, as hexsort's readers number them."""
    flat = tris.reshape(-1, 3)
    unique, first, inverse = np.unique(flat, axis=0, return_index=True, return_inverse=True)
    order = np.argsort(first)
    rank = np.empty_like(order)
    rank[order] = np.arange(len(order))
    return unique[order], rank[inverse.reshape(-1)].reshape(-1, 3)


def face_patches(points, triangles, degrees=30.0):
    """A face number per triangle: components of triangles joined across
    edges that turn by less than `degrees`."""
    n = np.cross(points[triangles[:, 1]] - points[triangles[:, 0]],
                 points[triangles[:, 2]] - points[triangles[:, 0]])
    n /= np.linalg.norm(n, axis=1)[:, None]
    edges = np.sort(np.concatenate([triangles[:, [0, 1]], triangles[:, [1, 2]], triangles[:, [2, 0]]]), axis=1)
    owner = np.tile(np.arange(len(triangles)), 3)
    order = np.lexsort((edges[:, 1], edges[:, 0]))
    edges, owner = edges[order], owner[order]
    a, b = owner[0::2], owner[1::2]  # closed and manifold: each edge twice
    smooth = np.einsum("ij,ij->i", n[a], n[b]) > np.cos(np.radians(degrees))
    parent = list(range(len(triangles)))

    def find(x):
        while parent[x] != x:
            parent[x] = parent[parent[x]]
            x = parent[x]
        return x
    for s, t in zip(a[smooth], b[smooth]):
        rs, rt = find(s), find(t)
        if rs != rt:
            parent[max(rs, rt)] = min(rs, rt)
    roots = [find(t) for t in range(len(triangles))]
    number = {r: i for i, r in enumerate(sorted(set(roots)))}
    feature_vertices = np.unique(edges[0::2][~smooth])
    return np.array([number[r] for r in roots]), feature_vertices


def write_cracked(path, tris, relative, seed=1, t_junctions=False):
    """`tris` as an OBJ whose faces after the first have their own copies of
    their feature-line vertices, `relative` of the diagonal off. With
    `t_junctions`, each triangle of a face that shares an edge with a face
    numbered lower is split at that edge's midpoint (its first such edge), on
    its own side only. Returns the number of copies."""
    points, triangles = reader_numbered(tris)
    face, feature_vertices = face_patches(points, triangles)
    on_feature = np.zeros(len(points), bool)
    on_feature[feature_vertices] = True
    diagonal = np.linalg.norm(points.max(0) - points.min(0))
    rng = np.random.default_rng(seed)
    extra, out = [], triangles.copy()
    count = len(points)
    for f in range(1, face.max() + 1):
        members = np.where(face == f)[0]
        corners = np.unique(triangles[members])
        corners = corners[on_feature[corners]]
        copy = {int(v): count + i for i, v in enumerate(corners)}
        count += len(corners)
        d = rng.normal(size=(len(corners), 3))
        extra.append(points[corners] + d * (relative * diagonal / np.linalg.norm(d, axis=1)[:, None]))
        for t in members:
            out[t] = [copy.get(int(v), int(v)) for v in triangles[t]]
    all_points = np.concatenate([points] + extra)
    if t_junctions:
        all_points, out = split_shared_edges(all_points, out, triangles, face)
    with open(path, "w") as f:
        f.write("".join(f"v {x!r} {y!r} {z!r}\n" for x, y, z in all_points.tolist()))
        f.write("".join(f"f {a + 1} {b + 1} {c + 1}\n" for a, b, c in out.tolist()))
    return count - len(points)


def split_shared_edges(points, out, triangles, face):
    """`out` (the copies' triangles of `triangles`) with each triangle split
    at the midpoint of its first edge shared with a lower-numbered face."""
    faces_at = {}
    for t, tri in enumerate(triangles.tolist()):
        for i in range(3):
            faces_at.setdefault(tuple(sorted((tri[i], tri[(i + 1) % 3]))), []).append(int(face[t]))
    points, split = list(points), []
    for t, (tri, mine) in enumerate(zip(out.tolist(), triangles.tolist())):
        at = next((i for i in range(3)
                   if min(faces_at[tuple(sorted((mine[i], mine[(i + 1) % 3])))]) < face[t]), None)
        if at is None:
            split.append(tri)
            continue
        a, b, c = tri[at], tri[(at + 1) % 3], tri[(at + 2) % 3]
        points.append((np.asarray(points[a]) + np.asarray(points[b])) / 2)
        split += [[a, len(points) - 1, c], [len(points) - 1, b, c]]
    return np.array(points), np.array(split)


def cracked_exports(folder, t_junctions=False):
    """(part, variant, path) of each corpus part cracked along its feature lines."""
    for part in sorted(f for f in os.listdir(MODELS) if f.endswith(".stl")):
        name = part[:-4]
        path = os.path.join(folder, f"{name}_{'t_junctions' if t_junctions else 'cracked'}.obj")
        copies = write_cracked(path, placements.read_stl(os.path.join(MODELS, part)), 1e-7,
                               t_junctions=t_junctions)
        yield name, f"cracked{', T-junctions' if t_junctions else ''}, {copies} copies", path


def weld_hint(binary, part, report, extra):
    """The `--weld` value the refusal of a cracked part names, or None when it
    is not refused (no crack) or refused otherwise; and that first line."""
    d, error = outcome.analyze(binary, part, report, extra)
    if error is None:
        return None, None
    found = re.search(r"\(--weld ([0-9.e+-]+)\)", error)
    return (found.group(1) if found else None), error


def main():
    args, binary, extra = bench_args.parse(sys.argv[1:])
    families = args or FAMILIES
    for f in families:
        if f not in FAMILIES:
            sys.exit(f"exports.py: unknown family '{f}' ({', '.join(FAMILIES)})")
    print("| part | export | triangles | sorted | re-sized | " + outcome.HEADER + " |")
    print("|---" * (5 + outcome.HEADER.count("|") + 1) + "|")
    with tempfile.TemporaryDirectory() as tmp:
        for family in families:
            exports = {"gmsh": gmsh_exports, "rounded": rounded_exports, "cracked": cracked_exports,
                       "t-junctions": lambda f: cracked_exports(f, t_junctions=True)}[family](tmp)
            for name, variant, stl in exports:
                report = stl[:-4] + ".json"
                options = list(extra)
                if family in ("cracked", "t-junctions"):
                    weld, refusal = weld_hint(binary, stl, report, extra)
                    if refusal is not None and weld is None:
                        print(f"| {name} | {variant} | | refused without a weld: {refusal} |", flush=True)
                        continue
                    if weld is not None:
                        options += ["--weld", weld]
                        variant += f", --weld {weld}"
                d, error = outcome.analyze(binary, stl, report, options)
                if error:
                    print(f"| {name} | {variant} | | failed: {error} |", flush=True)
                    continue
                s = d["surface"]
                print(f"| {name} | {variant} | {d['input']['triangles']} | {s['triangles']} | "
                      f"{'yes' if s['resized'] else 'no'} | {outcome.cells(d)} |", flush=True)


if __name__ == "__main__":
    main()
