#!/usr/bin/env python3
"""Call every function of the Python package with hostile arguments, one argument at a time,
and report every call that crashes the interpreter, hangs, or ends in lyra.InternalError (a
panic caught at the boundary): bad arguments must raise a clear error, never take Python down.

Each keyword of lyra.run, bounds, design, desat_solve, campaign, campaign_columns,
campaign_outputs and campaign_runs gets in turn None, -1, 0, 2**64, -2**63, nan, inf, 1e308,
-0.0, "x", b"x", [], [1.0], [[1.0]], {}, object(), a list that holds itself, a generator that
raises, an object whose __float__ raises, numpy scalars and arrays, 10**9, a list of 10**5
floats, and endless iterables; the others keep sensible values. The calls run in a child
process that the parent restarts past a case that kills it or makes no progress within
--timeout seconds. Not part of the test command; each defect it finds becomes a test.

    scripts/probe-python-args.py [--python PY] [--timeout S]
"""
import argparse
import os
import queue
import subprocess
import sys
import threading

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), ".."))

CHILD = r'''
import itertools, math, sys
import numpy as np
import lyra
SC = sys.argv[2] + "/scenarios"
CAMP = SC + "/campaigns/fmu_loop_mc.toml"
looped = []
looped.append(looped)
def raising():
    raise RuntimeError("boom")
    yield 1
class BadFloat:
    def __float__(self):
        raise ZeroDivisionError("x")
HOSTILE = {
    "None": lambda: None, "-1": lambda: -1, "0": lambda: 0, "2**64": lambda: 2**64,
    "-2**63": lambda: -2**63, "nan": lambda: math.nan, "inf": lambda: math.inf,
    "1e308": lambda: 1e308, "-0.0": lambda: -0.0, "'x'": lambda: "x", "b'x'": lambda: b"x",
    "[]": lambda: [], "[1.0]": lambda: [1.0], "[[1.0]]": lambda: [[1.0]], "{}": lambda: {},
    "object()": object, "looped": lambda: looped, "raising generator": raising,
    "BadFloat": BadFloat, "np.nan": lambda: np.float64("nan"),
    "np.array": lambda: np.array([1.0, 2.0, 3.0]), "10**9": lambda: 10**9,
    "10**5 floats": lambda: [1.0] * 100_000, "itertools.count()": itertools.count,
    "range(10**12)": lambda: range(10**12),
}
rows = None
def sensible(fn):
    global rows
    if fn == "campaign_outputs" and rows is None:
        rows = lyra.campaign(CAMP, runs=range(0, 2))
    return {
        "run": dict(scenario=SC + "/quaternion_179.toml", base_dir=None, progress=None, max_output=1 << 30),
        "bounds": dict(inertia=[2, 3, 4], m_max=1e-4, k_a=1.0, k_w=5.0, knowledge_deg=None, bias_deg_h=None,
                       arw_deg_rt_h=None, gyro_hz=None, period_s=None, delay_s=None),
        "design": dict(inertia=[2, 3, 4], m_max=1e-4, attitude_rad=1e-3, rate_rad_s=2e-4, period_s=0.25,
                       delay_s=None, knowledge_deg=None, bias_deg_h=None, arw_deg_rt_h=None, gyro_hz=None),
        "desat_solve": dict(f=1.0, g=0.5, h=-0.3, theta_max_deg=20.0),
        "campaign": dict(spec=CAMP, runs=range(0, 2), threads=2, progress=None),
        "campaign_columns": dict(spec=CAMP, runs=range(0, 2), threads=2, progress=None),
        "campaign_outputs": dict(spec=CAMP, rows=rows, threads=2, wall_s=1.0),
        "campaign_runs": dict(spec=CAMP),
    }[fn]
FIRST = {"run": "scenario", "bounds": "inertia", "design": "inertia", "campaign": "spec",
         "campaign_columns": "spec", "campaign_outputs": "spec", "campaign_runs": "spec"}
CASES = [(fn, kw, h) for fn in ["run", "bounds", "design", "desat_solve", "campaign", "campaign_columns",
                                "campaign_outputs", "campaign_runs"]
         for kw in sensible(fn) for h in HOSTILE]
start = int(sys.argv[1])
print(f"TOTAL {len(CASES)}", flush=True)
for i, (fn, kw, h) in enumerate(CASES):
    if i < start:
        continue
    print(f"CASE {i} lyra.{fn}({kw}={h})", flush=True)
    args = sensible(fn)
    args[kw] = HOSTILE[h]()
    first = FIRST.get(fn)
    positional = [args.pop(first)] if first else []
    try:
        getattr(lyra, fn)(*positional, **args)
    except lyra.InternalError as e:
        print(f"INTERNAL {e}", flush=True)
    except Exception:
        pass
print("DONE", flush=True)
'''


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--python", default=os.path.join(ROOT, ".venv", "bin", "python"))
    ap.add_argument("--timeout", type=float, default=60.0)
    args = ap.parse_args()
    start, bad, total = 0, 0, None
    while True:
        child = subprocess.Popen([args.python, "-c", CHILD, str(start), ROOT], stdout=subprocess.PIPE,
                                 stderr=subprocess.DEVNULL, text=True)
        lines = queue.Queue()
        threading.Thread(target=lambda: [lines.put(l.rstrip("\n")) for l in child.stdout] + [lines.put(None)],
                         daemon=True).start()
        case, done = None, False
        while True:
            try:
                line = lines.get(timeout=args.timeout)
            except queue.Empty:
                child.kill()  # no progress: a hang
                break
            if line is None:
                break
            if line.startswith("TOTAL "):
                total = int(line.split()[1])
            elif line.startswith("CASE "):
                case = line
            elif line.startswith("INTERNAL"):
                bad += 1
                print(f"{case}: {line}", flush=True)
            elif line == "DONE":
                done = True
        child.wait()
        if done:
            break
        # The child died or stalled on `case`: report it and go on past it.
        bad += 1
        what = "hung" if child.returncode == -9 else f"died (exit {child.returncode})"
        print(f"{case}: {what}", flush=True)
        if case is None:
            break
        start = int(case.split()[1]) + 1
    print(f"{total} calls, {bad} crashed, hung or panicked")
    sys.exit(1 if bad else 0)


if __name__ == "__main__":
    main()
