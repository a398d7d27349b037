#!/usr/bin/env python3
"""Compare two sets of `lyra run` outputs, scenario by scenario.

    scripts/compare-outputs.py DIR_A DIR_B [--tol 1e-12]

Each DIR holds one folder per scenario (as scripts/compare-outputs.sh writes them). For each
scenario it compares timeseries.csv (rows matched by t; the largest absolute difference of any
value) and summary.json (every number, leaving out wall-clock figures). What B adds (columns,
rows, summary fields) is listed, not failed: the output schema grows by adding. It prints one
line per scenario: `identical`, `within TOL` with the largest difference, or what differs.
Exit code 1 when any scenario differs by more than TOL, or loses a column, row or field.
"""
import csv
import json
import math
import pathlib
import sys

# Figures that measure the machine, not the simulation.
WALL = {"sim_wall_s", "us_per_step", "wall_s"}


def read_csv(path):
    with open(path) as f:
        rows = list(csv.reader(f))
    return rows[0], [[float(v) for v in r] for r in rows[1:]]


def numbers(value, prefix=""):
    """Flatten a JSON value into {path: leaf}."""
    out = {}
    if isinstance(value, dict):
        for k, v in value.items():
            if k in WALL:
                continue
            out.update(numbers(v, f"{prefix}.{k}" if prefix else k))
    elif isinstance(value, list):
        for i, v in enumerate(value):
            out.update(numbers(v, f"{prefix}[{i}]"))
    else:
        out[prefix] = value
    return out


def diff(a, b):
    if isinstance(a, (int, float)) and isinstance(b, (int, float)) and not isinstance(a, bool):
        if math.isnan(a) and math.isnan(b):
            return 0.0
        if a == b:
            return 0.0
        return abs(a - b)
    return 0.0 if a == b else math.inf


def compare(a, b, tol):
    """(ok, text) for one scenario. Columns and summary fields that B adds are reported, not
    failed (the schema grows by adding); rows are matched by their time."""
    worst, where = 0.0, ""
    notes, added = [], []
    ca, ra = read_csv(a / "timeseries.csv")
    cb, rb = read_csv(b / "timeseries.csv")
    lost = [c for c in ca if c not in cb]
    if lost:
        return False, f"columns missing in B: {lost}"
    added += [f"column {c}" for c in cb if c not in ca]
    at = {row[cb.index("t")]: row for row in rb}
    matched = 0
    for i, x in enumerate(ra):
        y = at.get(x[ca.index("t")])
        if y is None:
            continue
        matched += 1
        for name, u in zip(ca, x):
            d = diff(u, y[cb.index(name)])
            if d > worst:
                worst, where = d, f"timeseries.csv t = {x[0]:g} {name}"
    if matched < len(ra):
        notes.append(f"{len(ra) - matched} of A's rows have no row at the same t in B")
    if len(rb) > matched:
        added.append(f"{len(rb) - matched} rows")
    sa = numbers(json.loads((a / "summary.json").read_text()))
    sb = numbers(json.loads((b / "summary.json").read_text()))
    only_b = sorted(k for k in sb if k not in sa)
    if only_b:
        heads = sorted({k.split("[")[0] for k in only_b})
        added.append(f"{len(only_b)} summary values under {', '.join(heads)}")
    for k in sorted(sa):
        if k not in sb:
            notes.append(f"summary.json: {k} missing in B")
            continue
        d = diff(sa[k], sb[k])
        if d > worst:
            worst, where = d, f"summary.json {k}"
    tail = f" (B adds {'; '.join(added)})" if added else ""
    if notes:
        return False, "; ".join(notes) + tail
    if worst == 0.0:
        return True, "identical" + tail
    if worst <= tol:
        return True, f"within {tol:g}: largest difference {worst:.3e} at {where}" + tail
    return False, f"largest difference {worst:.3e} at {where}" + tail


def main():
    args = sys.argv[1:]
    tol = 1e-12
    if "--tol" in args:
        i = args.index("--tol")
        tol = float(args[i + 1])
        del args[i : i + 2]
    if len(args) != 2:
        print(__doc__, file=sys.stderr)
        return 2
    a, b = map(pathlib.Path, args)
    bad = 0
    for d in sorted(p for p in a.iterdir() if (p / "summary.json").exists()):
        other = b / d.name
        if not (other / "summary.json").exists():
            print(f"{d.name}: missing in {b}")
            bad += 1
            continue
        ok, text = compare(d, other, tol)
        bad += not ok
        print(f"{d.name}: {text}")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
