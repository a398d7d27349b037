//! Records streamed as the run goes: memory bounded whatever the duration, every row on disk,
//! the same bytes as a run held in memory, and plots that say which rows they draw.

use crate::cli_run::lyra_run_ok;
use lyra::recording::{RowSink, Stream};
use lyra::run::{load_text, simulate, KEPT_ROWS};
use lyra::scenario::Scenario;
use lyra::simulation::Simulation;
use lyra::Outputs;
use std::path::Path;

/// peer_basilisk for `duration` s, recording every sample (0.1 s).
fn peer_text(duration: f64) -> String {
    let file = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/peer_basilisk.toml");
    std::fs::read_to_string(file)
        .unwrap()
        .replace("duration = 3600.0", &format!("duration = {duration:.1}"))
        .replace("every = 10", "every = 1")
}

/// A sink that keeps a checksum of every value and counts the rows: no memory of its own.
#[derive(Default)]
struct Checksum {
    rows: u64,
    sum: f64,
    weighted: f64,
}

impl RowSink for Checksum {
    fn columns(&mut self, _: &[String]) -> bool {
        true
    }
    fn row(&mut self, values: &[f64]) -> bool {
        self.rows += 1;
        for (k, v) in values.iter().enumerate() {
            self.sum += v;
            self.weighted += v * (k + 1) as f64 * (self.rows % 97) as f64;
        }
        true
    }
}

/// A run of 200 001 samples streamed with room for 1000 rows: the recording's memory never
/// passes 1001 rows (its capacity is what was asked of the allocator), while the sink sees
/// every row, equal to those of the same run held whole in memory.
#[test]
fn a_streamed_run_holds_a_bounded_number_of_rows_and_writes_every_one() {
    let scenario = |text: &str| Scenario::from_toml(text, "peer", Path::new(".")).unwrap();
    let text = peer_text(20_000.0);
    let (whole, _) = Simulation::from_scenario(scenario(&text))
        .unwrap()
        .run(|_| {})
        .unwrap();
    let mut sink = Checksum::default();
    let run = Simulation::from_scenario(scenario(&text))
        .unwrap()
        .run_streaming(
            |_| {},
            Stream {
                sink: &mut sink,
                keep_rows: 1000,
            },
        );
    let rec = run.recording;
    let width = rec.columns.len();
    assert_eq!(whole.rows(), 200_001);
    assert_eq!(sink.rows, 200_001);
    assert_eq!(rec.recorded_rows, 200_001);
    assert!(
        rec.data.capacity() <= 1001 * width,
        "{} values allocated for rows of {width}",
        rec.data.capacity()
    );
    let mut expected = Checksum::default();
    for i in 0..whole.rows() {
        expected.row(whole.row(i));
    }
    assert_eq!((sink.sum, sink.weighted), (expected.sum, expected.weighted));
    // 200 001 rows into 1000: every 256th (782 rows) and the last.
    assert_eq!(rec.kept_every, 256);
    assert_eq!(rec.rows(), 200_000 / 256 + 2);
    assert_eq!(rec.row(1), whole.row(256));
    assert_eq!(rec.row(rec.rows() - 1), whole.row(200_000));
    assert_eq!(rec.figures.settle_1deg_s(), whole.figures.settle_1deg_s());
}

