#!/usr/bin/env python3
"""Table III of one or more `graspforge evaluate` reports, beside the paper's, and issue 13's orderings.

  scripts/table3.py EVAL/a/report.json [EVAL/b/report.json ...] [--out table3.md]

Rows in the paper's order (then any other system the reports hold), columns per object (the reports'
order: the test object first) and total, each "ours [95% Wilson interval] (paper)". Below the table, each
ordering of issue 13's "Done when", measured on these reports: holds, does not hold, or not measured (a
system missing), with the paired comparison of the two systems' trials view by view (sign test). A strict
ordering (< or >) that holds by the totals while the sign test cannot tell the two systems apart
(p >= 0.05) says "holds by the totals only, a tie by the paired test".
Standard library only.
"""
import argparse
import json
import math
import os
import sys

# Yang et al., Table III (success %, per object and total); GPD only as a total ("GPD: 55%").
PAPER = {
    "naive + visible": ([73, 60, 88, 75, 30], 70),
    "library + visible": ([93, 78, 98, 98, 81], 92),
    "naive + srnet": ([66, 47, 2, 38, 9], 59),
    "gpnet + none": ([69, 100, 100, 98, 68], 76),
    "gpnet + visible": ([79, 81, 98, 95, 63], 81),
    "gpnet + srnet": ([82, 98, 100, 98, 68], 84),
    "gpnet + library": ([82, 98, 100, 98, 83], 86),
    "library + srnet": ([79, 70, 96, 88, 73], 80),
    "gpd + none": (None, 55),
}
PAPER_OBJECTS = ["sugar", "cracker", "pudding", "gelatin", "potted_meat"]
ORDER = ["naive + visible", "gpd + none", "library + visible", "library + none", "naive + srnet", "gpnet + none",
         "gpnet + visible", "gpnet + srnet", "gpnet + library", "library + srnet", "gpnet + srnet+orient",
         "library + srnet+orient", "library + library"]
KEEP = 0.97  # library proposals keep this share of Library + None under every refinement, on every object
ALPHA = 0.05  # a strict ordering that the paired sign test cannot tell from a tie at this level is flagged


def load(paths):
    """The reports' Table III rows by system, their objects, and each trial's outcome by (system, sample)."""
    rows, objects, trials = {}, [], {}
    for p in paths:
        with open(p) as f:
            report = json.load(f)
        t = report["table3"]
        for res in report.get("results", []):
            if "success" in res:
                trials[(res["proposal"] + " + " + res["refine"], res["id"])] = bool(res["success"])
        for o in t["objects"]:
            if o not in objects:
                objects.append(o)
        for r in t["rows"]:
            if r["key"] in rows:
                raise SystemExit(f"error: {p}: system '{r['key']}' is in two reports")
            rows[r["key"]] = r
    return rows, objects, trials


def sign_test_p(wins, losses):
    """Two-sided exact sign test on the discordant views: the chance of a split at least this uneven if
    neither system were better."""
    n, k = wins + losses, min(wins, losses)
    if n == 0:
        return 1.0
    tail = sum(math.comb(n, i) for i in range(k + 1)) / 2 ** n
    return min(1.0, 2 * tail)


def paired(trials, a, b):
    """Views both systems ran: a lifted and b did not, b lifted and a did not. evaluate draws every
    system's physics on a view from the same stream, so the two trials differ only by their grasps."""
    ids = [i for (k, i) in trials if k == a and (b, i) in trials]
    wins = sum(trials[(a, i)] and not trials[(b, i)] for i in ids)
    losses = sum(trials[(b, i)] and not trials[(a, i)] for i in ids)
    return len(ids), wins, losses


def cell(rate, paper):
    if rate is None:
        return "-"
    lo, hi = rate["ci95"]
    s = f"{100 * rate['rate']:.1f} [{100 * lo:.0f}, {100 * hi:.0f}]"
    return s + (f" ({paper})" if paper is not None else "")


def table(rows, objects):
    keys = [k for k in ORDER if k in rows] + sorted(k for k in rows if k not in ORDER)
    out = ["| system | " + " | ".join(objects) + " | total | failures |",
           "|---|" + "---|" * (len(objects) + 2)]
    for k in keys:
        r = rows[k]
        paper_obj, paper_total = PAPER.get(k, (None, None))
        cells = []
        for o in objects:
            p = paper_obj[PAPER_OBJECTS.index(o)] if paper_obj and o in PAPER_OBJECTS else None
            cells.append(cell(r["per_object"].get(o), p))
        tot = cell(r["total"], paper_total) + f" {r['total']['successes']}/{r['total']['trials']}"
        fails = ", ".join(f"{n} {c}" for n, c in sorted(r.get("failures", {}).items(), key=lambda x: -x[1])) or "-"
        out.append(f"| {r['system']} | " + " | ".join(cells) + f" | {tot} | {fails} |")
    return out


