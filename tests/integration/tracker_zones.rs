//! A keep-out slew's star-tracker exclusions planned as keep-out zones of the slewed axis
//! (`lyra::scenario::tracker_zones`): the plan keeps the tracker out of its exclusion the
//! whole slew, so the knowledge bound counts it as working, and a slew that would be refused
//! with the tracker counted blinded is certified and flown.
//!
//! The case: the sec. 2.4.3 slew (`keepout_fig2_5`, 0.1 N·m wheels, gains chosen to certify),
//! one 5″ tracker 20° from the slewed axis, and a bright body at (1, 1, 0)/√2, beside the
//! path, with an exclusion of 15°. A gyro bias known to 20°/h only makes the blinded bound
//! large: over the 1200 s slew it grows to δ = 35°.

use lyra::control::Control;
use lyra::scenario::Scenario;
use lyra::simulation::Simulation;
use nalgebra::{Unit, Vector3};
use rayon::prelude::*;
use std::path::Path;

const FIG_2_5: &str = include_str!("../../scenarios/keepout_fig2_5.toml");
const BRIGHT: [f64; 3] = [
    std::f64::consts::FRAC_1_SQRT_2,
    std::f64::consts::FRAC_1_SQRT_2,
    0.0,
];

/// The slew with the tracker's `exclusions` line and seed `seed`.
fn scenario(seed: u64, exclusions: &str) -> String {
    let deg = std::f64::consts::PI / 180.0;
    FIG_2_5
        .replace(
            "duration = 4000.0",
            &format!("duration = 1200.0\nknowledge = \"estimated\"\nseed = {seed}"),
        )
        .replace("max_torque = 0.05", "max_torque = 0.1")
        .replace("k_r = 0.002", "k_r = \"auto\"")
        .replace("k_w = 0.2", "k_w = \"auto\"")
        + &format!(
            r#"
[[star_tracker]]
boresight = [{}, 0.0, {}]
noise_cross_arcsec = 5.0
noise_about_arcsec = 40.0
rate_hz = 5.0
latency_s = 0.05
{exclusions}
"#,
            (20.0 * deg).sin(),
            (20.0 * deg).cos()
        )
        + &crate::common::gyro_and_filter(10.0, 0.5, 20.0)
}

fn exclusion(half_angle_deg: f64) -> String {
    format!(
        "exclusions = [{{ direction = [{}, {}, {}], half_angle_deg = {half_angle_deg} }}]",
        BRIGHT[0], BRIGHT[1], BRIGHT[2]
    )
}

fn parse(text: &str) -> Result<Scenario, lyra::error::ScenarioError> {
    Scenario::from_toml(text, "tz.toml", Path::new("."))
}

/// The tracker's boresight (20° from the slewed axis) in inertial axes at each recorded row of
/// a flown slew, with the row's time.
fn boresight_path(s: Scenario) -> Vec<(f64, Vector3<f64>)> {
    let deg = std::f64::consts::PI / 180.0;
    let boresight = Unit::new_normalize(Vector3::new((20.0 * deg).sin(), 0.0, (20.0 * deg).cos()));
    let (rec, _) = Simulation::from_scenario(s).unwrap().run(|_| {}).unwrap();
    let t = rec.column("t").unwrap();
    let q: Vec<Vec<f64>> = ["q_w", "q_x", "q_y", "q_z"]
        .iter()
        .map(|c| rec.column(c).unwrap())
        .collect();
    (0..rec.rows())
        .map(|k| {
            let a =
                lyra_controller::Attitude::from_scalar_first([q[0][k], q[1][k], q[2][k], q[3][k]])
                    .unwrap();
            (t[k], a.to_inertial(&boresight))
        })
        .collect()
}

fn angle(a: &Vector3<f64>, b: &Vector3<f64>) -> f64 {
    a.cross(b).norm().atan2(a.dot(b))
}

/// The smallest angle from the tracker's boresight to the bright body over a flown slew, rad.
fn closest_approach(s: Scenario) -> f64 {
    let bright = Vector3::from(BRIGHT);
    boresight_path(s)
        .iter()
        .map(|(_, b)| angle(b, &bright))
        .fold(f64::MAX, f64::min)
}

