//! The loop flown on estimated knowledge (`knowledge = "estimated"`): the controller acts on
//! the MEKF's output, fed by the star tracker and the gyro of `scenarios/peer_estimated.toml`.

use lyra::recording::Recording;
use lyra::scenario::Scenario;
use lyra::simulation::Simulation;
use lyra_controller::Attitude;
use lyra_sim::observe::tally::RunStats;
use std::path::Path;

const PEER: &str = include_str!("../../scenarios/peer_estimated.toml");

fn scenario(text: &str) -> Scenario {
    Scenario::from_toml(text, "peer_estimated.toml", Path::new("scenarios")).unwrap()
}

fn fly(text: &str) -> (Recording, RunStats) {
    Simulation::from_scenario(scenario(text))
        .unwrap()
        .run(|_| {})
        .unwrap()
}

fn refused(text: &str) -> lyra_sim::error::ScenarioError {
    match Scenario::from_toml(text, "peer_estimated.toml", Path::new("scenarios")) {
        Err(e) => e,
        Ok(_) => panic!("accepted"),
    }
}

/// A run depends on its seed alone: the same seed flies the same, to the bit, and another seed
/// flies otherwise.
#[test]
fn an_estimated_run_is_its_seed() {
    let short = PEER.replace("duration = 3600.0", "duration = 60.0");
    // Bit patterns: a tracker's columns are NaN before its first sample.
    let bits = |r: &Recording| r.data.iter().map(|v| v.to_bits()).collect::<Vec<_>>();
    let (a, _) = fly(&short);
    let (b, _) = fly(&short);
    assert_eq!(bits(&a), bits(&b));
    let (c, _) = fly(&short.replace("seed = 7", "seed = 8"));
    assert_eq!(a.columns, c.columns);
    assert_ne!(bits(&a), bits(&c));
}

/// The recorded estimate is the truth turned by the recorded estimation error
/// (`Λ̂ = Λ∘exp(−δθ)`), and each axis's error lies within 3σ of the filter's own covariance in
/// at least 99 % of the samples after the first tracker sample (99.73 % for a Gaussian).
#[test]
fn the_recorded_estimate_and_its_error_agree_and_are_consistent() {
    let (rec, stats) = fly(PEER);
    let col = |n: &str| rec.column(n).unwrap();
    let (t, valid) = (col("t"), col("st1_valid"));
    let q: Vec<Vec<f64>> = ["q_w", "q_x", "q_y", "q_z"].map(col).into();
    let qe: Vec<Vec<f64>> = ["q_est_w", "q_est_x", "q_est_y", "q_est_z"].map(col).into();
    let err: Vec<Vec<f64>> = ["est_err_x_rad", "est_err_y_rad", "est_err_z_rad"]
        .map(col)
        .into();
    let sigma: Vec<Vec<f64>> = ["est_sigma_x_rad", "est_sigma_y_rad", "est_sigma_z_rad"]
        .map(col)
        .into();
    // The first sample arrives at 0.2 s; every tenth control sample is recorded.
    let first = valid
        .iter()
        .position(|v| *v == 1.0)
        .expect("the tracker saw");
    assert_eq!(t[first], 1.0);
    let (mut within, mut counted) = (0, 0);
    for i in first..t.len() {
        let truth = Attitude::from_scalar_first([q[0][i], q[1][i], q[2][i], q[3][i]]).unwrap();
        let est = Attitude::from_scalar_first([qe[0][i], qe[1][i], qe[2][i], qe[3][i]]).unwrap();
        let e = nalgebra::Vector3::new(err[0][i], err[1][i], err[2][i]);
        let back = truth.compose(&Attitude::from_rotation_vector(&(-e)));
        assert!(back.relative_to(&est).angle() < 1e-12, "t = {}", t[i]);
        for axis in 0..3 {
            counted += 1;
            within += (err[axis][i].abs() <= 3.0 * sigma[axis][i]) as usize;
        }
    }
    let share = within as f64 / counted as f64;
    assert!(share >= 0.99, "{:.2} % within 3σ", 100.0 * share);
    let k = stats.knowledge.expect("knowledge figures");
    assert_eq!(k.seed, 7);
    // One tracker at 5 Hz for an hour: every sample but none refused.
    assert_eq!(k.tracker_samples, 18_000);
    assert_eq!((k.blinded_samples, k.refused_samples), (0, 0));
}