/// `lyra run` of a run with more rows than it keeps in memory: `timeseries.csv` has every
/// row, byte for byte the file a run held in memory writes; `summary.json` counts them and
/// says the plots draw every second one, and each plotted series is the CSV column at those
/// rows.
#[test]
fn lyra_run_streams_timeseries_csv_and_its_plots_say_which_rows_they_draw() {
    // Off the fourth row, so that the last row is one the plots keep only for being last.
    let samples = 2 * KEPT_ROWS as u64 + 101;
    let text = peer_text(samples as f64 * 0.1);
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("peer_long.toml");
    std::fs::write(&file, &text).unwrap();
    let streamed = dir.path().join("streamed");
    lyra_run_ok(&file, &streamed);
    let in_memory = dir.path().join("in_memory");
    let finished = simulate(load_text(&text, "peer_long", dir.path()).unwrap(), |_| {}).unwrap();
    finished.write(&in_memory).unwrap();
    let csv = std::fs::read(streamed.join("timeseries.csv")).unwrap();
    assert!(
        csv == std::fs::read(in_memory.join("timeseries.csv")).unwrap(),
        "the streamed file differs from the one written from memory"
    );
    let lines = csv.iter().filter(|b| **b == b'\n').count() as u64;
    assert_eq!(lines, samples + 2, "a header and every sample");
    let summary: serde_json::Value =
        serde_json::from_slice(&std::fs::read(streamed.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["records"]["rows"], samples + 1);
    // 2·KEPT_ROWS + 102 rows into KEPT_ROWS: every fourth.
    assert_eq!(summary["records"]["plotted_every"], 4);
    let memory: serde_json::Value =
        serde_json::from_slice(&std::fs::read(in_memory.join("summary.json")).unwrap()).unwrap();
    assert_eq!(memory["records"]["plotted_every"], 1);
    assert_eq!(summary["settle_1deg_s"], memory["settle_1deg_s"]);

    // The plots of the streamed run: each series is its CSV columns at rows 0, 4, 8, … and
    // the last.
    let columns = crate::common::csv_columns(&streamed.join("timeseries.csv"));
    let last = samples as usize;
    let mut plotted: Vec<usize> = (0..=last).step_by(4).collect();
    if plotted.last() != Some(&last) {
        plotted.push(last);
    }
    let mut sink = Checksum::default();
    let streamed_run = lyra::run::simulate_streaming(
        load_text(&text, "peer_long", dir.path()).unwrap(),
        lyra::run::DEFAULT_MAX_OUTPUT,
        None,
        Some(Stream {
            sink: &mut sink,
            keep_rows: KEPT_ROWS,
        }),
        |_| {},
    )
    .unwrap();
    let mut checked = 0;
    for chart in streamed_run.charts() {
        for series in &chart.series {
            let Some(source) = &series.source else {
                continue;
            };
            let (x, y) = (&columns[&source.x], &columns[&source.y]);
            let expected: Vec<(f64, f64)> = plotted
                .iter()
                .map(|&r| (x[r] * source.x_scale, y[r] * source.y_scale))
                .collect();
            assert!(
                series.points == expected,
                "{}: {} is not its columns at the plotted rows",
                chart.file,
                series.label
            );
            checked += 1;
        }
    }
    assert!(checked >= 10, "{checked} series checked");
}

/// `lyra run`'s peak resident memory (kB) on `text`, which must succeed: the
/// child's own figure, from wait4, whatever else the test process runs.
#[cfg(target_os = "linux")]
// wait4 reaps the child, which `Child::wait` cannot do with its usage.
#[allow(clippy::zombie_processes)]
fn peak_rss_kb(text: &str, dir: &Path, name: &str) -> i64 {
    let file = dir.join(format!("{name}.toml"));
    std::fs::write(&file, text).unwrap();
    let child = std::process::Command::new(env!("CARGO_BIN_EXE_lyra"))
        .args(["run", file.to_str().unwrap(), "--out"])
        .arg(dir.join(name))
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    let mut status = 0;
    // SAFETY: an all-zero rusage is a valid value; wait4 writes the child's status and usage
    // into the two locals and reaps the child, which std will not wait for again.
    let mut usage: libc::rusage = unsafe { std::mem::zeroed() };
    let pid = unsafe { libc::wait4(child.id() as i32, &mut status, 0, &mut usage) };
    assert_eq!(pid, child.id() as i32);
    assert!(libc::WIFEXITED(status) && libc::WEXITSTATUS(status) == 0);
    usage.ru_maxrss
}

/// Eight times the rows, the same memory: `lyra run` of peer_basilisk recording 70 000 and
/// 560 000 samples (30 columns) peaks within half of what holding the 490 000 rows more would
/// take, 490 000 × 30 × 8 bytes = 118 MB (the rest is the allocator's and the plots' slack).
#[cfg(target_os = "linux")]
#[test]
fn lyra_run_memory_does_not_grow_with_the_duration() {
    let dir = tempfile::tempdir().unwrap();
    let short = peak_rss_kb(&peer_text(7_000.0), dir.path(), "short");
    let long = peak_rss_kb(&peer_text(56_000.0), dir.path(), "long");
    let columns = 30;
    let held_more_kb = 490_000 * columns * 8 / 1024;
    println!("peak RSS: {short} kB for 70 001 rows, {long} kB for 560 001 (holding them: +{held_more_kb} kB)");
    assert!(
        long - short < held_more_kb / 2,
        "{short} kB → {long} kB: memory grows with the rows"
    );
}
