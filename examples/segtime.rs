use lyra::runner::Simulation;
use lyra::scenario::Scenario;
fn main() {
    let s = Scenario::load(std::path::Path::new("/tmp/pb_long2.toml")).unwrap();
    let mut sim = Simulation::from_scenario(s).unwrap();
    let mut last = std::time::Instant::now();
    let mut lastf = 0.0;
    let mut out = vec![];
    sim.run(|f| { if f - lastf >= 0.0999 { let e = last.elapsed().as_secs_f64(); out.push((f, e / ((f - lastf) * 360000.0) * 1e6)); last = std::time::Instant::now(); lastf = f; } }).unwrap();
    for (f, us) in out { println!("{f:.2} {us:.3}"); }
}
