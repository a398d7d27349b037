//! The flight library (lyra-flight) is the simulator's controller step behind a C ABI: flown
//! through `lyra_flight_init` and `lyra_flight_step` against the scenario's own plant, it gives
//! `lyra run`'s records to 1e-12; init names the field it refuses; a refused measurement
//! leaves the state as it was; instances are independent.
//!
//! Not bit for bit: the flight step forms the wheels' momentum H = Σ a_i h_i from the
//! tachometers, as a flight computer must, where the simulation hands the law the analytic
//! plant's own integrated H; the two differ in the last bit.

use lyra::flight_config::flight_config;
use lyra::scenario::Scenario;
use lyra::simulation::Simulation;
use lyra_flight::*;
use lyra_plant::WheelCommand;
use nalgebra::Vector3;
use std::path::Path;

fn scenario(name: &str) -> Scenario {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("scenarios/{name}.toml"));
    Scenario::load(&path).unwrap()
}

fn new_state() -> Box<LyraFlightState> {
    Box::new(LyraFlightState {
        opaque: [0; LYRA_FLIGHT_STATE_WORDS],
    })
}

fn init(config: &LyraFlightConfig, state: &mut LyraFlightState) -> LyraFlightStatus {
    // SAFETY: valid pointers to live values.
    unsafe { lyra_flight_init(config, state) }
}

fn step(
    state: &mut LyraFlightState,
    m: &LyraFlightMeasurements,
    t: f64,
    out: &mut LyraFlightCommands,
) -> LyraFlightStatus {
    // SAFETY: valid, non-overlapping pointers.
    unsafe { lyra_flight_step(state, m, t, out) }
}

/// The state (t, q, ω, H) at every sample of `name` flown with the flight step in place of the
/// simulation's, against the plant the simulation builds.
fn fly_with_flight_step(name: &str) -> Vec<[f64; 11]> {
    let s = scenario(name);
    assert!(
        s.disturbances.is_empty() && s.knowledge.is_none(),
        "{name}: the comparison flies no modelled torque and true knowledge"
    );
    let config = flight_config(&s).unwrap();
    let mut sim = Simulation::from_scenario(s).unwrap();
    let mut state = new_state();
    assert_eq!(init(&config, &mut state), LyraFlightStatus::OK);
    let samples = (sim.duration / sim.control_period).round() as u64;
    let mut rows = Vec::new();
    let mut commands = LyraFlightCommands::default();
    for k in 0..=samples {
        let t = (k as i64) as f64 * sim.control_period;
        let plant = sim.plant.as_plant_mut();
        let body = plant.body_state();
        let mut m = LyraFlightMeasurements {
            q: body.attitude.scalar_first(),
            w: body.w.into(),
            ..Default::default()
        };
        m.wheel_momentum[..3].copy_from_slice(plant.wheel_momenta());
        let mut row = [t, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0];
        row[1..5].copy_from_slice(&m.q);
        row[5..8].copy_from_slice(&m.w);
        row[8..11].copy_from_slice(body.h.as_slice());
        rows.push(row);
        assert_eq!(step(&mut state, &m, t, &mut commands), LyraFlightStatus::OK);
        if k == samples {
            break;
        }
        let cmd = WheelCommand {
            hdot: Vector3::from(commands.hdot),
            wheel_rates: &commands.wheel_torque[..3],
        };
        plant
            .advance(sim.control_period, &cmd, &sim.environment)
            .unwrap();
    }
    rows
}

/// Every recorded row of `lyra run`'s loop equals the flight loop's state at that sample, to
/// 1e-12 (the tolerance for the C example, examples/flight/run.sh).
fn assert_records_equal(name: &str) {
    let flown = fly_with_flight_step(name);
    let mut sim = Simulation::from_scenario(scenario(name)).unwrap();
    let period = sim.control_period;
    let run = sim.run_keeping(|_| {});
    let columns = [
        "t", "q_w", "q_x", "q_y", "q_z", "w_x", "w_y", "w_z", "h_x", "h_y", "h_z",
    ]
    .map(|c| run.recording.column(c).unwrap());
    let rows = columns[0].len();
    assert!(rows > 100, "{name}: {rows} rows");
    for i in 0..rows {
        let k = (columns[0][i] / period).round() as usize;
        for (c, column) in columns.iter().enumerate() {
            assert!(
                (column[i] - flown[k][c]).abs() <= 1e-12,
                "{name}: column {c} at t = {}: {} against {}",
                columns[0][i],
                column[i],
                flown[k][c]
            );
        }
    }
}

