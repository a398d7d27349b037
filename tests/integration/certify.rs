//! The keep-out certificate (controller `keepout::plan::certify`) against the sampled,
//! saturating loop: each condition in both directions (a case just inside the bound flies
//! without entering a zone, a case well outside it enters one), the refusal and its
//! `allow_uncertified` exception, the escape from the antipode, and merging that never refuses
//! a feasible input.

use lyra::observe::tally::RunStats;
use lyra::scenario::Scenario;
use lyra::simulation::Simulation;
use lyra_controller::keepout::plan::{Certificate, Failure};
use std::path::Path;

/// One slew of the worked example's spacecraft (J = diag(2, 3, 4), k_r = 0.002, k_ω = 0.2)
/// toward +z past one cone about +x.
#[derive(Clone)]
struct Slew {
    /// Per-wheel torque limit (and the array's), N·m.
    wheel_torque: f64,
    control_period: f64,
    /// The start direction (θ, φ) of the body z axis, deg.
    start_polar_deg: [f64; 2],
    w_deg_s: [f64; 3],
    /// The `[[keepout.zones]]` tables.
    zones: String,
    duration: f64,
    allow_uncertified: bool,
    /// The saddle and antipode escape M_add.
    escape: bool,
    /// `[controller] delay_s`.
    delay_s: f64,
}

/// A cone zone's table.
fn cone(name: &str, axis: [f64; 3], alpha_deg: f64, beta_deg: f64) -> String {
    format!(
        "[[keepout.zones]]\nname = \"{name}\"\nkind = \"cone\"\naxis = {axis:?}\nhalf_angle_deg = {alpha_deg}\ninfluence_deg = {beta_deg}\n"
    )
}

impl Slew {
    fn new(start_polar_deg: [f64; 2]) -> Self {
        Self {
            wheel_torque: 0.05,
            control_period: 0.1,
            start_polar_deg,
            w_deg_s: [0.0; 3],
            zones: cone("cone", [1.0, 0.0, 0.0], 20.0, 30.0),
            duration: 600.0,
            allow_uncertified: false,
            escape: true,
            delay_s: 0.0,
        }
    }

    fn toml(&self) -> String {
        let wheel = |axis: &str| {
            format!(
                "[[wheels]]\naxis = {axis}\naxial_inertia = 0.0796\nmax_torque = {}\nmax_momentum = 5.0\n",
                self.wheel_torque
            )
        };
        format!(
            r#"name = "certify"
duration = {duration}
control_period = {period}

[spacecraft]
inertia = [2.0, 3.0, 4.0]

{wx}
{wy}
{wz}
[actuator]
max_torque = {torque}

[controller]
law = "keepout"
k_r = 0.002
k_w = 0.2
delay_s = {delay}

[reference]
kind = "pointing"
body_axis = [0.0, 0.0, 1.0]
target = [0.0, 0.0, 1.0]

[keepout]
allow_uncertified = {allow}
escape = {escape}

{zones}
[initial]
attitude = {{ points_to_polar_deg = [{theta}, {phi}] }}
w_deg_s = [{w0}, {w1}, {w2}]

[integrator]
kind = "rk4"
dt = {dt}

[output]
every = 1000
"#,
            duration = self.duration,
            period = self.control_period,
            // RK4 at no more than 0.05 s, in whole steps per period.
            dt = self.control_period / (self.control_period / 0.05).ceil(),
            wx = wheel("[1.0, 0.0, 0.0]"),
            wy = wheel("[0.0, 1.0, 0.0]"),
            wz = wheel("[0.0, 0.0, 1.0]"),
            torque = self.wheel_torque,
            allow = self.allow_uncertified,
            escape = self.escape,
            delay = self.delay_s,
            zones = self.zones,
            theta = self.start_polar_deg[0],
            phi = self.start_polar_deg[1],
            w0 = self.w_deg_s[0],
            w1 = self.w_deg_s[1],
            w2 = self.w_deg_s[2],
        )
    }

    fn scenario(&self) -> Result<Scenario, String> {
        Scenario::from_toml(&self.toml(), "certify.toml", Path::new(".")).map_err(|e| e.to_string())
    }

    /// The certificate, planned with `allow_uncertified` so that a failing one is returned too.
    fn certificate(&self) -> Certificate {
        let s = Slew {
            allow_uncertified: true,
            ..self.clone()
        }
        .scenario()
        .unwrap();
        match &s.control {
            lyra::control::Control::Slew(slew) => slew.report.certificate.clone().unwrap(),
            _ => unreachable!("a keep-out scenario plans a slew"),
        }
    }

