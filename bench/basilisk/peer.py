"""lyra against Basilisk 2.12.1 on scenarios/peer_basilisk.toml.

The same spacecraft in both tools: J = diag(2, 3, 4) kg·m² with the wheels locked, three
balanced wheels along the body axes (Js = 0.0796 kg·m², 0.2 N·m, 50 N·m·s) at rest, from 90°
about (1,1,1)/√3 at rest, regulated to the inertial frame by MRP feedback (Basilisk
mrpFeedback, controlLawType 1, K = 0.05, P = 0.5, no integral term) through rwMotorTorque, RK4
at dt = 0.1 s with the control held over each step.

Modelling matched (documented differences):
- What the law commands differs. lyra's realisation (1.8) commands ḣ, the rate of the wheels'
  momentum relative to the body (its plant then applies the motor torques τ = ḣ + Js aᵀω̇);
  Basilisk's rwMotorTorque hands mrpFeedback's torque to the motors as τ. For the same
  physical spacecraft the two closed loops therefore differ by Js in the effective inertia
  ((J − Js)ω̇ against Jω̇ about each wheel axis: 4 % here, 0.012 rad apart after 15 s). They
  are the same equations when Basilisk's inertia with the wheels free is lyra's J. A balanced
  wheel adds no inertia to Basilisk's hub (its spin inertia is part of the hub's: measured, the
  first step's ω̇ is τ/(IHubPntBc_B − Js)), so the hub gets J + Js per axis; and mrpFeedback's
  vehicle inertia is J, whose gyroscopic term ω × ([I]ω + [Gs]h_s), h_s = Js(ω_s + Ω), is then
  ω × (total momentum): lyra's M_ctrl + ω × H.
- Basilisk integrates MRPs (with shadow switching) and wheel speeds; lyra integrates the
  quaternion and the wheels' momentum: the same equations in other coordinates, so the two RK4
  truncation errors differ, at O(dt⁴).

Measured in pairs in one run, the order swapping from pair to pair (lyra then Basilisk, then
Basilisk then lyra, ...): lyra's µs/step is its summary's `us_per_step` (the loop alone);
Basilisk's is the wall time of ExecuteSimulation over the steps. The ratio quoted is the median
of the pairs' ratios, so that what else the machine does weighs alike on both runs of a pair
(the medians of each tool's times are printed too). Trajectory agreement: the attitude difference (principal angle of the relative
attitude) at every second of the 3600 s run.
"""

import argparse
import csv
import json
import math
import os
import statistics
import subprocess
import tempfile
import time

import numpy as np

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))
DT = 0.1
J = np.diag([2.0, 3.0, 4.0])
JS = 0.0796


# The friction comparison (`--friction`): Basilisk's fCoulomb, cViscous, omegaLimitCycle on
# every wheel, lyra's `friction = { coulomb, viscous, limit_cycle_rate }`, the wheels biased to
# lyra's h = BIAS_H N·m·s so that no wheel crosses zero in the slew.
FRICTION = {"fCoulomb": 5e-4, "cViscous": 2e-6, "omegaLimitCycle": 0.05}
COULOMB_ONLY = {**FRICTION, "cViscous": 0.0}
BIAS_H = 8.0