#[test]
fn flight_step_flies_the_peer_scenario_as_the_simulation_does() {
    assert_records_equal("peer_basilisk");
}

#[test]
fn flight_step_flies_keepout_slews_as_the_simulation_does() {
    // The escape torque acting from the saddle's meridian, and the stall at the saddle without
    // it. (Not keepout_fig2_8: its axis circles a stable spurious equilibrium with the escape
    // torque switching, where a last-bit difference doubles every 130 s or so.)
    assert_records_equal("keepout_fig2_6_phi0");
    assert_records_equal("keepout_fig2_4");
}

fn peer_config() -> LyraFlightConfig {
    flight_config(&scenario("peer_basilisk")).unwrap()
}

/// The peer controller on the library's MEKF (a 0.2″/√s gyro, a 0.06° start).
fn peer_mekf_config() -> LyraFlightConfig {
    LyraFlightConfig {
        estimator: LyraFlightEstimator {
            kind: LYRA_FLIGHT_KNOWLEDGE_MEKF,
            arw: 1e-6,
            rrw: 1e-9,
            q0: [1.0, 0.0, 0.0, 0.0],
            bias0: [0.0; 3],
            attitude_sigma: 1e-3,
            bias_sigma: 1e-6,
        },
        ..peer_config()
    }
}

/// A config spoiled one way: what, how, the field init must name, its element.
type Spoiled = (&'static str, fn(&mut LyraFlightConfig), &'static str, i32);

#[test]
fn init_names_the_field_it_refuses() {
    let cases: [Spoiled; 9] = [
        ("zero inertia", |c| c.inertia = [0.0; 9], "inertia", -1),
        ("NaN period", |c| c.period = f64::NAN, "period", -1),
        ("law 9", |c| c.law = 9, "law", -1),
        ("negative k", |c| c.k = -1.0, "k", -1),
        (
            "zero axis",
            |c| c.wheels[1].axis = [0.0; 3],
            "wheels.axis",
            1,
        ),
        (
            "zero wheel inertia",
            |c| c.wheels[2].axial_inertia = 0.0,
            "wheels.axial_inertia",
            2,
        ),
        ("nine wheels", |c| c.wheel_count = 9, "wheel_count", -1),
        (
            "bad reference",
            |c| c.reference.q = [0.0; 4],
            "reference.q",
            -1,
        ),
        (
            "unknown estimator",
            |c| c.estimator.kind = 7,
            "estimator.kind",
            -1,
        ),
    ];
    for (what, spoil, field, index) in cases {
        let mut c = peer_config();
        spoil(&mut c);
        let mut state = new_state();
        let status = init(&c, &mut state);
        assert_eq!(status.code, LYRA_FLIGHT_INVALID_CONFIG, "{what}");
        assert_eq!(status.field_name(), field, "{what}");
        assert_eq!(status.index, index, "{what}");
        // The refused state cannot be stepped.
        let mut out = LyraFlightCommands::default();
        let refused = step(
            &mut state,
            &LyraFlightMeasurements::default(),
            0.0,
            &mut out,
        );
        assert_eq!(refused.code, LYRA_FLIGHT_NOT_INITIALISED, "{what}");
    }
    let mut keepout = flight_config(&scenario("keepout_fig2_6_phi0")).unwrap();
    keepout.keepout.saddles[0].zone = 5;
    let status = init(&keepout, &mut new_state());
    assert_eq!((status.field_name(), status.index), ("keepout.saddles", 0));
    // SAFETY: null pointers are the case under test.
    let null = unsafe { lyra_flight_init(std::ptr::null(), std::ptr::null_mut()) };
    assert_eq!(null.code, LYRA_FLIGHT_NULL_ARGUMENT);
}

#[test]
fn a_refused_measurement_leaves_the_state_and_commands_no_torque() {
    let config = peer_config();
    let (mut a, mut b) = (new_state(), new_state());
    assert_eq!(init(&config, &mut a), LyraFlightStatus::OK);
    assert_eq!(init(&config, &mut b), LyraFlightStatus::OK);
    let good = LyraFlightMeasurements {
        q: [0.9, 0.3, 0.2, 0.1],
        w: [0.01, -0.02, 0.003],
        ..Default::default()
    };
    let mut bad = good;
    bad.wheel_momentum[1] = f64::NAN;
    let mut out = LyraFlightCommands::default();
    let status = step(&mut a, &bad, 0.0, &mut out);
    assert_eq!(
        (status.code, status.field_name(), status.index),
        (LYRA_FLIGHT_INVALID_MEASUREMENT, "wheel_momentum", 1)
    );
    assert_eq!(out, LyraFlightCommands::default());
    assert_eq!(a.opaque, b.opaque, "the refused step changed the state");
}

