//! The design tools on the command line: `lyra bounds` (continuous, sampled, on an estimate)
//! against the library and the flown demo, `lyra design` (continuous, sampled, on an estimate)
//! certified by `lyra bounds`, and `lyra desat solve`.

use crate::cli::{json, lyra, refused, run_shipped};

#[test]
fn bounds_command_matches_the_library_and_accepts_the_quaternion_gain() {
    let dcm = json(
        &lyra()
            .args([
                "bounds",
                "--inertia",
                "2,3,4",
                "--k-a",
                "0.1",
                "--k-w",
                "1.2",
                "--m-max",
                "1e-3",
            ])
            .output()
            .unwrap(),
    );
    let quat = json(
        &lyra()
            .args([
                "bounds",
                "--inertia",
                "2,3,4",
                "--law",
                "quaternion",
                "--k-q",
                "0.4",
                "--k-w",
                "1.2",
                "--m-max",
                "1e-3",
            ])
            .output()
            .unwrap(),
    );
    let lib = lyra_controller::bounds::bounds([2.0, 3.0, 4.0], 0.1, 1.2, [1e-3; 3]);
    for i in 0..3 {
        // serde_json's default float parser may be one ulp off.
        assert!(
            (dcm["attitude_rad"][i].as_f64().unwrap() - lib.attitude_rad[i]).abs()
                <= 1e-15 * lib.attitude_rad[i]
        );
        assert!(
            (dcm["rate_rad_s"][i].as_f64().unwrap() - lib.rate_rad_s[i]).abs()
                <= 1e-15 * lib.rate_rad_s[i]
        );
        let (a, b) = (
            quat["attitude_rad"][i].as_f64().unwrap(),
            dcm["attitude_rad"][i].as_f64().unwrap(),
        );
        assert!(
            (a - b).abs() <= 1e-14 * b,
            "k_q = 4 k_a must give the same bound: {a} vs {b}"
        );
    }
}

/// `--period-s` adds the sampled loop's bounds, the library's held bounds (the continuous ones
/// times the hold's factor, above 1), and a period too long for them is refused naming the
/// longest.
#[test]
fn bounds_command_gives_the_sampled_loop_and_refuses_a_period_too_long() {
    let args = [
        "bounds",
        "--inertia",
        "2,3,4",
        "--k-a",
        "0.1",
        "--k-w",
        "1.2",
        "--m-max",
        "1e-3",
    ];
    let b = json(
        &lyra()
            .args(args)
            .args(["--period-s", "0.2", "--delay-s", "0.1"])
            .output()
            .unwrap(),
    );
    for (i, inertia) in [2.0, 3.0, 4.0].into_iter().enumerate() {
        let axis = lyra_controller::bounds::AxisLoop {
            inertia,
            k_a: 0.1,
            k_w: 1.2,
        };
        let held = axis.held_attitude_bound(1e-3, 0.2, 0.1).unwrap();
        let printed = b["held_attitude_rad"][i].as_f64().unwrap();
        assert!(
            (printed - held).abs() <= 1e-15 * held,
            "{printed} vs {held}"
        );
        assert!(b["hold_factor"][i].as_f64().unwrap() > 1.0);
        assert!(printed > axis.delayed_norms(0.1).unwrap().l1 * 1e-3);
    }
    let out = lyra()
        .args(args)
        .args(["--period-s", "5"])
        .output()
        .unwrap();
    refused(
        &out,
        &[
            "--period-s = 5 s is not below",
            "the longest control period",
        ],
    );
}

