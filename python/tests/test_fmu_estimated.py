"""The FMU loop on estimated knowledge, from fmpy: the plant FMU's gyro and star trackers and
the controller FMU's MEKF against `lyra run` on the same scenario, FMU states that roll the
sensors and the filter back, a controller state that does not grow with the run, and the
sensors' refusals."""
import numpy as np
import pytest
from fmpy import extract, read_model_description
from fmpy.fmi1 import FMICallException

from conftest import ROOT
from fmu_support import CSV_EST, CSV_STATE, EST, SENSORS, STATE, lyra_run, slave


def estimated_pair(controller_fmu, plant_fmu, q_est0, plant_parameters=()):
    """The two FMUs with the plant's sensors on and the controller on its MEKF, started from
    the estimate `q_est0`, the plant's parameters as given in (name, value) pairs (Integer for
    `trackers`), every other parameter at its start value, initialised."""
    ctrl, cv = slave(controller_fmu, "controller")
    plant, pv = slave(plant_fmu, "plant")
    for f in (ctrl, plant):
        f.instantiate()
        f.setupExperiment(startTime=0.0)
    plant.setInteger([pv["sensors"]], [1])
    for name, value in plant_parameters:
        if name == "trackers":
            plant.setInteger([pv[name]], [value])
        else:
            plant.setReal([pv[name]], [value])
    ctrl.setInteger([cv["knowledge"]], [1])
    ctrl.setReal([cv[f"q_est0[{i}]"] for i in (1, 2, 3, 4)], q_est0)
    for f in (plant, ctrl):
        f.enterInitializationMode()
        f.exitInitializationMode()
    return (ctrl, cv), (plant, pv)


def estimated_step(ctrl, cv, plant, pv, t, h=0.1):
    """One period of the estimated loop: the plant's state and samples to the controller, the
    controller stepped, its hdot to the plant, the plant stepped. Returns the estimate the law
    sampled on."""
    ctrl.setReal([cv[n] for n in STATE + SENSORS], plant.getReal([pv[n] for n in STATE + SENSORS]))
    ctrl.doStep(t, h)
    q_est = ctrl.getReal([cv[n] for n in EST])
    plant.setReal([pv[f"hdot[{i}]"] for i in (1, 2, 3)], ctrl.getReal([cv[f"hdot[{i}]"] for i in (1, 2, 3)]))
    plant.doStep(t, h)
    return q_est


def estimated_loop_along(rows, ctrl, cv, plant, pv, watch=()):
    """The estimated pair flown along `rows` (lyra run's, one every 0.1 s): the largest gap of
    the plant's state from the run's, of the controller's estimate from the run's, and of that
    estimate from the run's truth, and the plant outputs named in `watch` after each step."""
    worst = worst_estimate = knowledge_error = 0.0
    watched = []
    for k, row in enumerate(rows):
        y = plant.getReal([pv[n] for n in STATE])
        worst = max(worst, max(abs(a - float(row[c])) for a, c in zip(y, CSV_STATE)))
        if k == len(rows) - 1:
            break
        q_est = estimated_step(ctrl, cv, plant, pv, k * 0.1)
        worst_estimate = max(worst_estimate, max(abs(a - float(row[c])) for a, c in zip(q_est, CSV_EST)))
        knowledge_error = max(knowledge_error, max(abs(a - float(row[c])) for a, c in zip(q_est, CSV_STATE)))
        watched.append(plant.getReal([pv[n] for n in watch]))
    return worst, worst_estimate, knowledge_error, watched


def test_coupled_fmus_on_estimated_knowledge_reproduce_lyra_run_to_1e9(controller_fmu, plant_fmu):
    """The plant FMU's gyro and star tracker are the simulation's (the same seed gives the same
    samples), and the controller FMU's MEKF is the one `lyra run` flies: coupled at 0.1 s, they
    are scenarios/fmu_loop_estimated.toml, truth and estimate alike. The run's initial estimate
    (row 0's q_est, which its seed drew) starts the controller's."""
    rows = lyra_run("fmu_loop_estimated.toml")
    (ctrl, cv), (plant, pv) = estimated_pair(controller_fmu, plant_fmu, [float(rows[0][c]) for c in CSV_EST])
    worst, worst_estimate, knowledge_error, _ = estimated_loop_along(rows, ctrl, cv, plant, pv)
    print(f"estimated FMU loop against lyra run: state {worst:.2e}, estimate {worst_estimate:.2e}")
    assert len(rows) == 6001
    assert worst <= 1e-9, worst
    assert worst_estimate <= 1e-9, worst_estimate
    # An estimate, not the truth: it starts 0.5 deg (1σ) off and the tracker has 5 arcsec noise.
    assert knowledge_error > 1e-5, knowledge_error
    # The tracker's samples reached the filter: its 1σ fell from the prior's 0.5 deg (8.7e-3
    # rad) to within a few times the tracker's 5 arcsec (2.4e-5 rad).
    sigma = ctrl.getReal([cv[f"est_sigma[{i}]"] for i in (1, 2)])
    assert max(sigma) < 1e-4, sigma
    # Every sample taken, none refused: at 5 Hz, 0.05 s late, the samples arrive at 0.2 s,
    # 0.4 s, …; the controller's last step, at 599.9 s, has those up to 599.8 s: 2999.
    assert ctrl.getReal([cv["est_taken"], cv["est_refused"]]) == [2999.0, 0.0]
    for f in (ctrl, plant):
        f.terminate()
        f.freeInstance()


