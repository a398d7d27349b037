//! A campaign's files from its runs: `runs.csv` (a line per run) and `report.json` (the
//! statistics), from plain rows, so that runs made here or on Dask workers give the same files.

use super::{metric_names, RunResult};
use crate::scenario::campaign::CampaignSpec;

/// A run as `runs.csv` holds it: what the files are written from, whether the runs were
/// made here or came back from Dask workers.
#[derive(Clone, Debug, PartialEq)]
pub struct Row {
    /// Index (0-based).
    pub index: usize,
    /// Redraws needed for a physical inertia.
    pub redraws: usize,
    /// The drawn values, per dispersion.
    pub values: Vec<f64>,
    /// The metrics in the order of the campaign's metric names ([`metric_names`]), or the
    /// reason the run was rejected.
    pub outcome: Result<Vec<f64>, String>,
}

impl From<&RunResult> for Row {
    fn from(r: &RunResult) -> Self {
        Row {
            index: r.index,
            redraws: r.redraws,
            values: r.values.clone(),
            outcome: match &r.outcome {
                Ok(m) => Ok(m.values()),
                Err(why) => Err(why.to_string()),
            },
        }
    }
}

/// The rows of `results`.
pub fn rows(results: &[RunResult]) -> Vec<Row> {
    results.iter().map(Row::from).collect()
}

/// Percentiles of the finite values (nearest rank), and the mean.
fn summary(values: &[f64]) -> serde_json::Value {
    let mut v: Vec<f64> = values.iter().copied().filter(|x| x.is_finite()).collect();
    v.sort_by(f64::total_cmp);
    if v.is_empty() {
        return serde_json::json!({"finite": 0});
    }
    let p = |q: f64| v[((q * (v.len() - 1) as f64).round() as usize).min(v.len() - 1)];
    serde_json::json!({
        "finite": v.len(),
        "min": v[0], "p5": p(0.05), "p50": p(0.5), "p95": p(0.95), "p99": p(0.99),
        "max": v[v.len() - 1],
        "mean": v.iter().sum::<f64>() / v.len() as f64,
    })
}

/// `runs.csv`'s header line: index, status, redraws, the dispersed fields, the metrics and
/// the reason.
pub fn runs_csv_header(spec: &CampaignSpec) -> String {
    let mut s = String::from("index,status,redraws");
    for d in &spec.dispersions {
        s.push(',');
        s.push_str(&d.field);
    }
    for m in metric_names(spec) {
        s.push(',');
        s.push_str(m);
    }
    s.push_str(",reason");
    s
}

/// One run's line of `runs.csv` (without the line end). Numbers are written in Rust's
/// shortest form that reads back to the same f64.
pub fn runs_csv_line(spec: &CampaignSpec, row: &Row) -> String {
    let mut s = format!(
        "{},{},{}",
        row.index,
        if row.outcome.is_ok() {
            "ok"
        } else {
            "rejected"
        },
        row.redraws
    );
    for v in &row.values {
        s.push_str(&format!(",{v:e}"));
    }
    match &row.outcome {
        Ok(metrics) => {
            for v in metrics {
                s.push_str(&format!(",{v:e}"));
            }
            s.push(',');
        }
        Err(why) => {
            s.push_str(&",".repeat(metric_names(spec).len()));
            s.push_str(&format!(",\"{}\"", why.replace('"', "'")));
        }
    }
    s
}

/// `runs.csv` text: the header and one line per row, in the rows' order.
pub fn runs_csv(spec: &CampaignSpec, rows: &[Row]) -> String {
    let mut s = runs_csv_header(spec);
    s.push('\n');
    for r in rows {
        s.push_str(&runs_csv_line(spec, r));
        s.push('\n');
    }
    s
}

/// The statistics report over the rows, run on `threads` threads in `wall_s` seconds.
pub fn report(spec: &CampaignSpec, rows: &[Row], threads: usize, wall_s: f64) -> serde_json::Value {
    let ok: Vec<&Vec<f64>> = rows
        .iter()
        .filter_map(|r| r.outcome.as_ref().ok())
        .collect();
    let names = metric_names(spec);
    let mut metrics = serde_json::Map::new();
    for (k, name) in names.iter().enumerate() {
        let v: Vec<f64> = ok.iter().filter_map(|m| m.get(k).copied()).collect();
        metrics.insert(name.to_string(), summary(&v));
    }
    // The runs that broke a guarantee: a keep-out zone entered, or the Sun past its limit.
    let broke = |metric: &str| {
        names.iter().position(|m| *m == metric).map(|k| {
            ok.iter()
                .filter(|m| m.get(k).is_some_and(|v| *v > 0.0))
                .count()
        })
    };
    serde_json::json!({
        "campaign": spec.name,
        "description": spec.description,
        "base": spec.base_path.display().to_string(),
        "runs": spec.runs,
        "seed": spec.seed,
        "ok": ok.len(),
        "rejected": rows.len() - ok.len(),
        "inertia_policy": spec.inertia_policy,
        "redraws": rows.iter().map(|r| r.redraws).sum::<usize>(),
        "runs_redrawn": rows.iter().filter(|r| r.redraws > 0).count(),
        "threads": threads,
        "wall_s": wall_s,
        "runs_per_s": rows.len() as f64 / wall_s.max(1e-12),
        "runs_with_zone_violations": broke("zone_violation_samples"),
        "runs_with_sun_violations": broke("sun_violation"),
        "metrics": metrics,
    })
}