    fn fly(&self) -> RunStats {
        let s = Slew {
            allow_uncertified: true,
            ..self.clone()
        }
        .scenario()
        .unwrap();
        Simulation::from_scenario(s).unwrap().run(|_| {}).unwrap().1
    }
}

/// The zone margin's least value over every integration step, rad.
fn least_margin(stats: &RunStats) -> f64 {
    stats.slew.as_ref().unwrap().min_margin_rad[0].1
}

fn entered(stats: &RunStats) -> bool {
    stats.slew.as_ref().unwrap().first_violation.is_some()
}

/// Polar angle of a start `delta_deg` outside the cone on the far side from the target (the
/// cone's axis is 90° from +z, so its far edge is at θ = 90° + α).
fn far_side(alpha_deg: f64, delta_deg: f64) -> [f64; 2] {
    [90.0 + alpha_deg + delta_deg, 0.0]
}

/// Condition 1, torque. A start 5° outside the cone on the near side, turning toward it at
/// 1°/s: with wheels 5 % above the certificate's torque bound the slew certifies and stays out;
/// with wheels at a twentieth of it the law saturates while braking and the axis enters.
#[test]
fn torque_condition_holds_just_inside_and_fails_well_outside() {
    let mut slew = Slew::new([65.0, 0.0]);
    // Body z starts in the x–z plane; a body rate about y turns it toward +x, the cone.
    slew.w_deg_s = [0.0, 1.0, 0.0];
    slew.duration = 300.0;
    let c = slew.certificate();
    slew.control_period = (0.9 * c.period_max).min(0.1);
    slew.wheel_torque = 1.05 * c.torque_demand;
    let inside = slew.certificate();
    assert!(inside.holds(), "{:?}", inside.failures);
    let flown = slew.fly();
    assert!(!entered(&flown), "margin {}", least_margin(&flown));

    slew.wheel_torque = c.torque_demand / 20.0;
    let outside = slew.certificate();
    assert!(
        outside
            .failures
            .iter()
            .any(|f| matches!(f, Failure::Torque { .. })),
        "{:?}",
        outside.failures
    );
    let flown = slew.fly();
    assert!(entered(&flown), "margin {}", least_margin(&flown));
}

/// Condition 3, hold. A start at rest 0.3° outside, on the far side, where the planner narrows
/// the ring to the start, with wheels twice the torque bound: a period 0.9 of the rules'
/// longest flies clean; a 2 s period lets the axis cross the ring between samples and enter.
/// (Here the stiffness rule asks for under a millisecond while entry starts between 1 and 2 s:
/// it is far from tight for a ring the axis crosses once.)
#[test]
fn hold_condition_holds_just_inside_and_fails_well_outside() {
    let mut slew = Slew::new(far_side(20.0, 0.3));
    slew.duration = 300.0;
    let c = slew.certificate();
    slew.wheel_torque = 2.0 * c.torque_demand;
    slew.control_period = 0.9 * c.period_max;
    let inside = slew.certificate();
    assert!(inside.holds(), "{:?}", inside.failures);
    assert!(!entered(&slew.fly()));

    slew.control_period = 2.0;
    let outside = slew.certificate();
    assert!(
        outside
            .failures
            .iter()
            .any(|f| matches!(f, Failure::Hold { .. })),
        "{:?}",
        outside.failures
    );
    assert!(entered(&slew.fly()));
}

