#!/usr/bin/env python3
"""Fly mutated scenarios through `lyra run` (or `lyra flight-config`), or mutated campaign files
through `lyra campaign`, and report every run that panics, aborts, dies by a signal or outlasts
its time: bad input must get a clear error (exit 2), never a crash or a hang.

Each number of each scenario given is set in turn to 0, -1, +-1e300, nan, inf, 1e-300 and 1e9;
each line is deleted; each value is replaced by [], [1.0], "x", true, {} and a ragged array; each
[[section]] is repeated 50 times; and optional keys a scenario leaves out (a command delay,
torque noise, friction, a gyro's scale factor and bias) are inserted with each of those numbers.
The run's duration is set to --duration (s) unless the mutation is of the duration itself; a
campaign's runs likewise to --runs. Not part of the test command (thousands of runs: about 20
minutes for every shipped scenario); each defect it finds becomes a test of its own.

    scripts/fuzz-scenarios.py [--lyra BIN] [--duration S] [--runs N] [--timeout S]
                              [--command run|flight-config|campaign] FILE...
"""

import argparse
import os
import re
import shutil
import subprocess
import sys
import tempfile

NUMBER = re.compile(r"(?<![\w.])-?\d+(\.\d+)?([eE][-+]?\d+)?(?![\w.])")
NUMBERS = ["0.0", "-1.0", "1e300", "-1e300", "nan", "inf", "1e-300", "1e9"]
VALUES = ["[]", "[1.0]", '"x"', "true", "{}", "[[1.0, 2.0], [3.0]]"]
OK_CODES = {0, 1, 2, 3}  # complete, failed, refused, violated
# Optional keys a scenario may leave out, inserted after their section's header with each of
# NUMBERS, so that a shipped scenario without them still has them tried.
INSERTS = {
    "[controller]": ["delay_s = {v}"],
    "[[wheels]]": ["torque_noise = {v}", "friction = {{ coulomb = {v}, viscous = 1e-6 }}"],
    "[gyro]": ["scale_factor_ppm = [{v}, 0.0, 0.0]", "bias_deg_h = [{v}, 0.0, 0.0]"],
}


def mutations(lines):
    """(label, lines) for every mutation of the scenario's lines."""
    for i, line in enumerate(lines):
        code = line.split("#")[0].strip()
        if not code:
            continue
        yield f"line {i + 1} deleted", lines[:i] + lines[i + 1 :]
        for template in INSERTS.get(code, []):
            for v in NUMBERS:
                added = template.format(v=v)
                yield f"after line {i + 1}: {added}", lines[: i + 1] + [added] + lines[i + 1 :]
        if code.startswith("[["):
            end = next((k for k in range(i + 1, len(lines)) if lines[k].strip().startswith("[")), len(lines))
            yield f"line {i + 1} {code} x50", lines[:end] + lines[i:end] * 50 + lines[end:]
            continue
        if "=" not in code or code.startswith("["):
            continue
        key = code.split("=", 1)[0]
        for v in VALUES:
            yield f"line {i + 1}: {key}= {v}", lines[:i] + [f"{key}= {v}"] + lines[i + 1 :]
        for m in NUMBER.finditer(line.split("#")[0]):
            for v in NUMBERS:
                new = line[: m.start()] + v + line[m.end() :]
                yield f"line {i + 1}: {new.strip()}", lines[:i] + [new] + lines[i + 1 :]


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("scenarios", nargs="+")
    ap.add_argument("--lyra", default=os.path.join(os.path.dirname(__file__), "..", "target", "release", "lyra"))
    ap.add_argument("--duration", default="20.0")
    ap.add_argument("--timeout", type=float, default=60.0)
    ap.add_argument("--runs", default="3", help="a campaign's runs, unless the mutation is of them")
    ap.add_argument("--command", default="run", choices=["run", "flight-config", "campaign"], help="the lyra command each mutation goes through")
    args = ap.parse_args()
    bad = runs = 0
    work = tempfile.mkdtemp()
    try:
        for scenario in args.scenarios:
            # Beside the original, so that its relative paths (tables, routes) still resolve.
            # Named for this process, so that fuzzers run side by side do not share it.
            trial = os.path.join(os.path.dirname(os.path.abspath(scenario)), f".fuzz-trial-{os.getpid()}.toml")
            lines = open(scenario).read().split("\n")
            try:
                for label, mutated in mutations(lines):
                    text = "\n".join(mutated)
                    mutated_key = label.split(": ", 1)[-1]
                    if not mutated_key.startswith("duration"):
                        text = re.sub(r"^duration\s*=.*$", f"duration = {args.duration}", text, count=1, flags=re.M)
                    if not mutated_key.startswith("runs"):
                        text = re.sub(r"^runs\s*=.*$", f"runs = {args.runs}", text, count=1, flags=re.M)
                    with open(trial, "w") as f:
                        f.write(text)
                    out = os.path.join(work, "out")
                    shutil.rmtree(out, ignore_errors=True)
                    runs += 1
                    try:
                        done = subprocess.run([args.lyra, args.command, trial, "--out", out], capture_output=True, text=True, timeout=args.timeout)
                        code, err = done.returncode, done.stderr
                    except subprocess.TimeoutExpired:
                        code, err = "timeout", ""
                    if code not in OK_CODES or "panicked" in err:
                        bad += 1
                        print(f"{scenario}: {label}: exit {code}: {err[-300:]}", flush=True)
            finally:
                if os.path.exists(trial):
                    os.remove(trial)
    finally:
        shutil.rmtree(work, ignore_errors=True)
    print(f"{runs} runs, {bad} crashed or hung")
    sys.exit(1 if bad else 0)


if __name__ == "__main__":
    main()