/// On an estimate the law drives the estimated error to zero, so the true pointing error
/// settles to the estimation error: at the end it is within 3σ of the filter's covariance,
/// and the summary's pointing error is the truth's (the recorded `err_angle` is the angle of
/// the law's error composed with the estimation error).
#[test]
fn the_loop_points_to_its_knowledge() {
    let (rec, stats) = fly(PEER);
    let last = rec.rows() - 1;
    let row = rec.row(last);
    let at = |n: &str| row[rec.columns.iter().position(|c| c == n).unwrap()];
    let sigma = (at("est_sigma_x_rad").powi(2)
        + at("est_sigma_y_rad").powi(2)
        + at("est_sigma_z_rad").powi(2))
    .sqrt();
    let truth = Attitude::from_scalar_first([at("q_w"), at("q_x"), at("q_y"), at("q_z")]).unwrap();
    // The reference is the identity: the true pointing error is the attitude's own angle.
    assert!((stats.final_err_angle_rad - truth.angle()).abs() < 1e-12);
    assert!(
        stats.final_err_angle_rad < 3.0 * sigma,
        "pointing {:e} rad against 3σ = {:e} rad",
        stats.final_err_angle_rad,
        3.0 * sigma
    );
    // Knowledge, not control, limits it: with the true state the same loop converges to
    // nothing measurable.
    let truth_run = PEER
        .replace("knowledge = \"estimated\"", "")
        .split("[[star_tracker]]")
        .next()
        .unwrap()
        .to_string()
        + "\n[output]\nevery = 10\n";
    let (_, ideal) = fly(&truth_run);
    println!(
        "peer_estimated: final pointing error {:.2e} rad estimated, {:.2e} rad on the true state",
        stats.final_err_angle_rad, ideal.final_err_angle_rad
    );
    assert!(ideal.final_err_angle_rad < 1e-3 * stats.final_err_angle_rad);
}

/// A tracker blinded for the whole run leaves the filter on the gyro alone: its attitude
/// variance grows as the open-loop MEKF's, `σθ0² + σ_v² t + σ_β0² t² + σ_u² t³/3` at rest, and
/// the valid flag is 0 at every sample. The covariance starts isotropic, which the body's turns
/// keep but for the cross terms between attitude and bias, which turn with the body: the body
/// turns by under 1° in all (the law takes it to where the estimate puts the reference, 0.5°
/// off at 1σ), a relative change of order θ²/2 < 1e-4.
#[test]
fn a_blinded_tracker_leaves_the_gyro_alone() {
    let blind = PEER
        .replace("duration = 3600.0", "duration = 600.0")
        .replace(
            "attitude = { axis = [1.0, 1.0, 1.0], angle_deg = 90.0 }",
            "attitude = { quaternion = [1.0, 0.0, 0.0, 0.0] }",
        )
        .replace(
            "latency_s = 0.05",
            "latency_s = 0.05\nexclusions = [{ direction = [0.0, 0.0, 1.0], half_angle_deg = 30.0 }]",
        );
    let (rec, stats) = fly(&blind);
    assert!(rec.column("st1_valid").unwrap().iter().all(|v| *v == 0.0));
    let k = stats.knowledge.unwrap();
    assert_eq!(k.tracker_samples, 0);
    assert_eq!(k.blinded_samples, 3000);
    let deg = std::f64::consts::PI / 180.0;
    let (s0, b0) = (0.5 * deg, 2.0 * deg / 3600.0);
    let (v, u) = (0.005 * deg / 60.0, 0.02 * deg / 3600.0 / 60.0);
    let t = rec.column("t").unwrap();
    let sigma = rec.column("est_sigma_x_rad").unwrap();
    for (t, s) in t.iter().zip(&sigma).filter(|(t, _)| **t > 0.0) {
        let expected = (s0 * s0 + v * v * t + b0 * b0 * t * t + u * u * t.powi(3) / 3.0).sqrt();
        assert!(
            (s / expected - 1.0).abs() < 1e-4,
            "t = {t}: {s:e} against {expected:e}"
        );
    }
}

