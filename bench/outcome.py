"""What the placement and shape tables print of one `hexsort analyze` report:
whether it ended clean and what is left, in the same columns."""
import json
import subprocess


HEADER = ("clean | captive | <3 tets | loose rail ends | distance % | largest patch % | "
          "paired % | rounds kept/run | single edits kept/tried | stretch kept/tried | s")


def cells(d):
    """The HEADER columns of report `d`, joined as a Markdown row's cells."""
    P, Q, D = d["prisms"], d["patches"], d["degeneracies"]
    polish = d.get("repair_polish", {})
    rounds_run = len(d.get("repair_degeneracies_per_round", [None])) - 1
    return (f"{'yes' if d['clean'] else 'no'} | {Q['captive']} | {P['under_3_tets']} | "
            f"{D.get('rails_with_loose_ends', 0)} | "
            f"{100 * d.get('surface', {}).get('distance_to_input_relative', 0.0):.3f} | "
            f"{100 * Q.get('largest_area_share', 0):.0f} | {100 * Q.get('paired_area_share', 0):.0f} | "
            f"{d.get('repair_rounds', 0)}/{rounds_run} | "
            f"{sum(polish.get('kept', {}).values())}/{polish.get('trials', 0)} | "
            f"{stretch(d.get('affine', {}))} | "
            f"{d['timings']['total']:.1f}")


def stretch(affine):
    """The attempt kept of those tried (`--affine-retries`), counted from 1."""
    tried = len(affine.get("attempts", [])) or 1
    return f"{affine.get('kept_attempt', 0) + 1}/{tried}"


def analyze(binary, part, report, extra=()):
    """`binary analyze part --report report -q extra...`: (the report as a
    dict, None), or (None, the first line of the error) when the run fails."""
    r = subprocess.run([binary, "analyze", part, "--report", report, "-q"] + list(extra),
                       capture_output=True, text=True)
    if r.returncode != 0:
        return None, (r.stderr.strip().splitlines() or [f"exit code {r.returncode}"])[0]
    return json.load(open(report)), None
