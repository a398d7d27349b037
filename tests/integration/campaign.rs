//! Campaigns: determinism whatever the thread count, the inertia policy, dispersions of zone
//! and route geometry, and refusals (existing results, bad dispersions).

use lyra::campaign::{rows, run, run_some, runs_csv, runs_csv_line};
use lyra::scenario::campaign::{load, InertiaPolicy, Spread};
use std::path::{Path, PathBuf};
use std::process::Command;

/// A run's closed-loop figures (it must have run, in the closed loop).
fn closed_loop(r: &lyra::campaign::RunResult) -> lyra::campaign::Metrics {
    match r.outcome.as_ref() {
        Ok(lyra::campaign::RunMetrics::ClosedLoop(m)) => *m,
        other => panic!("run {}: {other:?}", r.index),
    }
}

fn campaign_file() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/campaigns/fmu_loop_mc.toml")
}

/// The same seed gives the same runs.csv on 1 and 2 threads, byte for byte, and another seed
/// gives other draws.
#[test]
fn campaign_results_do_not_depend_on_the_thread_count() {
    let mut spec = load(&campaign_file()).unwrap();
    spec.runs = 60;
    let (one, t1) = run(&spec, 1, |_| {}).unwrap();
    let (two, t2) = run(&spec, 2, |_| {}).unwrap();
    assert_eq!((t1, t2), (1, 2));
    assert_eq!(runs_csv(&spec, &rows(&one)), runs_csv(&spec, &rows(&two)));
    assert!(one.iter().all(|r| r.outcome.is_ok()));
    spec.seed += 1;
    let (other, _) = run(&spec, 2, |_| {}).unwrap();
    assert_ne!(runs_csv(&spec, &rows(&one)), runs_csv(&spec, &rows(&other)));
}

/// Any split of the campaign into parts, run in any order, gives the whole campaign's rows:
/// a run depends on the seed and its index only (what Dask chunks rely on). An index beyond
/// the campaign is refused, naming it.
#[test]
fn campaign_parts_in_any_order_make_the_whole_campaign() {
    let mut spec = load(&campaign_file()).unwrap();
    spec.runs = 30;
    let (whole, _) = run(&spec, 2, |_| {}).unwrap();
    let mut parts = Vec::new();
    for chunk in [&[17usize, 3, 29][..], &[0, 1, 2], &[28, 27]] {
        let (r, _) = run_some(&spec, chunk, 1, |_| {}).unwrap();
        assert_eq!(r.iter().map(|r| r.index).collect::<Vec<_>>(), chunk);
        parts.extend(rows(&r));
    }
    // Compared as runs.csv lines: the metrics a run has not (NaN) are equal there.
    let by_index = rows(&whole);
    for p in &parts {
        assert_eq!(
            runs_csv_line(&spec, p),
            runs_csv_line(&spec, &by_index[p.index])
        );
    }
    let e = run_some(&spec, &[5, 30], 1, |_| {}).unwrap_err();
    assert_eq!(
        e.to_string(),
        "runs: run 30 is not in the campaign, which has runs 0 to 29 (runs = 30)"
    );
}

/// Inertia dispersions wide enough to break the triangle inequality often: "resample" redraws
/// (counted) until every run is physical; "reject" keeps such runs as rejected, saying why.
#[test]
fn non_physical_inertia_is_redrawn_or_rejected_and_counted() {
    let mut spec = load(&campaign_file()).unwrap();
    spec.runs = 40;
    for d in spec
        .dispersions
        .iter_mut()
        .filter(|d| d.field.starts_with("spacecraft.inertia"))
    {
        d.spread = Spread::Normal(1.2);
    }
    let (resampled, _) = run(&spec, 2, |_| {}).unwrap();
    let redraws: usize = resampled.iter().map(|r| r.redraws).sum();
    assert!(resampled.iter().all(|r| r.outcome.is_ok()));
    assert!(redraws > 5, "{redraws}");
    spec.inertia_policy = InertiaPolicy::Reject;
    let (rejected, _) = run(&spec, 2, |_| {}).unwrap();
    let refused: Vec<&lyra::campaign::Rejection> = rejected
        .iter()
        .filter_map(|r| r.outcome.as_ref().err())
        .collect();
    println!(
        "{redraws} redraws with resample; {} of 40 rejected with reject",
        refused.len()
    );
    assert!(!refused.is_empty() && refused.len() < 40);
    assert!(
        refused
            .iter()
            .all(|why| matches!(why, lyra::campaign::Rejection::Inertia(refusal) if refusal.field.starts_with("spacecraft.inertia"))
                && why.to_string().contains("non-physical inertia")),
        "{refused:?}"
    );
    assert!(rejected.iter().all(|r| r.redraws == 0));
}

