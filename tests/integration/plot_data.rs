//! Every line plot of a run, held to its data: each series' drawn points lie inside the plot's
//! frame, and a series that shows a recording column is exactly that column of the
//! `timeseries.csv` written beside it (scaled as its axis says), at every row inside the
//! plot's span. Covers the three-axis, estimated (with friction, and with two trackers the
//! Earth blinds in turn), keep-out, route and desaturation plots.

use lyra::run::{load_file, simulate};
use lyra::Outputs;
use std::path::Path;

#[test]
fn every_plotted_series_is_its_csv_column_and_lies_inside_its_frame() {
    let dir = tempfile::tempdir().unwrap();
    let scenarios = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios");
    let mut series_checked = 0;
    for name in [
        "peer_basilisk",
        "peer_estimated",
        "leo_earth_trackers",
        "keepout_fig2_4",
        "route_l3000",
        "desat_geo",
    ] {
        let finished = simulate(
            load_file(&scenarios.join(format!("{name}.toml"))).unwrap(),
            |_| {},
        )
        .unwrap();
        let out = dir.path().join(name);
        finished.write(&out).unwrap();
        let csv = crate::common::csv_columns(&out.join("timeseries.csv"));
        for chart in finished.charts() {
            let Some(frame) = chart.frame() else {
                panic!("{name}/{}: nothing to draw", chart.file);
            };
            assert!(
                out.join(&chart.file).exists(),
                "{name}/{} not written",
                chart.file
            );
            let (x, y) = (frame.x, frame.y);
            for (s, points) in chart.series.iter().zip(&frame.series) {
                for (px, py) in points {
                    assert!(
                        (x.0..=x.1).contains(px) && (y.0..=y.1).contains(py),
                        "{name}/{}: {} has ({px}, {py}) outside the frame {x:?} × {y:?}",
                        chart.file,
                        s.label
                    );
                }
                let Some(source) = &s.source else { continue };
                let (cx, cy) = (&csv[&source.x], &csv[&source.y]);
                let inside = |v: f64| chart.x_span.is_none_or(|(a, b)| (a..=b).contains(&v));
                let expected: Vec<(f64, f64)> = cx
                    .iter()
                    .zip(cy)
                    .map(|(a, b)| (a * source.x_scale, b * source.y_scale))
                    .filter(|(a, _)| a.is_finite() && inside(*a))
                    .filter_map(|(a, b)| Some((a, chart.shown(b)?)))
                    .collect();
                assert!(
                    !expected.is_empty(),
                    "{name}/{}: {} is empty",
                    chart.file,
                    s.label
                );
                assert_eq!(
                    points, &expected,
                    "{name}/{}: {} is not column {} of the CSV",
                    chart.file, s.label, source.y
                );
                series_checked += 1;
            }
            // The frame fits the data: no more than the 5 % pad beyond the drawn points on a
            // linear axis, no more than a decade on a log one; and a limit line is drawn only
            // where the data come within a tenth of it, so it cannot flatten them.
            let data = || {
                chart
                    .series
                    .iter()
                    .zip(&frame.series)
                    .filter(|(s, _)| !s.limit)
                    .flat_map(|(_, p)| p.iter().map(|p| p.1))
            };
            let all = frame.series.iter().flatten().map(|p| p.1);
            let (lo, hi) = all.fold((f64::MAX, f64::MIN), |(a, b), v| (a.min(v), b.max(v)));
            let slack = match chart.axis {
                lyra::plots::Axis::Linear => 0.051 * (y.1 - y.0),
                lyra::plots::Axis::Log { .. } => 1.0,
            };
            assert!(
                lo - y.0 <= slack && y.1 - hi <= slack,
                "{name}/{}: the frame {y:?} is loose around the data's {lo}..{hi}",
                chart.file
            );
            let reach = data().map(f64::abs).fold(0.0, f64::max);
            for s in chart.series.iter().filter(|s| s.limit) {
                let level = s.points[0].1.abs();
                assert!(
                    reach >= 0.1 * level,
                    "{name}/{}: limit {level} drawn over data reaching {reach}",
                    chart.file
                );
            }
        }
    }
    println!("{series_checked} series checked against the CSV");
    assert!(series_checked >= 60, "{series_checked}");
}