def basilisk_sim(duration, record_every_s=None, friction=None, dynamics_dt=DT):
    from Basilisk.architecture import messaging
    from Basilisk.fswAlgorithms import attTrackingError, inertial3D, mrpFeedback, rwMotorTorque
    from Basilisk.simulation import reactionWheelStateEffector, simpleNav, spacecraft
    from Basilisk.utilities import SimulationBaseClass, macros, simIncludeRW

    sim = SimulationBaseClass.SimBaseClass()
    proc = sim.CreateNewProcess("proc")
    step = macros.sec2nano(DT)
    proc.addTask(sim.CreateNewTask("task", step))
    # The dynamics on a task of their own when they integrate finer than the control period
    # (Basilisk integrates its state at its task's rate; the control is held between).
    dyn_task = "task"
    if dynamics_dt != DT:
        dyn_task = "dynamics"
        proc.addTask(sim.CreateNewTask(dyn_task, macros.sec2nano(dynamics_dt)), 100)

    sc = spacecraft.Spacecraft()
    sc.ModelTag = "sc"
    # lyra's loop commands ḣ; Basilisk's commands the motor torque τ = ḣ + Js gsᵀω̇. The loops
    # are the same equations when Basilisk's inertia with the wheels free is lyra's J. Measured:
    # a balanced wheel adds no inertia to Basilisk's hub (its spin inertia counts as part of
    # it), so the free inertia is IHubPntBc_B − Js per wheel axis, and the hub gets J + Js.
    hub = J + np.eye(3) * JS
    sc.hub.mHub = 100.0
    sc.hub.r_BcB_B = [[0.0], [0.0], [0.0]]
    sc.hub.IHubPntBc_B = hub.tolist()
    sigma0 = math.tan(math.radians(90.0) / 4.0) / math.sqrt(3.0)
    sc.hub.sigma_BNInit = [[sigma0], [sigma0], [sigma0]]
    sc.hub.omega_BN_BInit = [[0.0], [0.0], [0.0]]
    sim.AddModelToTask(dyn_task, sc, 1)

    factory = simIncludeRW.rwFactory()
    for axis in ([1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]):
        if friction:
            # lyra's h = Js (Ω + gᵀω) in the mapped pair (see friction_agreement); at rest,
            # Ω = h/Js rad/s, which the factory takes in RPM.
            omega_rpm = BIAS_H / JS / macros.RPM
            rw_obj = factory.create("custom", axis, Omega=omega_rpm, Js=JS, u_max=0.2,
                                    maxMomentum=50.0, RWModel=messaging.BalancedWheels,
                                    useRWfriction=True, fCoulomb=friction["fCoulomb"],
                                    cViscous=friction["cViscous"])
            rw_obj.omegaLimitCycle = friction["omegaLimitCycle"]
        else:
            factory.create("custom", axis, Omega=0.0, Js=JS, u_max=0.2, maxMomentum=50.0,
                           RWModel=messaging.BalancedWheels)
    rw = reactionWheelStateEffector.ReactionWheelStateEffector()
    rw.ModelTag = "rw"
    factory.addToSpacecraft("rw", rw, sc)
    sim.AddModelToTask(dyn_task, rw, 2)

    nav = simpleNav.SimpleNav()
    nav.ModelTag = "nav"
    nav.scStateInMsg.subscribeTo(sc.scStateOutMsg)
    sim.AddModelToTask("task", nav)

    ref = inertial3D.inertial3D()
    ref.ModelTag = "ref"
    ref.sigma_R0N = [0.0, 0.0, 0.0]
    sim.AddModelToTask("task", ref)

    err = attTrackingError.attTrackingError()
    err.ModelTag = "err"
    err.attNavInMsg.subscribeTo(nav.attOutMsg)
    err.attRefInMsg.subscribeTo(ref.attRefOutMsg)
    sim.AddModelToTask("task", err)

    # mrpFeedback's gyroscopic term is ω × ([I]ω + [Gs]h_s), h_s = Js(ω_s + Ω) the wheels'
    # absolute spin momenta: with [I] = J it is ω × (total momentum) of the spacecraft above.
    veh = messaging.VehicleConfigMsgPayload()
    veh.ISCPntB_B = J.flatten().tolist()
    veh_msg = messaging.VehicleConfigMsg().write(veh)
    rw_params = factory.getConfigMessage()

    ctrl = mrpFeedback.mrpFeedback()
    ctrl.ModelTag = "mrpFeedback"
    ctrl.K = 0.05
    ctrl.P = 0.5
    ctrl.Ki = -1.0
    ctrl.integralLimit = 0.0
    ctrl.controlLawType = 1
    ctrl.guidInMsg.subscribeTo(err.attGuidOutMsg)
    ctrl.vehConfigInMsg.subscribeTo(veh_msg)
    ctrl.rwParamsInMsg.subscribeTo(rw_params)
    ctrl.rwSpeedsInMsg.subscribeTo(rw.rwSpeedOutMsg)
    sim.AddModelToTask("task", ctrl)

    motor = rwMotorTorque.rwMotorTorque()
    motor.ModelTag = "rwMotorTorque"
    motor.controlAxes_B = [1, 0, 0, 0, 1, 0, 0, 0, 1]
    motor.vehControlInMsg.subscribeTo(ctrl.cmdTorqueOutMsg)
    motor.rwParamsInMsg.subscribeTo(rw_params)
    rw.rwMotorCmdInMsg.subscribeTo(motor.rwMotorTorqueOutMsg)
    sim.AddModelToTask("task", motor)

    recorder = None
    if record_every_s:
        recorder = sc.scStateOutMsg.recorder(macros.sec2nano(record_every_s))
        sim.AddModelToTask("task", recorder)
        speeds = rw.rwSpeedOutMsg.recorder(macros.sec2nano(record_every_s))
        sim.AddModelToTask("task", speeds)
        recorder.speeds = speeds
    sim.InitializeSimulation()
    sim.ConfigureStopTime(macros.sec2nano(duration))
    # Keep the message objects alive for the run.
    sim._lyra_keep = (veh_msg, rw_params, factory)
    sim._lyra_modules = {"ctrl": ctrl, "err": err, "motor": motor, "rw": rw, "nav": nav}
    return sim, recorder