fn lyra() -> Command {
    Command::new(env!("CARGO_BIN_EXE_lyra"))
}

fn write_campaign(dir: &Path, body: &str) -> PathBuf {
    let path = dir.join("c.toml");
    std::fs::write(&path, body).unwrap();
    path
}

/// Zone and route geometry disperse like any other number: a keep-out slew with the Sun cone's
/// half-angle drawn and a route with its frequency l drawn both run, every run different, and
/// report their own metrics (the least zone margin, positive: never inside; the largest route
/// deviation, under the 15 m of sec. 3.7 for l = 1000 ± 100).
#[test]
fn zone_and_route_geometry_can_be_dispersed() {
    let dir = tempfile::tempdir().unwrap();
    let scenarios = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios");
    for (base, field, width) in [
        (
            "keepout_fig2_6.toml",
            "keepout.zones[0].half_angle_deg",
            1.0,
        ),
        ("route_l1000.toml", "reference.route.l", 100.0),
    ] {
        let file = write_campaign(
            dir.path(),
            &format!(
                "name = \"g\"\nbase = \"{}\"\nruns = 3\nseed = 5\n\n[[dispersion]]\nfield = \"{field}\"\nkind = \"uniform\"\nhalf_width = {width}\n",
                scenarios.join(base).display()
            ),
        );
        let mut spec = load(&file).unwrap();
        spec.runs = 3;
        let (results, _) = run(&spec, 2, |_| {}).unwrap();
        let values: Vec<f64> = results.iter().map(|r| r.values[0]).collect();
        assert!(
            results.iter().all(|r| r.outcome.is_ok()),
            "{base}: {:?}",
            results.iter().map(|r| &r.outcome).collect::<Vec<_>>()
        );
        assert!(values[0] != values[1] && values[1] != values[2]);
        let metrics: Vec<_> = results.iter().map(closed_loop).collect();
        let keepout = field.starts_with("keepout");
        let own: Vec<f64> = metrics
            .iter()
            .map(|m| {
                if keepout {
                    m.min_zone_margin_rad
                } else {
                    m.max_route_deviation_m
                }
            })
            .collect();
        println!("{base}: {field} = {values:?} gives {own:?}");
        assert!(own.iter().all(|v| v.is_finite() && *v > 0.0), "{own:?}");
        if keepout {
            assert!(metrics.iter().all(|m| m.max_route_deviation_m.is_nan()));
        } else {
            assert!(own.iter().all(|v| *v < 15.0), "{own:?}");
            assert!(metrics.iter().all(|m| m.min_zone_margin_rad.is_nan()));
        }
        let maxima: Vec<f64> = metrics.iter().map(|m| m.max_requested_torque).collect();
        assert!(
            maxima[0] != maxima[1],
            "{base}: the dispersion changed nothing"
        );
    }
}