/// Conditions 2–4 with a command delay d take the age of the state a command acts on
/// (certify's module docs, "Delay"): the hold test's start, its period half the longest the
/// delay-free rules allow. A delay of a fifth of that longest keeps both hold rules
/// (T + d ≤ 0.7 and T + 2d ≤ 0.9 of it), lowers the longest period by d or 2d, and flies clean;
/// a 2 s delay is refused by the hold rule, which names the delay, and flown anyway the axis
/// enters: the command that turns it arrives after it is through the ring.
#[test]
fn a_command_delay_is_certified_by_the_age_of_the_state_the_wheels_act_on() {
    let mut slew = Slew::new(far_side(20.0, 0.3));
    slew.duration = 300.0;
    slew.wheel_torque = 2.0 * slew.certificate().torque_demand;
    let longest = slew.certificate().period_max;
    slew.control_period = 0.5 * longest;
    slew.delay_s = 0.2 * longest;
    let inside = slew.certificate();
    assert!(inside.holds(), "{:?}", inside.failures);
    let d = slew.delay_s;
    assert!(
        inside.period_max >= longest - 2.0 * d - 1e-15 * longest
            && inside.period_max <= longest - d + 1e-15 * longest,
        "longest period {longest:e} s without the delay, {:e} s with {d:e} s",
        inside.period_max
    );
    assert!(!entered(&slew.fly()));

    slew.delay_s = 2.0;
    let outside = slew.certificate();
    let hold = outside
        .failures
        .iter()
        .find(|f| matches!(f, Failure::Hold { delay, .. } if *delay == 2.0))
        .unwrap_or_else(|| panic!("{:?}", outside.failures));
    assert!(hold.to_string().contains("delay"), "{hold}");
    let refused = slew.scenario().err().unwrap();
    assert!(
        refused.contains("hold") && refused.contains("delay"),
        "{refused}"
    );
    assert!(entered(&slew.fly()));
}

/// Condition 4, stopping, which no law can beat: 3°/s straight at the cone from 2° outside it,
/// with 0.005 N·m wheels. Braking needs at least ψ0²/(2 a_max) ≈ 4.5° (module docs), so the
/// certificate refuses it and, flown anyway, the axis enters. (The torque test's start, 5°
/// out at 1°/s, passes this condition and flies clean with wheels that pass the others.)
#[test]
fn stopping_condition_refuses_an_approach_no_wheels_can_stop() {
    let mut slew = Slew::new([90.0 - 20.0 - 2.0, 0.0]);
    slew.wheel_torque = 0.005;
    // At (θ = 68°, φ = 0) body z is turned about y; a body rate about y turns it toward +x.
    slew.w_deg_s = [0.0, 3.0, 0.0];
    let c = slew.certificate();
    let stop = c
        .failures
        .iter()
        .find_map(|f| match f {
            Failure::Stopping {
                need, clearance, ..
            } => Some((*need, *clearance)),
            _ => None,
        })
        .unwrap_or_else(|| panic!("{:?}", c.failures));
    assert!(stop.0 > stop.1, "{stop:?}");
    let refused = slew.scenario().err().unwrap();
    assert!(refused.contains("stopping"), "{refused}");
    assert!(entered(&slew.fly()));
}

/// Condition 4 with a command delay: no command acts before the first arrives, so n first
/// closes ψ0 d. The torque test's start (5° outside at 1°/s toward the cone), which passes the
/// stopping condition without a delay, needs more than its 5° with a 6 s delay (6° coasting
/// alone): refused, and flown anyway the axis enters.
#[test]
fn a_command_delay_adds_the_coasting_before_the_first_command_to_the_stopping_need() {
    let mut slew = Slew::new([65.0, 0.0]);
    slew.w_deg_s = [0.0, 1.0, 0.0];
    slew.duration = 300.0;
    let is_stopping = |c: &Certificate| {
        c.failures.iter().find_map(|f| match f {
            Failure::Stopping { need, .. } => Some(*need),
            _ => None,
        })
    };
    assert_eq!(is_stopping(&slew.certificate()), None);
    slew.delay_s = 6.0;
    let need = is_stopping(&slew.certificate()).expect("refused for stopping");
    assert!(need > 6f64.to_radians(), "need {}°", need.to_degrees());
    assert!(entered(&slew.fly()));
}

/// Refusal: an uncertified slew is a scenario error naming the condition, its figures and what
/// would help; `allow_uncertified = true` flies it with the reasons among the warnings.
#[test]
fn an_uncertified_slew_is_refused_unless_allowed() {
    let mut slew = Slew::new(far_side(20.0, 0.5));
    let e = slew.scenario().err().unwrap();
    for needle in [
        "keepout",
        "cannot be certified",
        "torque: the law can ask for",
        "N·m",
        "stronger wheels",
        "allow_uncertified",
    ] {
        assert!(e.contains(needle), "`{e}` lacks `{needle}`");
    }
    slew.allow_uncertified = true;
    let s = slew.scenario().unwrap();
    let lyra::control::Control::Slew(planned) = &s.control else {
        unreachable!()
    };
    assert!(planned
        .report
        .warnings
        .iter()
        .any(|w| w.starts_with("not certified (allow_uncertified): torque")));
}

