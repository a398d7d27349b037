"""lyra from Python: a scenario, a small campaign and a plot.

    pip install ./python/lyra-py matplotlib
    python examples/python/quickstart.py --out out/quickstart

Runs scenarios/quaternion_179.toml (the quaternion law from a 179° error), prints its summary,
runs the 200 runs of scenarios/campaigns/fmu_loop_mc.toml on all cores, and plots the attitude error
of the run and the campaign's final errors into OUT/attitude_error.png.
"""

import argparse
import os
import pathlib

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

import lyra  # noqa: E402

ROOT = pathlib.Path(__file__).resolve().parents[2]


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--out", default="out/quickstart", help="output directory")
    args = p.parse_args()
    os.makedirs(args.out, exist_ok=True)

    run = lyra.run(ROOT / "scenarios" / "quaternion_179.toml")
    s = run.summary
    print(f"{run.name}: final error {s['final_err_angle_rad']:.3e} rad, settled within 1° after {s['settle_1deg_s']:.1f} s")
    run.write(os.path.join(args.out, run.name))

    campaign = ROOT / "scenarios" / "campaigns" / "fmu_loop_mc.toml"
    rows = lyra.campaign(campaign)
    finals = [r["final_err_angle_rad"] for r in rows if r["status"] == "ok"]
    text, report = lyra.campaign_outputs(campaign, rows, threads=os.cpu_count() or 1, wall_s=float("nan"))
    with open(os.path.join(args.out, "campaign_runs.csv"), "w") as f:
        f.write(text)
    print(f"{report['campaign']}: {report['ok']} of {report['runs']} runs ok; p95 final error {report['metrics']['final_err_angle_rad']['p95']:.3e} rad")

    ts = run.timeseries
    fig, (a, b) = plt.subplots(1, 2, figsize=(11, 4), layout="constrained")
    a.semilogy(ts["t"], ts["err_angle"])
    a.set(xlabel="t, s", ylabel="attitude error, rad", title=f"{run.name}: attitude error")
    a.grid(True, which="both", alpha=0.3)
    b.hist(finals, bins=15)
    b.set(xlabel="final attitude error, rad", ylabel="runs", title=f"fmu_loop_mc: {len(finals)} runs")
    fig.savefig(os.path.join(args.out, "attitude_error.png"), dpi=110)
    print(f"plot: {os.path.join(args.out, 'attitude_error.png')}")


if __name__ == "__main__":
    main()
