use super::*;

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