#[test]
fn instances_side_by_side_are_independent() {
    // Two slews stepped in alternation give what each gives alone.
    let (ca, cb) = (peer_config(), {
        let mut c = peer_config();
        c.k = 0.02;
        c
    });
    let m = |i: usize| LyraFlightMeasurements {
        q: [1.0, 0.01 * i as f64, -0.02, 0.005],
        w: [1e-3, 0.0, -2e-3 * i as f64],
        ..Default::default()
    };
    let alone = |c: &LyraFlightConfig| {
        let mut s = new_state();
        init(c, &mut s);
        (0..50)
            .map(|i| {
                let mut out = LyraFlightCommands::default();
                step(&mut s, &m(i), i as f64 * 0.1, &mut out);
                out
            })
            .collect::<Vec<_>>()
    };
    let (ea, eb) = (alone(&ca), alone(&cb));
    let (mut sa, mut sb) = (new_state(), new_state());
    init(&ca, &mut sa);
    init(&cb, &mut sb);
    for i in 0..50 {
        let (mut oa, mut ob) = Default::default();
        step(&mut sa, &m(i), i as f64 * 0.1, &mut oa);
        step(&mut sb, &m(i), i as f64 * 0.1, &mut ob);
        // Debug text: `keepout_margin` is NaN without a plan, and NaN ≠ NaN.
        assert_eq!(
            format!("{oa:?} {ob:?}"),
            format!("{:?} {:?}", ea[i], eb[i]),
            "sample {i}"
        );
    }
    assert_ne!(
        ea[10].hdot, eb[10].hdot,
        "the two gains should command differently"
    );
}

fn flight_config_cli(name: &str, out: &Path) -> (Option<i32>, String) {
    let file = Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("scenarios/{name}.toml"));
    let run = std::process::Command::new(env!("CARGO_BIN_EXE_lyra"))
        .args(["flight-config", file.to_str().unwrap(), "--out"])
        .arg(out)
        .output()
        .unwrap();
    (
        run.status.code(),
        String::from_utf8_lossy(&run.stdout).into_owned() + &String::from_utf8_lossy(&run.stderr),
    )
}

#[test]
fn flight_config_writes_what_the_flight_build_flies_and_names_what_it_does_not() {
    let dir = tempfile::tempdir().unwrap();
    // A route's reference moves with the ground track: the caller's guidance, not a config.
    let (code, text) = flight_config_cli("route_l1000", &dir.path().join("route"));
    assert_eq!(code, Some(2), "{text}");
    assert!(text.contains("reference:"), "{text}");
    // Estimated knowledge: the MEKF is configured; lyra's C plant has no sensors to fly it.
    let out = dir.path().join("estimated");
    let (code, text) = flight_config_cli("peer_estimated", &out);
    assert_eq!(code, Some(0), "{text}");
    let config = std::fs::read_to_string(out.join("flight_config.c")).unwrap();
    assert!(config.contains(&format!(
        "c->estimator.kind = {LYRA_FLIGHT_KNOWLEDGE_MEKF};"
    )));
    assert!(!out.join("plant_config.c").exists());
    assert!(text.contains("no plant_config.c"), "{text}");
}

