use super::*;
use lyra_controller::guidance::desaturation::solver::ProblemError;

fn gains(k_a: Option<f64>, k_q: Option<f64>, k_w: f64) -> Gains {
    Gains {
        k_a,
        k_q,
        k_w: Some(k_w),
        ..Gains::default()
    }
}

#[test]
fn arguments_are_named_in_either_spelling() {
    let e = bounds(
        &[1.0, 1.0, 1.0],
        Law::Dcm,
        gains(Some(1.0), None, -1.0),
        &[1e-3],
        KnowledgeArgs::default(),
        HoldArgs::default(),
    )
    .unwrap_err();
    assert_eq!(e.to_string(), "k_w = -1 must be finite and positive");
    assert_eq!(e.cli_message(), "--k-w = -1 must be finite and positive");
    let e = bounds(
        &[1.0, 1.0, 1.0],
        Law::Quaternion,
        gains(Some(1.0), None, 1.0),
        &[1e-3],
        KnowledgeArgs::default(),
        HoldArgs::default(),
    );
    assert_eq!(
        e.unwrap_err().cli_message(),
        "the quaternion law takes --k-q (and not --k-a)"
    );
    let mrp = Gains {
        k: Some(0.8),
        k_w: Some(1.0),
        ..Gains::default()
    };
    let e = bounds(
        &[1.0, 1.0, 1.0],
        Law::Mrp,
        mrp,
        &[1e-3],
        KnowledgeArgs::default(),
        HoldArgs::default(),
    )
    .unwrap_err();
    assert_eq!(e.cli_message(), "the mrp law takes --p (and not --k-w)");
    let e = bounds(
        &[1.0, 1.0, 1.0],
        Law::Mrp,
        Gains {
            k: Some(0.8),
            ..Gains::default()
        },
        &[1e-3],
        KnowledgeArgs::default(),
        HoldArgs::default(),
    );
    assert_eq!(e.unwrap_err().cli_message(), "the mrp law needs --p");
}

/// A negative knowledge figure or delay, and (4.9)'s refusals, are typed: the argument and
/// its value, the solver's own error kept as the source, each message in the library's
/// spelling and the command line's.
#[test]
fn refusals_keep_their_arguments_and_sources() {
    let e = bounds(
        &[1.0, 1.0, 1.0],
        Law::Dcm,
        gains(Some(1.0), None, 1.0),
        &[1e-3],
        KnowledgeArgs {
            bias_deg_h: Some(-0.5),
            ..KnowledgeArgs::default()
        },
        HoldArgs::default(),
    )
    .unwrap_err();
    assert_eq!(
        e,
        ArgError::Negative {
            arg: "bias_deg_h",
            value: -0.5
        }
    );
    assert_eq!(
        e.to_string(),
        "bias_deg_h = -0.5 must be finite and zero or more"
    );
    assert_eq!(
        e.cli_message(),
        "--bias-deg-h = -0.5 must be finite and zero or more"
    );
    let e = check_delay(Some(f64::NAN)).unwrap_err();
    assert!(matches!(e, ArgError::Negative { arg: "delay_s", value } if value.is_nan()));
    assert_eq!(
        e.cli_message(),
        "--delay-s = NaN must be finite and zero or more"
    );
    let e = desat_solve(1.0, 0.5, -0.3, 95.0).unwrap_err();
    assert!(matches!(
        e,
        ArgError::Desaturation {
            theta_max_deg: 95.0,
            source: ProblemError::ThetaMax(_)
        }
    ));
    assert!(std::error::Error::source(&e).is_some());
    assert_eq!(e.to_string(), "theta_max_deg = 95 must be in (0, 90)");
    assert_eq!(e.cli_message(), "--theta-max-deg = 95 must be in (0, 90)");
    let e = desat_solve(f64::INFINITY, 0.5, -0.3, 20.0).unwrap_err();
    assert_eq!(e.to_string(), "f = inf must be finite");
    assert_eq!(e.cli_message(), "--f = inf must be finite");
}

/// The quaternion law's bounds are the DCM law's at k_a = k_q / 4 (the MRP law's K / 8 is
/// held to the closed loop in tests/integration/bounds.rs).
#[test]
fn the_quaternion_gain_enters_as_its_dcm_equivalent() {
    let j = [2.0, 3.0, 4.0];
    let q = bounds(
        &j,
        Law::Quaternion,
        gains(None, Some(0.8), 1.5),
        &[1e-3],
        KnowledgeArgs::default(),
        HoldArgs::default(),
    )
    .unwrap();
    let d = bounds(
        &j,
        Law::Dcm,
        gains(Some(0.2), None, 1.5),
        &[1e-3],
        KnowledgeArgs::default(),
        HoldArgs::default(),
    )
    .unwrap();
    assert_eq!(q["attitude_rad"], d["attitude_rad"]);
    assert_eq!(q["k_a_equivalent"], 0.2);
}

