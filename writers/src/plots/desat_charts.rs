//! The line plots of a desaturation run (the kinds of Figs. 4.4–4.19), as [`LineChart`]s: total
//! momentum K (inertial components and norm), wheel momentum H (body components and norm), K
//! along and across the Sun, the Sun angle against θ_max, the external torques and the
//! attitude. Time in days.
//!
//! The Sun-angle plot starts where the Sun first comes within θ_max (the limit applies from
//! then on), with θ_max dashed under the trace; the start, where the run steers the Sun in from
//! wherever it began, has a panel of its own. The torques' log axis is floored at 1e-12 N·m, a
//! thousandth of the smallest torque the chapter's spacecraft feel.

use super::chart::{from_columns, limit, Axis, LineChart, Series};
use lyra_sim::recording::Recording;

const DAY: f64 = 86_400.0;
const DEG: f64 = 180.0 / std::f64::consts::PI;

/// Every line plot of a desaturation run, in the order they are drawn.
pub fn desaturation_charts(rec: &Recording, theta_max: f64) -> Vec<LineChart> {
    let t = rec.column("t").unwrap_or_default();
    let days = (
        t.first().copied().unwrap_or(0.0) / DAY,
        t.last().copied().unwrap_or(0.0) / DAY,
    );
    let col = |label: &str, name: &str, scale: f64| {
        from_columns(rec, label, ("t", 1.0 / DAY), (name, scale))
    };
    let chart = |file: &str, title: &str, y_label: &str, series: Vec<Series>, axis| LineChart {
        file: file.to_string(),
        title: title.to_string(),
        x_label: "t, days".to_string(),
        y_label: y_label.to_string(),
        series,
        axis,
        x_span: None,
        layered: false,
    };
    let mut charts = vec![
        chart(
            "total_momentum.png",
            "Total momentum K (inertial axes)",
            "N·m·s",
            vec![
                col("K_x", "k_x", 1.0),
                col("K_y", "k_y", 1.0),
                col("K_z", "k_z", 1.0),
                col("|K|", "k_norm", 1.0),
            ],
            Axis::Linear,
        ),
        chart(
            "wheel_momentum.png",
            "Wheel momentum H (body axes)",
            "N·m·s",
            vec![
                col("H_x", "h_x", 1.0),
                col("H_y", "h_y", 1.0),
                col("H_z", "h_z", 1.0),
                col("|H|", "h_norm", 1.0),
            ],
            Axis::Linear,
        ),
        chart(
            "momentum_sun.png",
            "K along the Sun and across it",
            "N·m·s",
            vec![col("(K, r_s)", "k_sun", 1.0), col("|K⊥|", "k_perp", 1.0)],
            Axis::Linear,
        ),
    ];
    let angle = rec.column("sun_angle").unwrap_or_default();
    // Within θ_max as the Sun watch counts it: to its tolerance.
    let limit_rad = theta_max + lyra_sim::desat::SUN_ANGLE_TOLERANCE;
    let entry = angle
        .iter()
        .position(|a| *a <= limit_rad)
        .map(|i| t[i] / DAY);
    let sun = |file: &str, title: &str, span: Option<(f64, f64)>| {
        let shown = span.unwrap_or(days);
        let mut c = chart(
            file,
            title,
            "deg",
            vec![
                limit("θ_max", theta_max * DEG, shown),
                col("Sun angle", "sun_angle", DEG),
            ],
            Axis::Linear,
        );
        c.x_span = span;
        c
    };
    match entry {
        Some(entry) if entry > days.0 => {
            charts.push(sun(
                "sun_angle.png",
                "Sun angle from the panels' mean normal, from its first entry within θ_max",
                Some((entry, days.1)),
            ));
            charts.push(sun(
                "sun_angle_start.png",
                "Sun angle from the panels' mean normal: the start, steered in",
                Some((days.0, days.0 + 2.0 * (entry - days.0))),
            ));
        }
        _ => charts.push(sun(
            "sun_angle.png",
            "Sun angle from the panels' mean normal",
            None,
        )),
    }
    charts.push(chart(
        "external_torque.png",
        "External torques (log; floored at 1e-12 N·m)",
        "N·m",
        vec![
            col("|M_srp|", "m_srp_norm", 1.0),
            col("|M_gg|", "m_gg_norm", 1.0),
        ],
        Axis::Log { floor: 1e-12 },
    ));
    charts.push(chart(
        "attitude.png",
        "Attitude quaternion (scalar first)",
        "",
        vec![
            col("q0", "q_w", 1.0),
            col("q1", "q_x", 1.0),
            col("q2", "q_y", 1.0),
            col("q3", "q_z", 1.0),
        ],
        Axis::Linear,
    ));
    charts
}