/// `--gyro-hz` is the gyro the sampled loop's noise term reads: at a 10 ms period with the
/// disturbance and the knowledge errors negligible, a gyro at 800 Hz (eight readings a sample)
/// gives √8 times the noise term of one reading a sample (the law samples the noise
/// unaveraged), within 1 %, and the printed figure is the library's.
#[test]
fn bounds_command_takes_the_gyro_rate() {
    let pointing = |extra: &[&str]| -> Vec<f64> {
        let b = json(
            &lyra()
                .args([
                    "bounds",
                    "--inertia",
                    "2,3,4",
                    "--k-a",
                    "0.1",
                    "--k-w",
                    "1.2",
                ])
                .args([
                    "--m-max",
                    "1e-15",
                    "--arw-deg-rt-h",
                    "0.1",
                    "--period-s",
                    "0.01",
                ])
                .args(extra)
                .output()
                .unwrap(),
        );
        (0..3)
            .map(|i| b["held_pointing_rad"][i].as_f64().unwrap())
            .collect()
    };
    let (one, eight) = (pointing(&[]), pointing(&["--gyro-hz", "800"]));
    for (i, inertia) in [2.0, 3.0, 4.0].into_iter().enumerate() {
        assert!(
            (eight[i] / one[i] / 8f64.sqrt() - 1.0).abs() < 0.01,
            "{} vs {}",
            eight[i],
            one[i]
        );
        let axis = lyra_controller::bounds::AxisLoop {
            inertia,
            k_a: 0.1,
            k_w: 1.2,
        };
        let arw = 0.1 * std::f64::consts::PI / 180.0 / 60.0;
        let noise = axis.held_noise_3sigma(arw, 0.01, 0.0, 1.0 / 800.0).unwrap();
        assert!(
            (eight[i] - noise).abs() <= 1e-9 * noise,
            "{} vs {noise}",
            eight[i]
        );
    }
}

/// `design --period-s` gives gains that `bounds --period-s` certifies for the sampled loop, where
/// the continuous design's gains leave it uncertified; a period too long for any gains is
/// refused (exit 2) naming the longest.
#[test]
fn design_command_certifies_the_sampled_loop() {
    let requirement = [
        "--inertia",
        "2,3,4",
        "--m-max",
        "1e-4",
        "--attitude-rad",
        "1e-3",
        "--rate-rad-s",
        "2e-4",
    ];
    let held_attitude = |k_a: f64, k_w: f64| -> Vec<f64> {
        let b = json(
            &lyra()
                .args(["bounds", "--inertia", "2,3,4", "--m-max", "1e-4"])
                .args(["--k-a", &k_a.to_string(), "--k-w", &k_w.to_string()])
                .args(["--period-s", "0.2", "--delay-s", "0.1"])
                .output()
                .unwrap(),
        );
        (0..3)
            .map(|i| b["held_attitude_rad"][i].as_f64().unwrap_or(f64::INFINITY))
            .collect()
    };
    let gains = |d: &serde_json::Value| (d["k_a"].as_f64().unwrap(), d["k_w"].as_f64().unwrap());
    let held = json(
        &lyra()
            .arg("design")
            .args(requirement)
            .args(["--period-s", "0.2", "--delay-s", "0.1"])
            .output()
            .unwrap(),
    );
    let (k_a, k_w) = gains(&held);
    assert!(held_attitude(k_a, k_w).iter().all(|&a| a <= 1e-3), "{held}");
    let continuous = json(&lyra().arg("design").args(requirement).output().unwrap());
    let (k_a0, k_w0) = gains(&continuous);
    assert!(k_a > k_a0, "{held} against {continuous}");
    assert!(held_attitude(k_a0, k_w0).iter().any(|&a| a > 1e-3));
    let out = lyra()
        .args(["design", "--inertia", "2,3,4", "--m-max", "1e-3"])
        .args([
            "--attitude-rad",
            "1e-3",
            "--rate-rad-s",
            "1e-3",
            "--period-s",
            "5",
        ])
        .output()
        .unwrap();
    refused(&out, &["--period-s = 5 s is too long", "a period under"]);
}