# Two more trackers for fmu_loop_estimated.toml, at their own rates and latencies (so their
# epochs fall between tracker 1's), the third blinded by a 20° cone about inertial x (the
# plant FMU's default cone direction and boresights: z, y, x). One list, written both as the
# scenario's [[star_tracker]] tables and as the plant FMU's parameters.
TRACKERS_2_3 = [
    {"prefix": "st2", "boresight": [0.0, 1.0, 0.0], "cross": 10.0, "about": 60.0, "rate": 4.0, "latency": 0.08, "cone_deg": None},
    {"prefix": "st3", "boresight": [1.0, 0.0, 0.0], "cross": 8.0, "about": 50.0, "rate": 2.0, "latency": 0.12, "cone_deg": 20.0},
]
MORE_TRACKERS = "".join(
    f"""
[[star_tracker]]
boresight = {t["boresight"]}
noise_cross_arcsec = {t["cross"]}
noise_about_arcsec = {t["about"]}
rate_hz = {t["rate"]}
latency_s = {t["latency"]}
""" + (f'exclusions = [{{ direction = [1.0, 0.0, 0.0], half_angle_deg = {t["cone_deg"]} }}]\n' if t["cone_deg"] else "")
    for t in TRACKERS_2_3)
ARCSEC = np.pi / 180 / 3600
MORE_TRACKER_PARAMETERS = [("trackers", 3)] + [
    (f'{t["prefix"]}_{name}', value) for t in TRACKERS_2_3 for name, value in [
        ("noise_cross", t["cross"] * ARCSEC), ("noise_about", t["about"] * ARCSEC),
        ("rate", t["rate"]), ("latency", t["latency"])]
    + ([("exclusion_half_angle", np.radians(t["cone_deg"]))] if t["cone_deg"] else [])]


def test_three_trackers_through_the_fmus_reproduce_lyra_run_to_1e9(controller_fmu, plant_fmu, tmp_path):
    """fmu_loop_estimated.toml with three star trackers (MORE_TRACKERS) flown by `lyra run`, and
    by the two FMUs with the plant's `trackers = 3` and the same parameters: state and estimate
    agree to 1e-9, so each tracker's samples reach the controller's filter as the run's reach
    its own."""
    scenario = tmp_path / "three_trackers.toml"
    scenario.write_text((ROOT / "scenarios" / "fmu_loop_estimated.toml").read_text() + MORE_TRACKERS)
    rows = lyra_run(scenario)
    (ctrl, cv), (plant, pv) = estimated_pair(
        controller_fmu, plant_fmu, [float(rows[0][c]) for c in CSV_EST], MORE_TRACKER_PARAMETERS)
    worst, worst_estimate, _, watched = estimated_loop_along(rows, ctrl, cv, plant, pv, ["st3_valid"])
    valid3 = [w[0] for w in watched]
    print(f"three-tracker FMU loop against lyra run: state {worst:.2e}, estimate {worst_estimate:.2e}")
    assert worst <= 1e-9, worst
    assert worst_estimate <= 1e-9, worst_estimate
    # Tracker 3's boresight, body x, starts 70.5° from inertial x (the initial attitude, 90°
    # about (1,1,1)/√3, turns it to (1/3, 0.911, −0.244)) and ends on it as the loop converges
    # to the identity: seen at first, blinded at the end.
    assert valid3[0] == 0.0 and 1.0 in valid3[:20] and valid3[-1] == 0.0
    # Samples arrive at k/rate; the controller's last step, at 599.9 s, has those up to
    # 599.9 s: 2999 of tracker 1 (5 Hz), 2399 of tracker 2 (4 Hz), and of tracker 3 (2 Hz, at
    # most 1199) those it took before the cone blinded it.
    taken, refused = ctrl.getReal([cv["est_taken"], cv["est_refused"]])
    assert refused == 0.0
    assert 2999 + 2399 < taken < 2999 + 2399 + 1199, taken
    for f in (ctrl, plant):
        f.terminate()
        f.freeInstance()