/// `m_max` is one bound for every axis or one for each: three bounds give each axis the
/// bounds its own bound gives it (one scalar run per axis), and any other count, or a
/// negative bound, is refused naming the argument.
#[test]
fn the_disturbance_bound_is_one_or_one_per_axis() {
    let j = [2.0, 3.0, 4.0];
    let hold = || HoldArgs {
        period_s: Some(0.1),
        delay_s: Some(0.02),
    };
    let at = |m: &[f64]| {
        bounds(
            &j,
            Law::Dcm,
            gains(Some(0.1), None, 1.2),
            m,
            KnowledgeArgs::default(),
            hold(),
        )
    };
    let each = at(&[1e-4, 2e-4, 0.0]).unwrap();
    let keys = [
        "attitude_rad",
        "rate_rad_s",
        "held_attitude_rad",
        "held_rate_rad_s",
    ];
    for (i, m) in [1e-4_f64, 2e-4].into_iter().enumerate() {
        let one = at(&[m]).unwrap();
        for key in keys {
            let (a, b) = (
                each[key][i].as_f64().unwrap(),
                one[key][i].as_f64().unwrap(),
            );
            assert!((a - b).abs() <= 1e-12 * b, "{key}[{i}]: {a} {b}");
        }
    }
    // Nothing disturbs z: its bounds are zero.
    for key in keys {
        assert_eq!(each[key][2].as_f64(), Some(0.0), "{key}");
    }
    let e = at(&[1e-4, 2e-4]).unwrap_err();
    assert_eq!(e, ArgError::DisturbanceCount(vec![1e-4, 2e-4]));
    assert!(
        e.cli_message().starts_with("--m-max takes one bound"),
        "{e}"
    );
    assert_eq!(
        at(&[1e-4, -1.0, 1e-4]).unwrap_err().cli_message(),
        "--m-max = -1 must be finite and zero or more"
    );
    assert_eq!(
        at(&[0.0, 0.0, 0.0]).unwrap_err(),
        ArgError::NotPositive {
            arg: "m_max",
            value: 0.0
        }
    );
}

/// Every number in an answer, which must all be finite: serde_json writes a NaN or an infinity
/// as null.
fn all_finite(v: &serde_json::Value) -> bool {
    match v {
        serde_json::Value::Null => false,
        serde_json::Value::Number(n) => n.as_f64().is_some_and(f64::is_finite),
        serde_json::Value::Array(a) => a.iter().all(all_finite),
        serde_json::Value::Object(o) => o.values().all(all_finite),
        _ => true,
    }
}

#[test]
fn figures_past_the_range_are_refused_by_name() {
    let j = [2.0, 3.0, 4.0];
    let dcm = |inertia: &[f64], k_a: f64, k_w: f64, m: &[f64], hold: HoldArgs| {
        bounds(
            inertia,
            Law::Dcm,
            gains(Some(k_a), None, k_w),
            m,
            KnowledgeArgs::default(),
            hold,
        )
    };
    let out = |arg, value| Err(ArgError::OutOfRange { arg, value });
    let none = HoldArgs::default;
    assert_eq!(dcm(&j, 1e308, 5.0, &[1e-4], none()), out("k_a", 1e308));
    assert_eq!(dcm(&j, 1.0, 1e308, &[1e-4], none()), out("k_w", 1e308));
    assert_eq!(dcm(&j, 1.0, 1e-101, &[1e-4], none()), out("k_w", 1e-101));
    assert_eq!(dcm(&j, 1.0, 5.0, &[1e308], none()), out("m_max", 1e308));
    assert_eq!(
        dcm(&j, 1.0, 5.0, &[0.0, 1e-4, 1e-300], none()),
        out("m_max", 1e-300)
    );
    assert_eq!(
        dcm(&[1e300; 3], 1.0, 5.0, &[1e-4], none()),
        out("inertia", 1e300)
    );
    let held = |period: f64, delay: f64| HoldArgs {
        period_s: Some(period),
        delay_s: Some(delay),
    };
    assert_eq!(
        dcm(&j, 1.0, 5.0, &[1e-4], held(1e101, 0.0)),
        out("period_s", 1e101)
    );
    // A delay is any finite length: past the margin it is refused by that, and one too short
    // for the delayed integration is bounded on the undelayed loop.
    assert!(matches!(
        dcm(&j, 1.0, 5.0, &[1e-4], held(0.1, 1e300)),
        Err(ArgError::UnstableDelay { delay: 1e300, .. })
    ));
    assert!(dcm(&j, 1.0, 5.0, &[1e-4], held(0.1, 1e-200)).is_ok());
    let e = bounds(
        &j,
        Law::Dcm,
        gains(Some(1.0), None, 5.0),
        &[1e-4],
        KnowledgeArgs {
            attitude_deg: Some(1e200),
            ..KnowledgeArgs::default()
        },
        none(),
    )
    .unwrap_err();
    assert_eq!(
        e,
        ArgError::OutOfRange {
            arg: "knowledge_deg",
            value: 1e200
        }
    );
    assert_eq!(
        dcm(&j, 1e308, 5.0, &[1e-4], none()).unwrap_err().cli_message(),
        "--k-a = 1e308 is outside 1e-100 to 1e100 in magnitude, where the bounds' closed forms stay within f64"
    );
    // Zero stays allowed where it is (an axis's disturbance bound, no delay), and the range's
    // ends are inside it.
    assert!(dcm(&j, 1.0, 5.0, &[0.0, 1e-100, 1e100], held(0.1, 0.0)).is_ok());
    assert!(dcm(&j, 1.0, 5.0, &[0.0, 0.0, 1e-4], held(0.1, 0.0)).is_ok());
}