#[test]
fn knowledge_keys_are_checked() {
    let e = refused(&PEER.replace("[gyro]", "[gyro_]"));
    assert!(e.message.contains("gyro"), "{e}");
    let e = refused(&PEER.replace("rate_hz = 10.0", "rate_hz = 7.0"));
    assert_eq!(e.field, "gyro.rate_hz");
    assert!(e.message.contains("whole multiple"), "{e}");
    let e = refused(&PEER.replace("knowledge = \"estimated\"", ""));
    assert_eq!(e.field, "star_tracker");
    let e = refused(&PEER.replace("noise_cross_arcsec = 5.0", "noise_cross_arcsec = -5.0"));
    assert_eq!(e.field, "star_tracker[0].noise_cross_arcsec");
    assert!(e.line.is_some());
    let e = refused(&PEER.replace("boresight = [0.0, 0.0, 1.0]", "boresight = [0.0, 0.0, 0.0]"));
    assert_eq!(e.field, "star_tracker[0].boresight");
    let e = refused(&PEER.replace("latency_s = 0.05", "latency_s = 7.0"));
    assert_eq!(e.field, "star_tracker[0].latency_s");
}

/// The peer scenario for 120 s held at the inertial reference (the tracker's boresight along
/// inertial z), its tracker with the one `exclusion`, and `section` appended.
fn held_inertial_excluding(exclusion: &str, section: &str) -> String {
    PEER.replace("duration = 3600.0", "duration = 120.0")
        .replace(
            "attitude = { axis = [1.0, 1.0, 1.0], angle_deg = 90.0 }",
            "attitude = { quaternion = [1.0, 0.0, 0.0, 0.0] }",
        )
        .replace(
            "latency_s = 0.05",
            &format!("latency_s = 0.05\nexclusions = [{exclusion}]"),
        )
        + "\n"
        + section
}

/// `exclusions = [{ body = "sun", .. }]` blinds the tracker while its boresight is within the
/// cone about the scenario's Sun: at ecliptic longitude 90° the Sun is at (0, cos ε, sin ε),
/// 90° − ε = 66.56° from the boresight held along inertial z, so a 70° cone blinds every
/// sample and a 60° one none. Without a `[sun]` section, for another body, and for a zone
/// (which only a keep-out slew has), the key is refused by field.
#[test]
fn the_sun_blinds_the_tracker_where_the_sun_model_puts_it() {
    let with_sun = |half: f64| {
        held_inertial_excluding(
            &format!("{{ body = \"sun\", half_angle_deg = {half} }}"),
            "[sun]\nkind = \"uniform\"\nlongitude_deg = 90.0\n",
        )
    };
    let (_, blinded) = fly(&with_sun(70.0));
    let k = blinded.knowledge.unwrap();
    assert_eq!((k.tracker_samples, k.blinded_samples), (0, 600));
    // A [sun] no exclusion reads is said to change nothing.
    let unread =
        with_sun(70.0).replace("exclusions = [{ body = \"sun\", half_angle_deg = 70 }]", "");
    let s = Scenario::from_toml(&unread, "peer_estimated.toml", Path::new("scenarios")).unwrap();
    assert!(s.notes.iter().any(|n| n.contains("[sun]")), "{:?}", s.notes);
    let (_, clear) = fly(&with_sun(60.0));
    let k = clear.knowledge.unwrap();
    assert_eq!(k.blinded_samples, 0);
    assert!(k.tracker_samples > 590);
    let no_sun = with_sun(70.0);
    let no_sun = &no_sun[..no_sun.find("\n[sun]").unwrap()];
    let e = refused(no_sun);
    assert_eq!(e.field, "star_tracker[0].exclusions[0].body");
    assert!(e.message.contains("[sun]"), "{e}");
    let e = refused(&with_sun(70.0).replace("body = \"sun\"", "body = \"pluto\""));
    assert_eq!(e.field, "star_tracker[0].exclusions[0].body");
    assert!(e.message.contains("\"moon\""), "{e}");
    let e = refused(&with_sun(70.0).replace("body = \"sun\"", "zone = \"sun\""));
    assert_eq!(e.field, "star_tracker[0].exclusions[0].zone");
    assert!(e.message.contains("keep-out slew"), "{e}");
}