#[test]
fn a_tracker_exclusion_beside_the_path_is_planned_as_a_zone_and_never_blinds_it() {
    let deg = std::f64::consts::PI / 180.0;
    // Unplanned, the slew's path (the same file with no exclusion) carries the boresight
    // within 15° of the bright body: a 15° exclusion would blind the tracker on the way.
    let unplanned = closest_approach(parse(&scenario(0, "")).unwrap());
    assert!(unplanned < 15.0 * deg, "{}", unplanned / deg);
    // Planned: the exclusion is a zone of the slewed axis, and the tracker counts as working.
    let s = parse(&scenario(0, &exclusion(15.0))).unwrap();
    let Control::Slew(slew) = &s.control else {
        panic!("a slew")
    };
    assert!(slew.user_zones.iter().any(|z| z.name == "st1_exclusion1"));
    let plan = slew.plan_summary();
    let derivation = plan.knowledge_bound_derivation.clone().expect("derived");
    assert_eq!(derivation.trackers_kept_clear, [0]);
    assert!(derivation.trackers_blinded.is_empty());
    // δ is the working tracker's: the start's 3√3 · 0.5° grown by the gyro until the first
    // sample arrives at 0.2 s.
    let bias_prior = 20.0 * deg / 3600.0;
    let expected =
        3.0 * (3.0 * crate::common::propagated_variance_with(0.5 * deg, bias_prior, 0.2)).sqrt();
    assert!((derivation.delta_rad - expected).abs() < 1e-9 * expected);
    assert!(plan.certificate.as_ref().unwrap().certified);
    let closest = closest_approach(parse(&scenario(0, &exclusion(15.0))).unwrap());
    assert!(closest > 15.0 * deg, "{}", closest / deg);
    // 200 seeds: the tracker is never blinded, and the true axis stays out of every zone.
    let runs: Vec<(u64, bool, f64)> = (0..200u64)
        .into_par_iter()
        .map(|seed| {
            let s = parse(&scenario(seed, &exclusion(15.0))).unwrap();
            let (_, stats) = Simulation::from_scenario(s).unwrap().run(|_| {}).unwrap();
            let slew = stats.slew.unwrap();
            let tracker_margin = slew
                .min_margin_rad
                .iter()
                .find(|(name, _)| name == "st1_exclusion1")
                .map(|(_, m)| *m)
                .unwrap();
            (
                stats.knowledge.unwrap().blinded_samples,
                slew.first_violation.is_some(),
                tracker_margin,
            )
        })
        .collect();
    let blinded: u64 = runs.iter().map(|r| r.0).sum();
    let entered = runs.iter().filter(|r| r.1).count();
    let margin = runs.iter().map(|r| r.2).fold(f64::MAX, f64::min);
    println!(
        "tracker exclusion planned: unplanned closest approach {:.2}°, planned {:.2}°; 200 seeds: {blinded} blinded samples, {entered} entered a zone, smallest true margin to the tracker's cone {:.2}°",
        unplanned / deg,
        closest / deg,
        margin / deg
    );
    assert_eq!(blinded, 0);
    assert_eq!(entered, 0);
    assert!(margin > 0.0);
}

/// The smallest angle from the tracker's boresight to the Moon's limb over a flown slew, rad.
fn closest_to_the_moon(s: Scenario, sight: &lyra_plant::env::moon::MoonSight) -> f64 {
    boresight_path(s)
        .iter()
        .map(|(t, b)| angle(b, &sight.direction(*t)) - sight.angular_radius(*t))
        .fold(f64::MAX, f64::min)
}