/// A second campaign into a folder holding results is refused unless --force; with --force it
/// runs and the CSV has one row per run, a progress bar and histograms notwithstanding.
#[test]
fn existing_results_are_refused_unless_forced() {
    let out = tempfile::tempdir().unwrap();
    let args = |force: bool| {
        let mut c = lyra();
        c.args([
            "campaign",
            campaign_file().to_str().unwrap(),
            "--out",
            out.path().to_str().unwrap(),
        ]);
        if force {
            c.arg("--force");
        }
        c.output().unwrap()
    };
    let first = args(false);
    assert!(
        first.status.success(),
        "{}",
        String::from_utf8_lossy(&first.stderr)
    );
    let text = std::fs::read_to_string(out.path().join("runs.csv")).unwrap();
    assert_eq!(text.lines().count(), 201);
    assert!(out.path().join("report.json").exists());
    let again = args(false);
    assert_eq!(again.status.code(), Some(2));
    let err = String::from_utf8_lossy(&again.stderr);
    assert!(
        err.contains("already holds campaign results") && err.contains("--force"),
        "{err}"
    );
    assert!(args(true).status.success());
}

/// A campaign whose runs.csv would pass 1 GiB (its rows are held to be written all or
/// nothing) is refused before a run is drawn, naming the file, the line of `runs` and the
/// size: it once aborted allocating 800 GB for 1e11 runs. The limit falls where runs.csv's
/// columns at 25 bytes each reach 2^30 bytes, and nothing is written.
#[test]
fn a_campaign_too_large_to_hold_is_refused_before_it_runs() {
    let mut spec = load(&campaign_file()).unwrap();
    let columns = lyra::campaign::runs_csv_header(&spec).split(',').count();
    let most = (1usize << 30) / (columns * 25);
    spec.runs = most;
    assert!(lyra::campaign::check_size(&spec).is_ok());
    spec.runs = most + 1;
    assert!(matches!(
        lyra::campaign::check_size(&spec),
        Err(lyra::error::CampaignError::TooLarge { runs, .. }) if runs == most + 1
    ));
    assert!(run(&spec, 1, |_| panic!("a run was drawn")).is_err());
    assert!(lyra::campaign::fmu_plan(&spec).is_err());

    let dir = tempfile::tempdir().unwrap();
    let text = std::fs::read_to_string(campaign_file()).unwrap();
    let line = text.lines().position(|l| l.starts_with("runs =")).unwrap() + 1;
    let huge = text
        .lines()
        .map(|l| match l.starts_with("runs =") {
            true => "runs = 100000000000",
            false => l,
        })
        .collect::<Vec<_>>()
        .join("\n")
        .replace(
            "base = \"",
            &format!("base = \"{}/", campaign_file().parent().unwrap().display()),
        );
    let file = dir.path().join("huge.toml");
    std::fs::write(&file, huge).unwrap();
    let out = dir.path().join("out");
    for extra in [None, Some("--plan-only")] {
        let mut c = lyra();
        c.args([
            "campaign",
            file.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ]);
        c.args(extra);
        let st = c.output().unwrap();
        let err = String::from_utf8_lossy(&st.stderr);
        assert_eq!(st.status.code(), Some(2), "{err}");
        assert!(
            err.contains(&format!("huge.toml:{line}: runs: 100000000000 runs"))
                && err.contains("GiB"),
            "{err}"
        );
        assert!(!out.exists(), "nothing is written");
    }
}

#[test]
fn bad_campaigns_are_refused_naming_the_field_and_line() {
    let dir = tempfile::tempdir().unwrap();
    let base = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/fmu_loop_mc_base.toml");
    for (body, needles) in [
        (
            "[[dispersion]]\nfield = \"controller.k_z\"\nkind = \"normal\"\nsigma = 0.1\n",
            &[
                "c.toml:7",
                "dispersion[0].field",
                "`controller.k_z` is not in the base scenario",
            ][..],
        ),
        (
            "[[dispersion]]\nfield = \"controller.law\"\nkind = \"normal\"\nsigma = 0.1\n",
            &[
                "dispersion[0].field",
                "is a string in the base scenario, not a number",
            ][..],
        ),
        (
            "[[dispersion]]\nfield = \"controller.k_q\"\nkind = \"normal\"\nhalf_width = 0.1\n",
            &["dispersion[0].kind", "normal takes sigma"][..],
        ),
        (
            "[[dispersion]]\nfield = \"controller.k_q\"\nkind = \"uniform\"\nhalf_width = -1.0\n",
            &["dispersion[0].half_width", "must be positive"][..],
        ),
    ] {
        let file = write_campaign(
            dir.path(),
            &format!(
                "name = \"bad\"\nbase = \"{}\"\nruns = 3\nseed = 1\n\n{body}",
                base.display()
            ),
        );
        let out = dir.path().join("out");
        let st = lyra()
            .args([
                "campaign",
                file.to_str().unwrap(),
                "--out",
                out.to_str().unwrap(),
            ])
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&st.stderr);
        assert_eq!(st.status.code(), Some(2), "{err}");
        for n in needles {
            assert!(err.contains(n), "`{err}` lacks `{n}`");
        }
        assert!(!out.exists());
    }
}