/// `design --period-s` on an estimate requires the pointing of the true error: `bounds` with
/// the printed gains and the same knowledge gives a `held_pointing_rad` within the requirement
/// on every axis, and knowledge without a period is refused (exit 2).
#[test]
fn design_command_on_an_estimate_certifies_the_pointing() {
    let knowledge = ["--knowledge-deg", "0.00573", "--bias-deg-h", "0.2"];
    let noise = ["--arw-deg-rt-h", "0.0034", "--gyro-hz", "20"];
    let d = json(
        &lyra()
            .args(["design", "--inertia", "2,3,4", "--m-max", "1e-4"])
            .args([
                "--attitude-rad",
                "1e-3",
                "--rate-rad-s",
                "2e-4",
                "--period-s",
                "0.2",
            ])
            .args(knowledge)
            .args(noise)
            .output()
            .unwrap(),
    );
    let (k_a, k_w) = (d["k_a"].as_f64().unwrap(), d["k_w"].as_f64().unwrap());
    let b = json(
        &lyra()
            .args([
                "bounds",
                "--inertia",
                "2,3,4",
                "--m-max",
                "1e-4",
                "--period-s",
                "0.2",
            ])
            .args(["--k-a", &k_a.to_string(), "--k-w", &k_w.to_string()])
            .args(knowledge)
            .args(noise)
            .output()
            .unwrap(),
    );
    for i in 0..3 {
        let pointing = b["held_pointing_rad"][i].as_f64().unwrap();
        assert!(pointing <= 1e-3 * (1.0 + 1e-12), "{b}");
        assert_eq!(d["held_pointing_rad"][i].as_f64().unwrap(), pointing);
    }
    let out = lyra()
        .args(["design", "--inertia", "2,3,4", "--m-max", "1e-4"])
        .args(["--attitude-rad", "1e-3", "--rate-rad-s", "2e-4"])
        .args(knowledge)
        .output()
        .unwrap();
    refused(&out, &["--period-s"]);
}

#[test]
fn design_command_gains_meet_the_requirement() {
    let d = json(
        &lyra()
            .args([
                "design",
                "--inertia",
                "2,3,4",
                "--m-max",
                "1e-3",
                "--attitude-rad",
                "2e-3",
                "--rate-rad-s",
                "2e-4",
            ])
            .output()
            .unwrap(),
    );
    let (k_a, k_w) = (d["k_a"].as_f64().unwrap(), d["k_w"].as_f64().unwrap());
    let b = json(
        &lyra()
            .args([
                "bounds",
                "--inertia",
                "2,3,4",
                "--k-a",
                &k_a.to_string(),
                "--k-w",
                &k_w.to_string(),
                "--m-max",
                "1e-3",
            ])
            .output()
            .unwrap(),
    );
    for i in 0..3 {
        assert!(b["attitude_rad"][i].as_f64().unwrap() <= 2e-3 * (1.0 + 1e-9));
        assert!(b["rate_rad_s"][i].as_f64().unwrap() <= 2e-4 * (1.0 + 1e-9));
    }
    assert_eq!(d["k_q"].as_f64().unwrap(), 4.0 * k_a);
}

/// The shipped bounds demonstration stays inside what `lyra bounds` promises, and comes near it.
#[test]
fn bounds_demo_scenario_stays_within_lyra_bounds() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("demo");
    let st = run_shipped("bounds_demo.toml", &out);
    assert!(st.status.success());
    let b = json(
        &lyra()
            .args([
                "bounds",
                "--inertia",
                "2,3,4",
                "--law",
                "quaternion",
                "--k-q",
                "0.4",
                "--k-w",
                "1.2",
                "--m-max",
                "5e-4",
            ])
            .output()
            .unwrap(),
    );
    let csv = std::fs::read_to_string(out.join("timeseries.csv")).unwrap();
    let mut lines = csv.lines();
    let cols: Vec<&str> = lines.next().unwrap().split(',').collect();
    let rows: Vec<Vec<f64>> = lines
        .map(|l| l.split(',').map(|x| x.parse().unwrap()).collect())
        .collect();
    for (i, (att, rate)) in [
        ("err_x", "w_rel_x"),
        ("err_y", "w_rel_y"),
        ("err_z", "w_rel_z"),
    ]
    .iter()
    .enumerate()
    {
        let max = |name: &str| {
            let k = cols.iter().position(|c| c == &name).unwrap();
            rows.iter().map(|r| r[k].abs()).fold(0.0, f64::max)
        };
        let (ba, br) = (
            b["attitude_rad"][i].as_f64().unwrap(),
            b["rate_rad_s"][i].as_f64().unwrap(),
        );
        assert!(
            max(att) <= ba * 1.003 && max(att) >= 0.4 * ba,
            "{att}: {} vs bound {ba}",
            max(att)
        );
        assert!(
            max(rate) <= br * 1.003 && max(rate) >= 0.3 * br,
            "{rate}: {} vs bound {br}",
            max(rate)
        );
    }
}