/// `exclusions = [{ body = "earth", .. }]` blinds the tracker while its boresight is within the
/// exclusion's angle of the Earth's limb, seen from the scenario's `[orbit]`: on a circular
/// equatorial orbit of 7000 km nadir stays in the equator's plane, 90° from the boresight held
/// along inertial z, and the Earth's disc is asin(6378.137/7000) = 65.66° in radius, so a 30°
/// exclusion (95.66°) blinds every sample and a 20° one (85.66°) none. Without an `[orbit]`
/// the key is refused by field, and an `[orbit]` that neither a desaturation run nor an Earth
/// exclusion reads is refused by its name.
#[test]
fn the_earth_blinds_the_tracker_where_the_orbit_puts_it() {
    let disc = (6.378_137e6_f64 / 7.0e6).asin().to_degrees();
    assert!(20.0 + disc < 90.0 && 30.0 + disc > 90.0);
    let with_earth = |half: f64| {
        held_inertial_excluding(
            &format!("{{ body = \"earth\", half_angle_deg = {half} }}"),
            "[orbit]\nradius = 7.0e6\n",
        )
    };
    let (_, blinded) = fly(&with_earth(30.0));
    let k = blinded.knowledge.unwrap();
    assert_eq!((k.tracker_samples, k.blinded_samples), (0, 600));
    let (_, clear) = fly(&with_earth(20.0));
    let k = clear.knowledge.unwrap();
    assert_eq!(k.blinded_samples, 0);
    assert!(k.tracker_samples > 590);
    let no_orbit = with_earth(30.0);
    let no_orbit = &no_orbit[..no_orbit.find("\n[orbit]").unwrap()];
    let e = refused(no_orbit);
    assert_eq!(e.field, "star_tracker[0].exclusions[0].body");
    assert!(e.message.contains("[orbit]"), "{e}");
    let unread = with_earth(30.0).replace(
        "exclusions = [{ body = \"earth\", half_angle_deg = 30 }]",
        "",
    );
    let e = refused(&unread);
    assert_eq!(e.field, "orbit");
    assert!(e.message.contains("body = \"earth\""), "{e}");
    let e = refused(&with_earth(30.0).replace("body = \"earth\"", "body = \"pluto\""));
    assert!(e.message.contains("\"sun\", \"earth\" or \"moon\""), "{e}");
}

