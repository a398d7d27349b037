//! Writing `timeseries.csv`: the peer scenario's hour as recorded (3601 rows of 30 values)
//! through [`lyra_writers::timeseries::write_row`], against the plain form its tests compare it
//! to, core's `{:e}` for each value, in the same run. `cargo bench --bench lyra -- timeseries`.

use criterion::{criterion_group, Criterion};
use lyra::simulation::Simulation;
use std::hint::black_box;
use std::io::Write;

fn core_fmt_row(out: &mut impl Write, values: &[f64]) -> std::io::Result<()> {
    for (k, v) in values.iter().enumerate() {
        if k > 0 {
            out.write_all(b",")?;
        }
        write!(out, "{v:e}")?;
    }
    out.write_all(b"\n")
}

fn rows(c: &mut Criterion) {
    let mut sim = Simulation::from_scenario(super::closed_loop::peer()).unwrap();
    let (recording, _) = sim.run(|_| {}).unwrap();
    let mut g = c.benchmark_group("timeseries");
    let mut bytes = Vec::with_capacity(1 << 22);
    g.bench_function("core_fmt", |b| {
        b.iter(|| {
            bytes.clear();
            for i in 0..recording.rows() {
                core_fmt_row(&mut bytes, recording.row(i)).unwrap();
            }
            black_box(bytes.len())
        })
    });
    g.bench_function("write_row", |b| {
        b.iter(|| {
            bytes.clear();
            for i in 0..recording.rows() {
                lyra_writers::timeseries::write_row(&mut bytes, recording.row(i)).unwrap();
            }
            black_box(bytes.len())
        })
    });
    g.finish();
}

criterion_group!(benches, rows);
