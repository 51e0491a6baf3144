#!/usr/bin/python3
"""Whether two hexsort builds give the same reports: `hexsort analyze` of each
build on each part (with --placements, on each of bench/placements.py's
placements of it too), the two JSON reports compared without their `timings`,
floats exactly; where they differ, the area in extrusion pairs and in the
largest patch of each. A change meant only to be faster must leave every one the same.
Two analyses run at a time. Exits 1 when any report differs or a run fails.
`--ignore KEY,...` leaves those keys out too (a key the newer build adds; `a.b` for key b
of object a).
usage: bench/same_reports.py BUILD_A BUILD_B [PART.stl ...] [--placements] [--ignore KEYS] [-- extra analyze options]
(default parts: every .stl of ../shared/models)"""
import concurrent.futures
import json
import os
import sys
import tempfile

import bench_args
import outcome
import placements


def report(binary, part, path, extra, ignored=()):
    """The report of `binary` on `part` without its timings (nor the keys
    `ignored`), or the error's first line."""
    d, error = outcome.analyze(binary, part, path, extra)
    if error:
        return None, error
    for key in ("timings",) + tuple(ignored):
        *outer, last = key.split(".")  # a dotted key names a nested one
        inner = d
        for k in outer:
            inner = inner.get(k, {}) if isinstance(inner, dict) else {}
        if isinstance(inner, dict):
            inner.pop(last, None)
    return d, None


def shares(da, db):
    """How two differing reports differ in structure: the area in extrusion
    pairs and in the largest patch, A then B."""
    def pct(d, key):
        return f"{100 * d.get('patches', {}).get(key, 0):.0f}%"
    return (f"paired {pct(da, 'paired_area_share')} → {pct(db, 'paired_area_share')}, "
            f"largest patch {pct(da, 'largest_area_share')} → {pct(db, 'largest_area_share')}")


def main():
    argv = sys.argv[1:]
    with_placements = "--placements" in argv
    if with_placements:
        argv.remove("--placements")
    ignored = tuple(k for k in bench_args.take(argv, "--ignore", "", what="keys").split(",") if k)
    args, _, extra = bench_args.parse(argv)
    if len(args) < 2:
        sys.exit(__doc__.strip().splitlines()[-2])
    a, b, parts = args[0], args[1], args[2:]
    if not parts:
        folder = "../shared/models"
        parts = sorted(os.path.join(folder, f) for f in os.listdir(folder) if f.endswith(".stl"))
    differ = 0
    runs = 0
    with tempfile.TemporaryDirectory() as tmp, concurrent.futures.ThreadPoolExecutor(2) as pool:
        for part in parts:
            cases = (placements.placements_of(part, tmp) if with_placements
                     else [("as given", part)])
            for placement, path in cases:
                name = os.path.basename(part)[:-4] + ("" if placement == "as given" else f" ({placement})")
                ra = pool.submit(report, a, path, os.path.join(tmp, "a.json"), extra, ignored)
                rb = pool.submit(report, b, path, os.path.join(tmp, "b.json"), extra, ignored)
                (da, ea), (db, eb) = ra.result(), rb.result()
                runs += 1
                if ea or eb:
                    differ += 1
                    print(f"FAILED {name}: {ea or ''} | {eb or ''}", flush=True)
                    continue
                same = da == db
                differ += not same
                print(f"{'same' if same else 'DIFF'} {name} (clean: {da.get('clean')}, {db.get('clean')})"
                      + ("" if same else "; " + shares(da, db)), flush=True)
    print(f"{runs - differ} of {runs} the same")
    sys.exit(1 if differ else 0)


if __name__ == "__main__":
    main()