/// `exclusions = [{ body = "moon", .. }]` blinds the tracker while its boresight is within the
/// exclusion's angle of the Moon's limb, where the lunar ephemeris puts the Moon on the date of
/// `[sun]`. At the total lunar eclipse of 2022 November 8 (greatest at 10:59 UTC, γ = 0.2570
/// in the eclipse catalogue) the Moon is within asin(γ R⊕/r) < 0.25° of the anti-Sun direction
/// (r > 356 000 km), which lies θ from the boresight held along inertial z; the Moon's disc is
/// under 0.28°. So a cone reaching 0.6° short of θ blinds no sample and one reaching 0.6°
/// beyond it blinds every one (the two ephemerides' few arcminutes, and the Moon's 0.02° in
/// the 120 s, inside the margin). Without an ephemeris's date the key is refused by field; an
/// `[orbit]` is read (the Moon then seen from it), and the `[sun]` is read for its date.
#[test]
fn the_moon_blinds_the_tracker_where_the_eclipse_puts_it() {
    let epoch_jd = 2_459_891.5 + (10.0 + 59.0 / 60.0) / 24.0;
    let sun = lyra_plant::env::sun::SunModel::Ephemeris { epoch_jd };
    let theta = (-sun.direction(0.0).z).acos().to_degrees();
    let disc = (1.7374e6_f64 / 3.56e8).asin().to_degrees();
    let sun_section = format!("[sun]\nkind = \"ephemeris\"\nepoch_jd = {epoch_jd}\n");
    let with_moon = |half: f64, extra: &str| {
        held_inertial_excluding(
            &format!("{{ body = \"moon\", half_angle_deg = {half} }}"),
            &(sun_section.clone() + extra),
        )
    };
    let (_, clear) = fly(&with_moon(theta - 0.25 - 0.6, ""));
    let k = clear.knowledge.unwrap();
    assert_eq!(k.blinded_samples, 0);
    assert!(k.tracker_samples > 590);
    let text = with_moon(theta + 0.25 - disc + 0.6, "");
    let s = Scenario::from_toml(&text, "moon.toml", Path::new("scenarios")).unwrap();
    assert!(
        !s.notes.iter().any(|n| n.contains("[sun]")),
        "{:?}",
        s.notes
    );
    let (_, blinded) = fly(&text);
    let k = blinded.knowledge.unwrap();
    assert_eq!((k.tracker_samples, k.blinded_samples), (0, 600));
    // With an [orbit] the Moon is seen from it: the orbit is read, not refused as unread.
    let from_orbit = with_moon(theta + 0.25 - disc + 0.6, "[orbit]\nradius = 7.0e6\n");
    let s = Scenario::from_toml(&from_orbit, "moon.toml", Path::new("scenarios")).unwrap();
    let tracker = &s.knowledge.as_ref().unwrap().trackers[0];
    assert!(matches!(
        tracker.exclusions[0].direction,
        lyra_sim::sensors::Bright::Moon(sight) if sight.from.is_some()
    ));
    let uniform = with_moon(30.0, "").replace(
        "kind = \"ephemeris\"",
        "kind = \"uniform\"\nlongitude_deg = 90.0",
    );
    let uniform = uniform.replace(&format!("epoch_jd = {epoch_jd}\n"), "");
    let e = refused(&uniform);
    assert_eq!(e.field, "star_tracker[0].exclusions[0].body");
    assert!(e.message.contains("epoch_jd"), "{e}");
}