# Trackers 2 and 3 excluding the Sun and the Moon, and the Moon and the Earth, seen from a
# 7000 km orbit on the date of the June solstice of 2024 (20:51 UTC), the day before a full
# Moon: the Sun 23.4° from inertial y, the Moon within 30° of −y. One list, as the
# scenario's keys and as the plant FMU's parameters.
EPOCH_JD = 2460482.369
BODY_TRACKERS = f"""
[[star_tracker]]
boresight = [0.0, 1.0, 0.0]
noise_cross_arcsec = 10.0
noise_about_arcsec = 60.0
rate_hz = 4.0
latency_s = 0.08
exclusions = [{{ body = "sun", half_angle_deg = 30.0 }}, {{ body = "moon", half_angle_deg = 10.0 }}]

[[star_tracker]]
boresight = [0.0, -1.0, 0.0]
noise_cross_arcsec = 8.0
noise_about_arcsec = 50.0
rate_hz = 2.0
latency_s = 0.12
exclusions = [{{ body = "moon", half_angle_deg = 35.0 }}, {{ body = "earth", half_angle_deg = 20.0 }}]

[sun]
kind = "ephemeris"
epoch_jd = {EPOCH_JD}

[orbit]
radius = 7.0e6
"""
BODY_TRACKER_PARAMETERS = [
    ("trackers", 3), ("epoch_jd", EPOCH_JD), ("orbit_radius", 7.0e6),
    ("st2_noise_cross", 10.0 * ARCSEC), ("st2_noise_about", 60.0 * ARCSEC), ("st2_rate", 4.0),
    ("st2_latency", 0.08), ("st2_sun_exclusion", np.radians(30.0)), ("st2_moon_exclusion", np.radians(10.0)),
    ("st3_boresight[1]", 0.0), ("st3_boresight[2]", -1.0), ("st3_boresight[3]", 0.0),
    ("st3_noise_cross", 8.0 * ARCSEC), ("st3_noise_about", 50.0 * ARCSEC), ("st3_rate", 2.0),
    ("st3_latency", 0.12), ("st3_moon_exclusion", np.radians(35.0)), ("st3_earth_exclusion", np.radians(20.0)),
]


def test_sun_earth_and_moon_exclusions_through_the_fmus_reproduce_lyra_run_to_1e9(controller_fmu, plant_fmu, tmp_path):
    """The plant FMU's `sun_exclusion`, `earth_exclusion` and `moon_exclusion` (from its
    `epoch_jd` and `orbit_radius`) blind its trackers where `lyra run` blinds the scenario's on
    the same date and orbit: the two loops agree to 1e-9 in state and estimate, the valid flags
    sample for sample, and each of trackers 2 and 3 is seen at first (the initial attitude turns
    it away) and blinded once the loop has brought its boresight to inertial ±y."""
    scenario = tmp_path / "body_trackers.toml"
    scenario.write_text((ROOT / "scenarios" / "fmu_loop_estimated.toml").read_text() + BODY_TRACKERS)
    rows = lyra_run(scenario)
    (ctrl, cv), (plant, pv) = estimated_pair(
        controller_fmu, plant_fmu, [float(rows[0][c]) for c in CSV_EST], BODY_TRACKER_PARAMETERS)
    worst, worst_estimate, _, watched = estimated_loop_along(
        rows, ctrl, cv, plant, pv, ["st2_valid", "st3_valid"])
    print(f"Sun, Earth and Moon exclusions through the FMUs against lyra run: state {worst:.2e}, estimate {worst_estimate:.2e}")
    assert worst <= 1e-9, worst
    assert worst_estimate <= 1e-9, worst_estimate
    for i, name in enumerate(["st2_valid", "st3_valid"]):
        flags = [w[i] for w in watched]
        run_flags = [float(r[name]) for r in rows[1:]]
        assert flags == run_flags, name
        assert 1.0 in flags[:20] and flags[-1] == 0.0, name
    for f in (ctrl, plant):
        f.terminate()
        f.freeInstance()