#[test]
fn an_overflowing_gyro_reading_is_refused_and_the_filter_flies_on() {
    // The case the property test below found: a finite reading of 5.4e155 rad/s, which would
    // carry the filter's turn and covariance past finite numbers and the law's torque with it.
    let config = peer_mekf_config();
    let mut state = new_state();
    assert_eq!(init(&config, &mut state), LyraFlightStatus::OK);
    let mut m = LyraFlightMeasurements {
        gyro_count: 1,
        ..Default::default()
    };
    let mut out = LyraFlightCommands::default();
    m.gyro[0] = LyraFlightGyroSample {
        t: 0.1,
        rate: [5.363123171977039e155, 0.0, 0.0],
    };
    // The filter refuses the reading and keeps its last estimate and rate; the step says so.
    assert_eq!(step(&mut state, &m, 0.1, &mut out), LyraFlightStatus::OK);
    assert_ne!(out.flags & LYRA_FLIGHT_ESTIMATOR_REFUSED, 0);
    assert!(out.hdot.iter().chain(&out.w_est).all(|v| v.is_finite()));
    // A sane reading is taken again.
    m.gyro[0] = LyraFlightGyroSample {
        t: 0.2,
        rate: [1e-3, 0.0, 0.0],
    };
    assert_eq!(step(&mut state, &m, 0.2, &mut out), LyraFlightStatus::OK);
    assert_eq!(out.flags & LYRA_FLIGHT_ESTIMATOR_REFUSED, 0);
    assert!(out.hdot.iter().chain(&out.q_est).all(|v| v.is_finite()));
    // Given the state, a rate whose gyroscopic torque overflows is refused by name.
    let mut truth = new_state();
    assert_eq!(init(&peer_config(), &mut truth), LyraFlightStatus::OK);
    let wild = LyraFlightMeasurements {
        q: [1.0, 0.0, 0.0, 0.0],
        w: [1e155, 1e155, 0.0],
        ..Default::default()
    };
    let refused = step(&mut truth, &wild, 0.0, &mut out);
    assert_eq!(
        (refused.code, refused.field_name()),
        (LYRA_FLIGHT_INVALID_MEASUREMENT, "w")
    );
    assert_eq!(out, LyraFlightCommands::default());
}

/// A config or measurement with arbitrary bytes in every field is refused or flown, never a
/// panic (a panic in this std build would fail the test; the flight build has none to reach,
/// as `flight_c.rs` shows).
mod arbitrary_input {
    use super::*;
    use proptest::prelude::*;

    /// `value` with `words` 64-bit words overwritten at the given word offsets.
    fn scribbled<T: Copy>(mut value: T, words: &[(usize, u64)]) -> T {
        let size = std::mem::size_of::<T>() / 8;
        // SAFETY: T is a plain `#[repr(C)]` struct of f64 and u32 fields, for which any bit
        // pattern is a value (a NaN, an infinity, an out-of-range enumeration the init refuses).
        let slots =
            unsafe { std::slice::from_raw_parts_mut(&mut value as *mut T as *mut u64, size) };
        for &(at, bits) in words {
            slots[at % size] = bits;
        }
        value
    }

    fn interesting() -> impl Strategy<Value = u64> {
        prop_oneof![
            any::<u64>(),
            Just(f64::NAN.to_bits()),
            Just(f64::INFINITY.to_bits()),
            Just(0),
            Just(1),
            Just(u64::MAX),
            (-10.0..10.0f64).prop_map(f64::to_bits),
        ]
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(400))]
        #[test]
        fn scribbled_configs_and_measurements_never_panic(
            config_words in proptest::collection::vec((any::<usize>(), interesting()), 1..12),
            measurement_words in proptest::collection::vec((any::<usize>(), interesting()), 1..12),
            keepout in any::<bool>(),
        ) {
            let base = if keepout {
                flight_config(&scenario("keepout_fig2_6_phi0")).unwrap()
            } else {
                peer_mekf_config()
            };
            let config = scribbled(base, &config_words);
            let mut state = new_state();
            let status = init(&config, &mut state);
            let mut m = LyraFlightMeasurements {
                q: [0.9, 0.1, 0.3, 0.2],
                w: [0.01, 0.0, -0.01],
                gyro_count: 1,
                tracker_count: 1,
                ..Default::default()
            };
            m.gyro[0] = LyraFlightGyroSample { t: 0.1, rate: [0.01, 0.0, -0.01] };
            m.trackers[0] = LyraFlightTrackerSample {
                tracker: 0,
                valid: 1,
                epoch: 0.05,
                arrival: 0.1,
                q: [0.9, 0.1, 0.3, 0.2],
                covariance: [1e-9, 0.0, 0.0, 0.0, 1e-9, 0.0, 0.0, 0.0, 1e-9],
            };
            let m = scribbled(m, &measurement_words);
            let mut out = LyraFlightCommands::default();
            for k in 0..3 {
                let stepped = step(&mut state, &m, 0.1 * k as f64, &mut out);
                if status.code != LYRA_FLIGHT_OK {
                    prop_assert_eq!(stepped.code, LYRA_FLIGHT_NOT_INITIALISED);
                } else if stepped.code == LYRA_FLIGHT_OK {
                    prop_assert!(out.wheel_torque.iter().chain(&out.hdot).all(|v| v.is_finite()));
                } else {
                    prop_assert_eq!(out, LyraFlightCommands::default());
                }
            }
        }
    }
}