/// `scenarios/leo_earth_trackers.toml`: two trackers looking out of opposite sides of a 700 km
/// equatorial orbit's plane, each blinded within 20° of the Earth's limb. Held inertial, a
/// boresight in the plane is blind while nadir is within 20° + asin(R⊕/r) = 84.30° of it, so
/// (84.30°)/180° = 46.8 % of the samples are blinded over the orbit the run flies; the two
/// blind arcs, each under half the orbit, never meet, so some tracker is valid at every
/// recorded row; and the filter's error stays within its 3σ (99.73 % for a Gaussian) in at
/// least 99 % of them, through the gaps. Their Sun (45°) and Moon (25° from the limb)
/// exclusions blind no sample: at the December solstice the Sun is at λ = 270°, 90° from
/// inertial ±x, and moves 0.07° in the run; the Moon, 1.62 days after the new Moon of 2025
/// December 20 (01:43 UTC), is within 1.62 × 15.4° (its fastest motion, over the Sun's) of
/// the Sun's longitude and 5.3° of the ecliptic, so more than 90° − 25° − 5.3° − 1.2° (its
/// parallax and disc) = 58.5° from ±x; the boresights start 10° from ±x. So the blinded share
/// is the Earth's alone.
#[test]
fn the_leo_trackers_are_blinded_by_the_earth_in_turn() {
    let text = include_str!("../../scenarios/leo_earth_trackers.toml");
    let s = Scenario::from_toml(text, "leo_earth_trackers.toml", Path::new("scenarios")).unwrap();
    // Both trackers may be blinded and nothing plans them clear: the knowledge bound counts
    // neither, so there is no pointing bound, and the run says why. A third tracker with no
    // exclusion gives the filter a steady state and the bound.
    let k = s.knowledge.as_ref().unwrap();
    assert!(k.pointing.is_none());
    let why = "knowledge.pointing is not given: every star tracker has an exclusion";
    assert!(s.notes.iter().any(|n| n.starts_with(why)), "{:?}", s.notes);
    let third = text.replace(
        "[gyro]",
        "[[star_tracker]]\nboresight = [0.0, 0.0, 1.0]\nnoise_cross_arcsec = 5.0\nnoise_about_arcsec = 40.0\nrate_hz = 5.0\n\n[gyro]",
    );
    let with_third = Scenario::from_toml(&third, "leo3.toml", Path::new("scenarios")).unwrap();
    assert!(with_third.knowledge.as_ref().unwrap().pointing.is_some());
    assert!(!with_third.notes.iter().any(|n| n.starts_with(why)));
    use lyra_sim::sensors::Bright;
    for tracker in &s.knowledge.as_ref().unwrap().trackers {
        let e = &tracker.exclusions;
        assert!(matches!(
            (&e[0].direction, &e[1].direction, &e[2].direction),
            (Bright::Earth(_), Bright::Sun(_), Bright::Moon(m)) if m.from.is_some()
        ));
    }
    let (rec, stats) = Simulation::from_scenario(s).unwrap().run(|_| {}).unwrap();
    let r: f64 = 7.078_137e6;
    let period = std::f64::consts::TAU * (r.powi(3) / lyra_plant::env::MU_EARTH).sqrt();
    assert!((period - 5926.0).abs() < 1.0, "{period}");
    let expected = (20.0 + (6.378_137e6 / r).asin().to_degrees()) / 180.0;
    let k = stats.knowledge.unwrap();
    let blinded = k.blinded_samples as f64 / (k.blinded_samples + k.tracker_samples) as f64;
    println!("blinded {blinded:.5} of the samples, expected {expected:.5}");
    // Each of the four edges is found to within a sample (0.2 s), and the run is within a
    // second of the period.
    assert!((blinded - expected).abs() < 4.0 * 0.2 / period + 1.0 / period);
    let col = |name: &str| rec.column(name).unwrap();
    let (t, st1, st2) = (col("t"), col("st1_valid"), col("st2_valid"));
    // Each tracker's recorded margin to its nearest cone is negative on the derived share of
    // the rows (one a second), and never both at once.
    let (m1, m2) = (col("st1_margin_rad"), col("st2_margin_rad"));
    for m in [&m1, &m2] {
        let inside = m.iter().filter(|x| **x < 0.0).count() as f64 / m.len() as f64;
        assert!(
            (inside - expected).abs() < 5.0 / m.len() as f64,
            "{inside} {expected}"
        );
    }
    assert!(m1.iter().zip(&m2).all(|(a, b)| *a >= 0.0 || *b >= 0.0));
    let first = t.iter().position(|&t| t >= 1.0).unwrap();
    for i in first..t.len() {
        assert!(st1[i] + st2[i] >= 1.0, "no tracker valid at t = {}", t[i]);
    }
    let (mut within, mut rows) = (0, 0);
    for axis in ["x", "y", "z"] {
        let (err, sigma) = (
            col(&format!("est_err_{axis}_rad")),
            col(&format!("est_sigma_{axis}_rad")),
        );
        for i in first..t.len() {
            rows += 1;
            within += usize::from(err[i].abs() <= 3.0 * sigma[i]);
        }
    }
    assert!(
        within as f64 >= 0.99 * rows as f64,
        "{within} of {rows} within 3σ"
    );
}