/// Campaigns count violations per run: three dispersed runs of the uncertified slew that enters
/// its cone (`keepout_violation.toml`, flown with `allow_uncertified`) each report their
/// violation samples, and the report counts the runs that entered a zone; the certified
/// worked example reports none.
#[test]
fn campaigns_count_zone_violations_per_run() {
    let dir = tempfile::tempdir().unwrap();
    let scenarios = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios");
    for (base, entered) in [
        ("keepout_violation.toml", true),
        ("keepout_fig2_6.toml", false),
    ] {
        let file = write_campaign(
            dir.path(),
            &format!(
                "name = \"v\"\nbase = \"{}\"\nruns = 3\nseed = 2\n\n[[dispersion]]\nfield = \"controller.k_w\"\nkind = \"uniform\"\nhalf_width = 0.001\n",
                scenarios.join(base).display()
            ),
        );
        let spec = load(&file).unwrap();
        let (results, _) = run(&spec, 2, |_| {}).unwrap();
        for r in &results {
            let m = closed_loop(r);
            assert_eq!(m.zone_violation_samples > 0.0, entered, "{base}: {m:?}");
            assert_eq!(m.min_zone_margin_rad < 0.0, entered, "{base}: {m:?}");
        }
        let report = lyra::campaign::report(&spec, &rows(&results), 2, 1.0);
        assert_eq!(
            report["runs_with_zone_violations"],
            if entered { 3 } else { 0 }
        );
    }
}

/// A desaturation base (chapter 4) makes a campaign too, with its own metrics: each run keeps
/// the Sun inside its limit (the Sun-keeping turns guarantee it), and gives what `lyra run`
/// reports for the same drawn scenario, written out by hand.
#[test]
fn a_desaturation_campaign_has_its_own_metrics() {
    let dir = tempfile::tempdir().unwrap();
    let scenarios = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios");
    let base = std::fs::read_to_string(scenarios.join("desat_geo.toml")).unwrap();
    assert!(base.contains("duration = 5184000.0"));
    let base_file = dir.path().join("desat_short.toml");
    std::fs::write(
        &base_file,
        base.replace("duration = 5184000.0", "duration = 1728000.0"),
    )
    .unwrap();
    let file = write_campaign(
        dir.path(),
        &format!(
            "name = \"d\"\nbase = \"{}\"\nruns = 4\nseed = 3\n\n[[dispersion]]\nfield = \"wheels[0].momentum0\"\nkind = \"uniform\"\nhalf_width = 0.5\n",
            base_file.display()
        ),
    );
    let spec = load(&file).unwrap();
    assert_eq!(
        lyra::campaign::metric_names(&spec),
        &lyra::campaign::DESAT_METRICS
    );
    let (results, _) = run(&spec, 2, |_| {}).unwrap();
    let csv = runs_csv(&spec, &rows(&results));
    assert!(csv.starts_with("index,status,redraws,wheels[0].momentum0,final_k_norm,"));
    for r in &results {
        let Ok(lyra::campaign::RunMetrics::Desaturation(m)) = &r.outcome else {
            panic!("run {}: {:?}", r.index, r.outcome)
        };
        let h0 = r.values[0];
        assert!((h0 - 1.0).abs() <= 0.5 && h0 != 1.0);
        assert_eq!(m.sun_violation, 0.0);
        // The same drawn scenario through `lyra run`: summary.json writes each f64 in its
        // shortest exact form, and serde_json reads it back exactly (float_roundtrip).
        let drawn = base
            .replace("duration = 5184000.0", "duration = 1728000.0")
            .replacen("momentum0 = 1.0", &format!("momentum0 = {h0:?}"), 1);
        let one = dir.path().join(format!("run{}.toml", r.index));
        std::fs::write(&one, drawn).unwrap();
        let out = dir.path().join(format!("out{}", r.index));
        crate::cli_run::lyra_run_ok(&one, &out);
        let summary: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap())
                .unwrap();
        assert_eq!(summary["desaturation"]["final_k_norm"], m.final_k_norm);
        assert_eq!(summary["desaturation"]["final_h_norm"], m.final_h_norm);
    }
    let report = lyra::campaign::report(&spec, &rows(&results), 2, 1.0);
    assert_eq!(report["runs_with_sun_violations"], 0);
    assert!(report["runs_with_zone_violations"].is_null());
}