/// `lyra desat solve` prints both solutions; each `value` is the objective of (4.9) at its own
/// angles (recomputed here), θ = θ_max, the approximate value is −|f| − θ_max√(g²+h²), and the
/// exact one is no worse. Bad numbers exit with code 2 naming the argument.
#[test]
fn desat_solve_prints_both_solutions_as_json() {
    let (f, g, h, t_deg) = (0.8, -1.5, 0.3, 10.0);
    let out = lyra()
        .args([
            "desat",
            "solve",
            "--f",
            "0.8",
            "--g",
            "-1.5",
            "--h",
            "0.3",
            "--theta-max-deg",
            "10",
        ])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v = json(&out);
    let theta_max = f64::to_radians(t_deg);
    let mut values = Vec::new();
    for kind in ["exact", "approx"] {
        let s = &v[kind];
        let get = |k: &str| s[k].as_f64().unwrap_or_else(|| panic!("{kind}.{k}: {s}"));
        let (phi, psi, theta) = (get("phi"), get("psi"), get("theta"));
        let objective = f * (phi + psi).sin() + theta * (g * phi.sin() - h * psi.sin());
        assert!((get("value") - objective).abs() < 1e-14, "{kind}: {s}");
        assert!((theta - theta_max).abs() < 1e-15);
        values.push(get("value"));
    }
    assert!((values[1] - (-f64::abs(f) - theta_max * f64::hypot(g, h))).abs() < 1e-14);
    assert!(values[0] <= values[1]);
    for (args, needle) in [
        (["--f", "nan", "--theta-max-deg", "10"], "--f = NaN"),
        (
            ["--f", "1", "--theta-max-deg", "90"],
            "--theta-max-deg = 90",
        ),
        (["--f", "1", "--theta-max-deg", "0"], "--theta-max-deg = 0"),
    ] {
        let out = lyra()
            .args(["desat", "solve", "--g", "1", "--h", "1"])
            .args(args)
            .output()
            .unwrap();
        refused(&out, &[needle]);
    }
}

/// `lyra bounds` with knowledge errors adds `pointing_rad`: on overdamped axes (∫|g| = 1/(2k_a))
/// an attitude knowledge error δ alone adds exactly δ, and the gyro's white noise its 3σ
/// through the loop, 3σ_v √(k_ω/(4k_a)).
#[test]
fn bounds_with_knowledge_error_add_the_propagated_terms() {
    let output = |extra: &[&str]| {
        let mut args = ["bounds", "--inertia", "2,3,4", "--k-a", "0.1", "--k-w", "3"].to_vec();
        args.extend_from_slice(&["--m-max", "5e-4"]);
        args.extend_from_slice(extra);
        lyra().args(&args).output().unwrap()
    };
    let run = |extra: &[&str]| json(&output(extra));
    let plain = run(&[]);
    assert!(plain.get("pointing_rad").is_none());
    let attitude = run(&["--knowledge-deg", "0.1"]);
    let noise = run(&["--arw-deg-rt-h", "0.5"]);
    let deg = std::f64::consts::PI / 180.0;
    for i in 0..3 {
        let control = plain["attitude_rad"][i].as_f64().unwrap();
        let with_attitude = attitude["pointing_rad"][i].as_f64().unwrap();
        assert!(
            (with_attitude - control - 0.1 * deg).abs() < 1e-15,
            "{with_attitude}"
        );
        let sigma_v = 0.5 * deg / 60.0;
        let three_sigma = 3.0 * sigma_v * (3.0f64 / (4.0 * 0.1)).sqrt();
        let with_noise = noise["pointing_rad"][i].as_f64().unwrap();
        assert!(
            (with_noise - control - three_sigma).abs() < 1e-15,
            "{with_noise}"
        );
    }
    refused(
        &output(&["--bias-deg-h", "-1"]),
        &["--bias-deg-h = -1 must be finite and zero or more"],
    );
}