def orderings(rows, objects, trials=None):
    trials = trials or {}
    def total(k):
        return rows[k]["total"]["rate"] if k in rows else None

    def fmt(k):
        return f"{k} {100 * total(k):.1f}" if total(k) is not None else f"{k} (not measured)"

    def check(name, keys, ok, strict):
        """`strict`: the ordering claims one system is better (< or >), which the totals alone can show by
        a view or two; where the paired test cannot tell the two apart (p >= ALPHA) the line says so, so
        that a tie is not read as a ranking. A non-strict ordering (<=, >=) is met by a tie."""
        vals = [total(k) for k in keys]
        if any(v is None for v in vals):
            return f"- not measured: {name} ({', '.join(fmt(k) for k in keys)})"
        (lo0, hi0), (lo1, hi1) = (rows[k]["total"]["ci95"] for k in keys)
        overlap = "; the 95% intervals overlap" if lo0 <= hi1 and lo1 <= hi0 else ""
        n, w, l = paired(trials, keys[1], keys[0])
        p = sign_test_p(w, l)
        pair = (f"; paired on {n} views: {keys[1]} alone lifts {w}, {keys[0]} alone {l}, sign test p = "
                f"{p:.2g}") if n else ""
        verdict = "holds" if ok(*vals) else "does not hold"
        if verdict == "holds" and strict and n and p >= ALPHA:
            verdict = f"holds by the totals only, a tie by the paired test (p >= {ALPHA:g})"
        return f"- {verdict}: {name} ({', '.join(fmt(k) for k in keys)}{overlap}{pair})"

    out = [
        check("GPNet + None < GPNet + Visible", ["gpnet + none", "gpnet + visible"], lambda a, b: a < b, True),
        check("GPNet + Visible < GPNet + SRNet", ["gpnet + visible", "gpnet + srnet"], lambda a, b: a < b, True),
        check("GPNet + SRNet <= GPNet + Library", ["gpnet + srnet", "gpnet + library"], lambda a, b: a <= b, False),
        check("full system above Naive + Visible", ["gpnet + srnet", "naive + visible"], lambda a, b: a > b, True),
        check("full system above Naive + SRNet", ["gpnet + srnet", "naive + srnet"], lambda a, b: a > b, True),
        check("srnet+orient >= srnet (GPNet)", ["gpnet + srnet+orient", "gpnet + srnet"], lambda a, b: a >= b, False),
        check("srnet+orient >= srnet (Library)", ["library + srnet+orient", "library + srnet"], lambda a, b: a >= b, False),
    ]
    base = rows.get("library + none")
    refined = [k for k in rows if k.startswith("library + ") and k != "library + none"]
    if base is None or not refined:
        out.append(f"- not measured: Library proposals keep >= {KEEP:.0%} of Library + None")
        return out
    misses = []
    for k in sorted(refined):
        for o in objects:
            b, r = base["per_object"].get(o), rows[k]["per_object"].get(o)
            if b and r and r["rate"] < KEEP * b["rate"]:
                misses.append(f"{k} on {o}: {100 * r['rate']:.1f} against {100 * b['rate']:.1f}")
    out.append(f"- {'holds' if not misses else 'does not hold'}: Library proposals keep >= {KEEP:.0%} of "
               f"Library + None under every refinement ({', '.join(refined)}) on every object"
               + (f"; misses: {'; '.join(misses)}" if misses else ""))
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("reports", nargs="+", help="report.json files of graspforge evaluate")
    ap.add_argument("--out", help="write the markdown here (default: stdout)")
    args = ap.parse_args()
    rows, objects, trials = load(args.reports)
    md = ["## Table III: grasp success in physics (%, [95% Wilson interval], (the paper's))", ""]
    md += table(rows, objects)
    md += ["", "## Issue 13's orderings", "",
           "Each with the totals, whether their 95% intervals overlap and, where the reports hold both systems'",
           "trials, the paired comparison: the views on which only one of the two lifted (the same view's",
           "trials share their physics perturbation) and the two-sided sign test on them.", ""]
    md += orderings(rows, objects, trials)
    md += ["", "Reports: " + ", ".join(os.path.relpath(p, os.path.dirname(os.path.abspath(args.out)))
                                        if args.out else p for p in args.reports)]
    text = "\n".join(md) + "\n"
    if args.out:
        with open(args.out, "w") as f:
            f.write(text)
    else:
        sys.stdout.write(text)


if __name__ == "__main__":
    main()