/// The Moon beside the path: on JD 2465083.72 (2037) the Moon, seen from the Earth's centre,
/// is 11° from the bright direction above. Unplanned, the slew carries the boresight within
/// c of its limb; an exclusion of c + 2° about the Moon is planned as a zone (centred on its
/// sight at mid-slew, grown by its turn and disc), the tracker counts as working, and the
/// flown slew, which now takes another way round, enters no zone and keeps the
/// boresight outside the exclusion: no sample is blinded.
#[test]
fn a_moon_exclusion_beside_the_path_is_planned_and_never_blinds_the_tracker() {
    use lyra_plant::env::moon::{MoonEphemeris, MoonSight};
    let deg = std::f64::consts::PI / 180.0;
    let epoch_jd = 2_465_083.718_75;
    let sight = MoonSight {
        moon: MoonEphemeris { epoch_jd },
        from: None,
    };
    let date = format!("\n[sun]\nkind = \"ephemeris\"\nepoch_jd = {epoch_jd}\n");
    let unplanned = closest_to_the_moon(parse(&(scenario(0, "") + &date)).unwrap(), &sight);
    let half = unplanned / deg + 2.0;
    let text = scenario(
        0,
        &format!("exclusions = [{{ body = \"moon\", half_angle_deg = {half} }}]"),
    ) + &date;
    let s = parse(&text).unwrap();
    let Control::Slew(slew) = &s.control else {
        panic!("a slew")
    };
    assert!(slew.user_zones.iter().any(|z| z.name == "st1_exclusion1"));
    let plan = slew.plan_summary();
    assert_eq!(
        plan.knowledge_bound_derivation.unwrap().trackers_kept_clear,
        [0]
    );
    assert!(plan.certificate.as_ref().unwrap().certified);
    let (_, stats) = Simulation::from_scenario(parse(&text).unwrap())
        .unwrap()
        .run(|_| {})
        .unwrap();
    let planned = closest_to_the_moon(parse(&text).unwrap(), &sight);
    println!(
        "Moon exclusion planned: unplanned, the boresight comes {:.2}° from the Moon's limb; the {half:.2}° exclusion planned, {:.2}°",
        unplanned / deg,
        planned / deg
    );
    assert_eq!(stats.knowledge.unwrap().blinded_samples, 0);
    assert!(stats.slew.unwrap().first_violation.is_none());
    assert!(planned > half * deg, "{}", planned / deg);
}

/// A tracker whose exclusions cannot all be planned (one of them covers nearly all the sky) is
/// counted blinded all the slew: δ then grows with the 20°/h bias as the filter's propagation
/// does, to its closed form at the slew's end, 13 times the planned tracker's.
#[test]
fn without_the_planned_zone_the_tracker_counts_blinded_and_the_bound_grows() {
    let deg = std::f64::consts::PI / 180.0;
    let both = format!(
        "exclusions = [{{ direction = [{}, {}, {}], half_angle_deg = 15.0 }}, {{ direction = [0.0, 0.0, -1.0], half_angle_deg = 179.0 }}]",
        BRIGHT[0], BRIGHT[1], BRIGHT[2]
    );
    let s = parse(&scenario(0, &both)).unwrap();
    let Control::Slew(slew) = &s.control else {
        panic!("a slew")
    };
    assert!(!slew.user_zones.iter().any(|z| z.name.starts_with("st1_")));
    let derivation = slew.plan_summary().knowledge_bound_derivation.unwrap();
    assert_eq!(derivation.trackers_blinded, [0]);
    let bias_prior = 20.0 * deg / 3600.0;
    let blinded =
        3.0 * (3.0 * crate::common::propagated_variance_with(0.5 * deg, bias_prior, 1200.0)).sqrt();
    assert!((derivation.delta_rad - blinded).abs() < 1e-9 * blinded);
    let planned =
        3.0 * (3.0 * crate::common::propagated_variance_with(0.5 * deg, bias_prior, 0.2)).sqrt();
    println!(
        "tracker counted blinded: δ = {:.2}° against {:.3}° with its exclusion planned",
        blinded / deg,
        planned / deg
    );
    assert!(blinded > 10.0 * planned);
}

/// An exclusion may name a keep-out zone: its direction is the zone's axis, turning with the
/// zone; an ellipse (no one direction) and an unknown name are refused by field.
#[test]
fn an_exclusion_naming_a_zone_takes_its_direction() {
    let named = scenario(
        0,
        r#"exclusions = [{ zone = "sun", half_angle_deg = 5.0 }]"#,
    );
    let s = parse(&named).unwrap();
    let tracker = &s.knowledge.as_ref().unwrap().trackers[0];
    let lyra_sim::sensors::Bright::Zone { direction, motion } = tracker.exclusions[0].direction
    else {
        panic!("a zone's direction")
    };
    assert_eq!(direction, Vector3::x());
    assert_eq!(motion, None);
    let unknown = scenario(
        0,
        r#"exclusions = [{ zone = "moon", half_angle_deg = 5.0 }]"#,
    );
    let e = parse(&unknown).err().unwrap();
    assert_eq!(e.field, "star_tracker[0].exclusions[0].zone", "{e}");
    assert!(e.to_string().contains("sun"), "{e}");
}