/// A command delay past the loop's margin is refused at once (exit 2), naming the margin, for
/// `bounds` and `design` (the widest margin of any gains it could choose) alike and whatever
/// its length: at 1e9 s the delayed response's
/// history alone would be 1.6 TB. The margin printed is the least of the three axes' Nyquist
/// margins, derived here by hand for the peer loop (DCM-equivalent k_a = K/8, k_ω = P).
#[test]
fn a_delay_past_the_margin_is_refused_naming_it() {
    // J = 2 (the least margin: the highest crossover), the MRP law's k_a = K/8, k_ω = P.
    let margin = crate::common::delay_margin_by_hand(2.0, 0.05 / 8.0, 0.5);
    let bounds = |delay: f64| {
        lyra()
            .args(["bounds", "--inertia", "2,3,4", "--law", "mrp"])
            .args([
                "--k",
                "0.05",
                "--p",
                "0.5",
                "--m-max",
                "1e-4",
                "--period-s",
                "0.1",
            ])
            .args(["--delay-s", &delay.to_string()])
            .output()
            .unwrap()
    };
    assert!(bounds(0.95 * margin).status.success());
    for delay in [1.05 * margin, 1e9, 1e300] {
        let text = refused(&bounds(delay), &["destabilises", "its delay margin is"]);
        let printed = crate::common::number_after(&text, "its delay margin is ");
        assert!(
            (printed - margin).abs() <= 1e-12 * margin,
            "{printed} against {margin}"
        );
    }
    // The requirement, 1 mrad and 1 mrad/s, sampled at 0.1 s.
    let requirement = "--attitude-rad=1e-3 --rate-rad-s=1e-3 --period-s=0.1";
    for delay in ["1e9", "1e300"] {
        let out = lyra()
            .args(["design", "--inertia", "2,3,4", "--m-max", "1e-4"])
            .args(requirement.split(' '))
            .args(["--delay-s", delay])
            .output()
            .unwrap();
        refused(
            &out,
            &[
                "destabilises",
                "the longest delay any rate gain",
                "stands is",
            ],
        );
    }
}

/// `--m-max` takes one bound for every axis or one for each. Each axis held to its own
/// (5e-4 N·m about z, a tenth of it about x and y), `design` certifies 2.5e-5 rad at 0.05 s
/// where taking 5e-4 N·m on every axis is refused; `bounds` at the printed gains with the same
/// per-axis bound gives each axis's held bound within the requirement.
#[test]
fn each_axis_is_designed_for_its_own_disturbance_bound() {
    let requirement = "--attitude-rad=2.5e-5 --rate-rad-s=1e-3 --period-s=0.05";
    let design = |m_max: &str| {
        lyra()
            .args(["design", "--inertia", "2,3,4", "--m-max", m_max])
            .args(requirement.split(' '))
            .output()
            .unwrap()
    };
    refused(
        &design("5e-4"),
        &["no gains with k_w from 0.2 of critical damping"],
    );
    let d = json(&design("5e-5,5e-5,5e-4"));
    let (k_a, k_w) = (d["k_a"].as_f64().unwrap(), d["k_w"].as_f64().unwrap());
    let b = json(
        &lyra()
            .args(["bounds", "--inertia", "2,3,4", "--m-max", "5e-5,5e-5,5e-4"])
            .args(["--k-a", &k_a.to_string(), "--k-w", &k_w.to_string()])
            .args(["--period-s", "0.05"])
            .output()
            .unwrap(),
    );
    for i in 0..3 {
        let held = b["held_attitude_rad"][i].as_f64().unwrap();
        assert!(held <= 2.5e-5, "axis {i}: {b}");
        assert_eq!(
            held,
            d["held_attitude_rad"][i].as_f64().unwrap(),
            "axis {i}"
        );
    }
    refused(
        &lyra()
            .args(["design", "--inertia", "2,3,4", "--m-max", "1e-4,1e-4"])
            .args(requirement.split(' '))
            .output()
            .unwrap(),
        &["--m-max takes one bound for every axis, or three"],
    );
}