#[test]
fn every_answer_inside_the_range_is_finite_and_a_refusal_names_what_binds() {
    // Each figure at either end of the range and at 1, in every combination, continuous and
    // sampled: an answer is all finite numbers, and a refusal is one that names a limit, never
    // a delay's where there is none. (With a delay too, the extreme loops' delayed integration
    // runs to its step limit at seconds a case; the delay's refusals are tested on their own.)
    let ends = [1e-100, 1.0, 1e100];
    let holds = [None, Some((0.1, 0.0)), Some((1e-100, 0.0))];
    let (mut answered, mut refused) = (0, 0);
    for (&k_a, &k_w, &m, &moment) in itertools_product(&ends) {
        for hold in holds {
            let args = HoldArgs {
                period_s: hold.map(|h| h.0),
                delay_s: hold.map(|h| h.1),
            };
            let knowledge = KnowledgeArgs {
                attitude_deg: Some(1e-3),
                ..KnowledgeArgs::default()
            };
            let at = format!("k_a {k_a:e}, k_w {k_w:e}, m {m:e}, J {moment:e}, {hold:?}");
            match bounds(
                &[moment; 3],
                Law::Dcm,
                gains(Some(k_a), None, k_w),
                &[m],
                knowledge,
                args,
            ) {
                Ok(answer) => {
                    answered += 1;
                    assert!(all_finite(&answer), "{at}: {answer}");
                }
                Err(ArgError::UnstableDelay { delay, .. }) => {
                    refused += 1;
                    assert!(delay > 0.0, "{at}: a delay refusal without a delay");
                }
                Err(ArgError::HoldTooLong { .. } | ArgError::NoiseUnsettled { .. }) => refused += 1,
                Err(e) => panic!("{at}: {e}"),
            }
            // The same figures as a requirement for the design.
            let design_hold = HoldArgs {
                period_s: hold.map(|h| h.0),
                delay_s: hold.map(|h| h.1),
            };
            match design(
                &[moment; 3],
                &[m],
                k_a,
                k_w,
                KnowledgeArgs::default(),
                design_hold,
            ) {
                Ok(answer) => assert!(all_finite(&answer), "design {at}: {answer}"),
                Err(ArgError::Design(_) | ArgError::HeldDesign(_)) => {}
                Err(e) => panic!("design {at}: {e}"),
            }
        }
    }
    // Both kinds occur, so the assertions above were made on each.
    assert!(
        answered > 50 && refused > 50,
        "{answered} answered, {refused} refused"
    );
}

/// Every combination of four figures from `values`.
fn itertools_product(values: &[f64; 3]) -> impl Iterator<Item = (&f64, &f64, &f64, &f64)> {
    values.iter().flat_map(move |a| {
        values.iter().flat_map(move |b| {
            values
                .iter()
                .flat_map(move |c| values.iter().map(move |d| (a, b, c, d)))
        })
    })
}

#[test]
fn a_loop_with_next_to_no_damping_is_refused_for_its_period_not_a_delay() {
    // ζ = k_ω/√(8 k_a J) = 1e-30/√8 ≈ 3.5e-31: the under-damped ∫|φ̇| carries
    // (1 + r)/(1 − r) with r = exp(−cπ/ω_d) ≈ exp(−πζ), and πζ ≈ 1.1e-30 is below half an ulp
    // of 1, so r = 1 in f64 and the hold's V is unbounded: no period certifies, 1/V = 0. There
    // is no delay, so the refusal is the period's.
    let e = bounds(
        &[1e30; 3],
        Law::Dcm,
        gains(Some(1e-30), None, 1e-30),
        &[1e-4],
        KnowledgeArgs::default(),
        HoldArgs {
            period_s: Some(0.1),
            delay_s: None,
        },
    )
    .unwrap_err();
    assert_eq!(
        e,
        ArgError::HoldTooLong {
            period: 0.1,
            delay: 0.0,
            longest: 0.0
        }
    );
}