/// A campaign over estimated knowledge: each run's sensors draw their own noise (with nothing
/// dispersed, the runs' final pointing errors all differ), the sensor specifications disperse
/// like any number, and the runs are the same on 1 and 2 threads.
#[test]
fn an_estimated_campaign_draws_each_runs_sensor_noise() {
    let file =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/campaigns/peer_estimated_mc.toml");
    let mut spec = load(&file).unwrap();
    spec.runs = 6;
    let (one, _) = run(&spec, 1, |_| {}).unwrap();
    let (two, _) = run(&spec, 2, |_| {}).unwrap();
    assert_eq!(runs_csv(&spec, &rows(&one)), runs_csv(&spec, &rows(&two)));
    // With nothing dispersed, the runs differ by their sensors' noise alone.
    let mut plain = load(&file).unwrap();
    plain.runs = 6;
    plain.dispersions.clear();
    let (same_draws, _) = run(&plain, 2, |_| {}).unwrap();
    let finals: Vec<f64> = same_draws
        .iter()
        .map(|r| closed_loop(r).final_err_angle_rad)
        .collect();
    for (i, a) in finals.iter().enumerate() {
        // Knowledge-limited pointing: arcseconds, not the truth loop's nothing.
        assert!(*a > 1e-7 && *a < 1e-3, "run {i}: {a:e}");
        for b in &finals[i + 1..] {
            assert_ne!(a, b);
        }
    }
    let csv = runs_csv(&spec, &rows(&one));
    let header = csv.lines().next().unwrap();
    assert!(
        header.contains("star_tracker[0].noise_cross_arcsec"),
        "{header}"
    );
    let drawn: Vec<f64> = one.iter().map(|r| r.values[0]).collect();
    assert!(drawn.iter().all(|v| (3.0..=7.0).contains(v)), "{drawn:?}");
}