def time_basilisk(duration):
    sim, _ = basilisk_sim(duration)
    started = time.perf_counter()
    sim.ExecuteSimulation()
    return (time.perf_counter() - started) / (duration / DT) * 1e6


def lyra_run(lyra, duration, every=10, friction=None):
    text = open(os.path.join(ROOT, "scenarios", "peer_basilisk.toml")).read()
    text = text.replace("duration = 3600.0", f"duration = {duration}")
    text = text.replace("every = 10", f"every = {every}")
    if friction:
        f = friction
        text = text.replace(
            "max_momentum = 50.0",
            f"max_momentum = 50.0\nmomentum0 = {BIAS_H}\nfriction = {{ coulomb = {f['fCoulomb']}, "
            f"viscous = {f['cViscous']}, limit_cycle_rate = {f['omegaLimitCycle']} }}")
    work = tempfile.mkdtemp()
    path = os.path.join(work, "peer.toml")
    with open(path, "w") as f:
        f.write(text)
    out = os.path.join(work, "out")  # a fresh folder: `lyra run` refuses one that holds files
    subprocess.run([lyra, "run", path, "--out", out], check=True, capture_output=True)
    with open(os.path.join(out, "summary.json")) as f:
        summary = json.load(f)
    with open(os.path.join(out, "timeseries.csv")) as f:
        rows = list(csv.DictReader(f))
    return summary["stats"]["us_per_step"] if "stats" in summary else summary["us_per_step"], rows


def mrp_to_quaternion(s):
    s = np.asarray(s, dtype=float)
    n2 = s @ s
    return np.concatenate(([(1 - n2) / (1 + n2)], 2 * s / (1 + n2)))


def angle_between(qa, qb):
    d = abs(float(np.dot(qa, qb)))
    return 2.0 * math.acos(min(1.0, d))


def agreement(lyra):
    _, rows = lyra_run(lyra, 3600.0, every=10)
    sim, rec = basilisk_sim(3600.0, record_every_s=1.0)
    sim.ExecuteSimulation()
    sigma = np.array(rec.sigma_BN)
    times = np.array(rec.times()) * 1e-9
    lyra_q = {round(float(r["t"]), 6): np.array([float(r[c]) for c in ("q_w", "q_x", "q_y", "q_z")]) for r in rows}
    worst, worst_t, n = 0.0, 0.0, 0
    for t, s in zip(times, sigma):
        q = lyra_q.get(round(float(t), 6))
        if q is None:
            continue
        a = angle_between(q, mrp_to_quaternion(s))
        n += 1
        if a > worst:
            worst, worst_t = a, float(t)
    final_angle = 2.0 * math.acos(min(1.0, abs(float(mrp_to_quaternion(sigma[-1])[0]))))
    return {"samples": n, "max_attitude_difference_rad": worst, "at_t_s": worst_t,
            "basilisk_final_error_rad": final_angle}