/// The issue's first hard case, shipped as `keepout_violation.toml`, is refused for its torque
/// demand (several N·m against 0.05: the ring is narrowed to the start's 0.03°) and its hold
/// unless allowed.
#[test]
fn the_first_hard_case_is_refused_for_its_torque() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/keepout_violation.toml");
    let text = std::fs::read_to_string(&path)
        .unwrap()
        .replace("allow_uncertified = true", "allow_uncertified = false");
    let e = Scenario::from_toml(&text, "keepout_violation.toml", Path::new("."))
        .err()
        .unwrap()
        .to_string();
    assert!(e.contains("torque: the law can ask for"), "{e}");
    assert!(
        e.contains("hold: the ring of `cone` needs a control period"),
        "{e}"
    );
}

/// The antipode: the law alone asks for no torque at `n = −n_ref`. The antipode escape turns
/// the axis off it, with no zone and with a cone 80° from the start, and the slew converges
/// without entering the cone.
#[test]
fn a_start_at_the_antipode_escapes_and_converges() {
    for zones in [
        String::new(),
        cone("cone", [0.9848, 0.0, -0.1736], 5.0, 15.0),
    ] {
        let mut slew = Slew::new([180.0, 0.0]);
        slew.duration = 3000.0;
        slew.zones = zones.clone();
        let stats = slew.fly();
        let s = stats.slew.as_ref().unwrap();
        assert!(s.first_violation.is_none(), "{zones}");
        assert!(s.converged_0p1deg_s.is_some(), "{zones}: no convergence");
    }
}

/// Merging never refuses a feasible input. Two cones (α = 10°, β = 35°) 60° apart, each 33.2°
/// from the target, merge into an ellipse with foci 60° apart and A = 80°, whose interior holds
/// the target (θ1 + θ2 = 66.4° < 80°) although it is 23.2° clear of each cone. The planner
/// falls back to the unmerged zones with their rings narrowed apart (0.9 of the 40° of room
/// left between the cones, split in proportion: 18° each), says so, and the slew flies clean.
#[test]
fn a_target_inside_a_merged_zone_is_planned_unmerged() {
    let mut slew = Slew::new([150.0, 180.0]);
    slew.duration = 3000.0;
    slew.wheel_torque = 0.5;
    slew.zones = cone("east", [0.2227, 0.5, 0.8369], 10.0, 35.0)
        + "\n"
        + &cone("west", [0.2227, -0.5, 0.8369], 10.0, 35.0);
    let s = slew.scenario().unwrap();
    let lyra::control::Control::Slew(planned) = &s.control else {
        unreachable!()
    };
    let w = &planned.report.warnings;
    assert!(w[0].contains("planned unmerged"), "{w:?}");
    assert!(
        w[1].contains("`east` was narrowed from 25.00° to 18.00°"),
        "{w:?}"
    );
    assert!(planned.report.merged.is_empty());
    let stats = slew.fly();
    assert!(!entered(&stats));
    assert!(stats.slew.unwrap().converged_0p1deg_s.is_some());
}

/// The issue's other merging case: a start 4° outside each of three cones (α = 10°, β = 20°,
/// axes 14° from the start and 24.2° from each other) lies inside their merged zone. Planned
/// unmerged with the rings narrowed apart (to 0.9 × 4.2°/2 = 1.88°), the start is outside
/// every ring; the narrow rings are stiff, so the certificate asks for a short control period
/// (5 ms), and the slew leaves the pocket between the cones without entering one.
#[test]
fn a_start_between_three_cones_is_planned_unmerged() {
    let mut slew = Slew::new([120.0, 0.0]);
    slew.duration = 1500.0;
    slew.wheel_torque = 0.5;
    slew.control_period = 0.005;
    slew.zones = [
        [0.8403, -0.24192, -0.48515],
        [0.73555, 0.12096, -0.66659],
        [0.94506, 0.12096, -0.30371],
    ]
    .iter()
    .enumerate()
    .map(|(k, axis)| cone(&format!("c{k}"), *axis, 10.0, 20.0))
    .collect::<Vec<_>>()
    .join("\n");
    let s = slew.scenario().unwrap();
    let lyra::control::Control::Slew(planned) = &s.control else {
        unreachable!()
    };
    assert!(
        planned.report.warnings[0].contains("planned unmerged"),
        "{:?}",
        planned.report.warnings
    );
    let stats = slew.fly();
    assert!(!entered(&stats), "margin {}", least_margin(&stats));
    assert!(stats.slew.unwrap().converged_0p1deg_s.is_some());
}
