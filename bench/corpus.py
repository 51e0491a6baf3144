#!/usr/bin/python3
"""Runs `hexsort analyze` on every part of a folder and prints a Markdown table
of the sorting figures (the README's corpus table).
usage: bench/corpus.py [MODELS_DIR] [--hexsort build/hexsort] [-- extra analyze options]"""
import json, os, subprocess, sys, tempfile

import bench_args

args, binary, extra = bench_args.parse(sys.argv[1:])
folder = args[0] if args else "../shared/models"
parts = sorted(f for f in os.listdir(folder) if f.endswith(".stl"))
print("| part | triangles | tets | Steiner | 64 | 54 | 34 | 144 | prisms (face comp.) | reg/loop/deg/knife | <3 tets | patches | ext/edge/capt | largest patch % | paired % | pairs | repairs | rounds | degeneracies left | distance % | clean | s |")
print("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|")
with tempfile.TemporaryDirectory() as tmp:
    for part in parts:
        rpath = os.path.join(tmp, part + ".json")
        r = subprocess.run([binary, "analyze", os.path.join(folder, part), "--report", rpath, "-q"] + extra,
                           capture_output=True, text=True)
        if r.returncode != 0:
            print(f"| {part} | failed: {r.stderr.strip()[:120]} |")
            continue
        d = json.load(open(rpath))
        L = d["labels"]; P = d["prisms"]; Q = d["patches"]
        left = sum(v for k, v in d["degeneracies"].items())
        surf = d.get("surface", {}).get("triangles", d["input"]["triangles"])
        dist = d.get("surface", {}).get("distance_to_input_relative", 0.0)
        # The acceptance, as the report states it: no captive patch, no
        # prism under 3 tets, every rail ends on a 64/34/144 vertex or closes,
        # within the distance budget (0.1% of the input's diagonal).
        clean = d["clean"]
        print(f"| {part[:-4]} | {surf:,} | {d['delaunay']['tets']:,} | {d['delaunay']['steiner_points']} | "
              f"{L.get('64', 0)} | {L.get('54', 0):,} | {L.get('34', 0):,} | {L.get('144', 0):,} | "
              f"{P['primary']:,} ({P['face_components']:,}) | {P['regular']}/{P['loop']}/{P['degenerate']}/{P['knife']} | "
              f"{P['under_3_tets']:,} | {Q['total']:,} | {Q['extrusion']}/{Q['edge']}/{Q['captive']} | "
              f"{100 * Q.get('largest_area_share', 0):.0f} | {100 * Q.get('paired_area_share', 0):.0f} | "
              f"{d['extrusion_pairs']} | {sum(d.get('repairs', {}).values()):,} | {d.get('repair_rounds', 0)} | "
              f"{left:,} | {100 * dist:.3f} | {'yes' if clean else 'no'} | {d['timings']['total']:.2f} |")