def friction_agreement(lyra, friction):
    """The peer slew with bearing friction `friction` on wheels biased to 8 N·m·s.

    The mapped pair (module doc) has lyra's h_i = Js (Ω_i + g_iᵀω), Basilisk's wheel's absolute
    axial momentum, and ḣ_cmd = u: lyra's (1.7) is then Basilisk's hub equation, and each
    wheel's ḣ_i = u_i + f_i is Basilisk's Js(Ω̇_i + g_iᵀω̇) = u_i + f_i. The one term that differs
    is what each bearing sees: Basilisk's f(Ω_i), lyra's f(h_i/Js) = f(Ω_i + g_iᵀω). Coulomb
    friction on wheels that never cross zero is the same; viscous friction differs by
    c_v g_iᵀω (plant/tests/friction.rs derives and tests this on the equations of both).
    Basilisk's own integration error is its run at 0.1 s against its run with the dynamics at
    0.01 s (the control still at 0.1 s).
    """
    _, rows = lyra_run(lyra, 3600.0, every=10, friction=friction)
    runs = {}
    for dyn in (DT, 0.01):
        sim, rec = basilisk_sim(3600.0, record_every_s=1.0, friction=friction, dynamics_dt=dyn)
        sim.ExecuteSimulation()
        runs[dyn] = (np.array(rec.times()) * 1e-9, np.array(rec.sigma_BN),
                     np.array(rec.omega_BN_B), np.array(rec.speeds.wheelSpeeds)[:, :3])
    by_t = {round(float(r["t"]), 6): r for r in rows}
    worst = {"attitude_rad": 0.0, "wheel_momentum_nms": 0.0, "basilisk_own_attitude_rad": 0.0,
             "basilisk_own_wheel_momentum_nms": 0.0}
    t, sigma, omega, speeds = runs[DT]
    _, sigma_f, omega_f, speeds_f = runs[0.01]
    n = 0
    for k, tk in enumerate(t):
        r = by_t.get(round(float(tk), 6))
        if r is None:
            continue
        n += 1
        q = np.array([float(r[c]) for c in ("q_w", "q_x", "q_y", "q_z")])
        worst["attitude_rad"] = max(worst["attitude_rad"], angle_between(q, mrp_to_quaternion(sigma[k])))
        worst["basilisk_own_attitude_rad"] = max(
            worst["basilisk_own_attitude_rad"],
            angle_between(mrp_to_quaternion(sigma_f[k]), mrp_to_quaternion(sigma[k])))
        for i in range(3):
            mapped = JS * (speeds[k, i] + omega[k, i])
            mapped_f = JS * (speeds_f[k, i] + omega_f[k, i])
            worst["wheel_momentum_nms"] = max(worst["wheel_momentum_nms"],
                                              abs(float(r[f"h_wheel_{i + 1}"]) - mapped))
            worst["basilisk_own_wheel_momentum_nms"] = max(
                worst["basilisk_own_wheel_momentum_nms"], abs(mapped - mapped_f))
    worst["samples"] = n
    return worst


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--lyra", default=os.path.join(ROOT, "target", "release", "lyra"))
    p.add_argument("--repeats", type=int, default=9)
    p.add_argument("--out", default=os.path.join(ROOT, "target", "peer_basilisk.json"))
    p.add_argument("--friction", action="store_true",
                   help="only the bearing-friction comparison (no timing): printed, not written")
    args = p.parse_args()
    if args.friction:
        for name, friction in (("Coulomb", COULOMB_ONLY), ("Coulomb and viscous", FRICTION)):
            a = friction_agreement(args.lyra, friction)
            print(f"{name} friction, over 3600 s ({a['samples']} samples): attitude "
                  f"{a['attitude_rad']:.3e} rad, wheel momentum {a['wheel_momentum_nms']:.3e} N·m·s "
                  f"apart; Basilisk at 0.1 s against itself at 0.01 s: "
                  f"{a['basilisk_own_attitude_rad']:.3e} rad, "
                  f"{a['basilisk_own_wheel_momentum_nms']:.3e} N·m·s")
        return
    result = {"agreement_3600s": agreement(args.lyra)}
    for duration in (3600.0, 36000.0):
        lyra_us, bsk_us = [], []
        for k in range(args.repeats):
            if k % 2 == 0:
                lyra_us.append(lyra_run(args.lyra, duration)[0])
                bsk_us.append(time_basilisk(duration))
            else:
                bsk_us.append(time_basilisk(duration))
                lyra_us.append(lyra_run(args.lyra, duration)[0])
        m_l, m_b = statistics.median(lyra_us), statistics.median(bsk_us)
        ratios = sorted(b / l for l, b in zip(lyra_us, bsk_us))
        result[f"{int(duration)}s"] = {
            "lyra_us_per_step": lyra_us, "basilisk_us_per_step": bsk_us,
            "lyra_median": m_l, "basilisk_median": m_b,
            "pair_ratios": ratios, "basilisk_over_lyra": statistics.median(ratios),
        }
    with open(args.out, "w") as f:
        json.dump(result, f, indent=2)
    a = result["agreement_3600s"]
    print(f"trajectory agreement over 3600 s: max attitude difference {a['max_attitude_difference_rad']:.3e} rad at t = {a['at_t_s']:.0f} s ({a['samples']} samples)")
    for d in ("3600s", "36000s"):
        r = result[d]
        print(f"{d}: lyra {r['lyra_median']:.3f} µs/step, Basilisk {r['basilisk_median']:.3f} µs/step (medians of {args.repeats}); Basilisk/lyra = {r['basilisk_over_lyra']:.1f} (the median of {args.repeats} pairs' ratios, {r['pair_ratios'][0]:.1f} to {r['pair_ratios'][-1]:.1f})")
    print(f"written {args.out}")


if __name__ == "__main__":
    main()