@pytest.mark.parametrize("trackers", [(), MORE_TRACKER_PARAMETERS], ids=["one_tracker", "three_trackers"])
def test_estimated_fmu_states_roll_back_the_sensors_and_the_filter(controller_fmu, plant_fmu, trackers):
    """An FMU state holds the plant's sensors (their noise streams, clock and samples in
    flight) and the controller's filter: after a rollback, in memory or through serialized
    bytes, both FMUs repeat the periods after it bit for bit. Saved at every period from 2.0 s
    to 3.0 s, two cycles of tracker 1 and one of tracker 3: some with a tracker sample in
    flight (with three trackers, tracker 2's of epoch 2.67 s arrives at 2.75 s), some with the
    gyro's last attitude or a sample's not exactly of unit norm, which a restore must keep as
    it is."""
    (ctrl, cv), (plant, pv) = estimated_pair(controller_fmu, plant_fmu, [1.0, 0.0, 0.0, 0.0], trackers)
    for k in range(20):
        estimated_step(ctrl, cv, plant, pv, k * 0.1)
    for save in range(20, 31):
        saved = [(f, f.getFMUstate()) for f in (ctrl, plant)]
        blobs = [f.serializeFMUstate(s) for f, s in saved]

        def fly():
            out = []
            for k in range(save, save + 10):
                out.append(estimated_step(ctrl, cv, plant, pv, k * 0.1) + plant.getReal([pv[n] for n in STATE + SENSORS]))
            return out

        first = fly()
        for f, s in saved:
            f.setFMUstate(s)
        assert fly() == first, f"rolled back to period {save}"

        def set_from_bytes():
            for (f, _), blob in zip(saved, blobs):
                restored = f.deSerializeFMUstate(blob)
                f.setFMUstate(restored)
                f.freeFMUstate(restored)

        set_from_bytes()
        assert fly() == first, f"deserialized at period {save}"
        # On to the next save point, from the state saved at this one.
        set_from_bytes()
        for f, s in saved:
            f.freeFMUstate(s)
        estimated_step(ctrl, cv, plant, pv, save * 0.1)
    for f in (ctrl, plant):
        f.terminate()
        f.freeInstance()


def test_estimated_controller_state_does_not_grow_with_the_run(controller_fmu, plant_fmu):
    """The controller's FMU state on estimated knowledge is the estimator's own numbers: its
    estimate, at most 64 kept gyro intervals (each an estimate of 1 + 4 + 3 + 36 values, its
    length and 3 readings: 47 values) and the samples in flight. Once the ring of intervals is
    full (6.4 s at the gyro's 10 Hz), a state serialized ten times later in the run is the same
    size, and each is below the 64 intervals' 47 values at 9 bytes each (a CBOR double) plus
    the variables and the rest: under 64 · 47 · 9 + 16 KiB."""
    (ctrl, cv), (plant, pv) = estimated_pair(controller_fmu, plant_fmu, [1.0, 0.0, 0.0, 0.0])
    sizes = {}
    for k in range(1000):
        estimated_step(ctrl, cv, plant, pv, k * 0.1)
        if k + 1 in (100, 1000):
            state = ctrl.getFMUstate()
            sizes[k + 1] = len(ctrl.serializeFMUstate(state))
            ctrl.freeFMUstate(state)
    print(f"controller FMU state on estimated knowledge: {sizes} bytes")
    assert abs(sizes[1000] - sizes[100]) <= 0.01 * sizes[100], sizes
    assert sizes[1000] < 64 * 47 * 9 + 16384, sizes
    for f in (ctrl, plant):
        f.terminate()
        f.freeInstance()


def test_plant_sensors_refuse_what_would_lose_samples(plant_fmu):
    """A step longer than the gyro's period would hold two gyro samples where the outputs
    keep one: refused by name, the instance left in the error state. Model Exchange has no
    steps to sample within, so a Model Exchange plant with its sensors on is refused."""
    plant, pv = slave(plant_fmu, "long_step")
    plant.instantiate()
    plant.setupExperiment(startTime=0.0)
    plant.setInteger([pv["sensors"]], [1])
    plant.enterInitializationMode()
    plant.exitInitializationMode()
    plant.doStep(0.0, 0.1)
    with pytest.raises(FMICallException):
        plant.doStep(0.1, 0.2)
    plant.freeInstance()
    md = read_model_description(plant_fmu)
    from fmpy.fmi2 import FMU2Model
    me = FMU2Model(guid=md.guid, unzipDirectory=extract(plant_fmu), modelIdentifier=md.modelExchange.modelIdentifier, instanceName="me")
    me.instantiate()
    me.setupExperiment(startTime=0.0)
    me.setInteger([pv["sensors"]], [1])
    me.enterInitializationMode()
    with pytest.raises(FMICallException):
        me.exitInitializationMode()
    me.freeInstance()