/// An estimated campaign reports each run's knowledge: on `leo_earth_trackers.toml` with the
/// first tracker's Earth exclusion α drawn from 20° ± 5°, a run's trackers are blinded for
/// ((α + ρ) + (20° + ρ))/360° of their epochs, ρ = asin(6378.137/7078.137) the Earth's disc
/// (each boresight in the orbit's plane, held inertial, through the one orbit the run flies),
/// each to within its four edges' sample (0.2 s) and the second the run falls short of the
/// period; the estimation error is arcseconds. Nadir passes each boresight once (the second's
/// at the orbit's end), so the least margin to a cone is the wider cone's `−(max(α, 20°) + ρ)`,
/// to within the 1e-3 rad nadir turns in that second. On the true state the four are NaN.
#[test]
fn an_estimated_campaign_reports_each_runs_knowledge() {
    let dir = tempfile::tempdir().unwrap();
    let base = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/leo_earth_trackers.toml");
    let file = write_campaign(
        dir.path(),
        &format!(
            "name = \"leo\"\nbase = {:?}\nruns = 4\nseed = 2\n\n[[dispersion]]\n\
             field = \"star_tracker[0].exclusions[0].half_angle_deg\"\nkind = \"uniform\"\n\
             half_width = 5.0\n",
            base.display().to_string()
        ),
    );
    let spec = load(&file).unwrap();
    let (results, _) = run(&spec, 2, |_| {}).unwrap();
    let rho = (6.378_137e6_f64 / 7.078_137e6).asin().to_degrees();
    let period =
        std::f64::consts::TAU * (7.078_137e6_f64.powi(3) / lyra_plant::env::MU_EARTH).sqrt();
    for r in &results {
        let m = closed_loop(r);
        let alpha = r.values[0];
        assert!((15.0..=25.0).contains(&alpha), "{alpha}");
        let expected = ((alpha + rho) + (20.0 + rho)) / 360.0;
        assert!(
            (m.tracker_blinded_fraction - expected).abs() < (4.0 * 0.2 + 1.0) / period,
            "run {}: {} against {expected}",
            r.index,
            m.tracker_blinded_fraction
        );
        assert!(
            m.max_est_err_rad > m.rms_est_err_rad && m.max_est_err_rad < 1e-3,
            "{m:?}"
        );
        let deepest = -(alpha.max(20.0) + rho).to_radians();
        assert!(
            (m.min_tracker_margin_rad - deepest).abs() < 2e-3,
            "run {}: {} against {deepest}",
            r.index,
            m.min_tracker_margin_rad
        );
    }
    let mut truth = load(&campaign_file()).unwrap();
    truth.runs = 2;
    let (results, _) = run(&truth, 2, |_| {}).unwrap();
    for r in &results {
        let m = closed_loop(r);
        assert!(m.max_est_err_rad.is_nan() && m.rms_est_err_rad.is_nan());
        assert!(m.tracker_blinded_fraction.is_nan() && m.min_tracker_margin_rad.is_nan());
    }
}

/// A non-physical inertia is refused with its typed cause kept as the error's source (what
/// the campaign classifies a draw by), not only as text.
#[test]
fn an_inertia_refusal_keeps_its_typed_cause() {
    let file =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/peer_basilisk.toml");
    let text = std::fs::read_to_string(file)
        .unwrap()
        .replace("inertia = [2.0, 3.0, 4.0]", "inertia = [1.0, 1.0, 3.0]");
    let Err(e) = lyra::scenario::Scenario::from_toml(&text, "peer", std::path::Path::new("."))
    else {
        panic!("a triangle-violating inertia was accepted");
    };
    assert_eq!(e.field, "spacecraft.inertia");
    let source = std::error::Error::source(&e).expect("a typed cause");
    assert!(
        matches!(
            source.downcast_ref::<lyra::error::Cause>(),
            Some(lyra::error::Cause::Inertia(
                lyra::controller::inertia::InertiaError::Triangle(..)
            ))
        ),
        "{source:?}"
    );
}

/// A Rapier wheel platform's non-physical inertia is an inertia refusal too, its typed cause
/// kept, so a campaign rejects (or redraws) such a draw as non-physical rather than refused.
#[test]
fn a_rapier_bodys_inertia_refusal_is_an_inertia() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios");
    let base = std::fs::read_to_string(dir.join("rapier_flexible.toml")).unwrap();
    let text = base.replacen(
        "platform_inertia = [0.05, 0.05, 0.05]",
        "platform_inertia = [0.05, 0.05, 0.2]",
        1,
    );
    assert_ne!(text, base);
    let Err(e) = lyra::scenario::Scenario::from_toml(&text, "flexible", &dir) else {
        panic!("a triangle-violating platform inertia was accepted");
    };
    assert_eq!(e.field, "rapier.mount.platform_inertia");
    let cause = e.cause.as_deref().expect("a typed cause");
    assert!(
        matches!(
            cause,
            lyra::error::Cause::Inertia(lyra::controller::inertia::InertiaError::Triangle(..))
        ),
        "{cause:?}"
    );
    assert!(cause.is_inertia());
}
