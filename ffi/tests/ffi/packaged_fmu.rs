//! The packaged FMUs (`cargo xtask fmu`, which the test command runs first), loaded as an FMI
//! host loads them: the archive's model description is the one the tables generate, and the
//! shared library, opened with dlopen and driven through its C symbols, closes the loop exactly
//! as `lyra run scenarios/fmu_loop.toml` does.

use libloading::{Library, Symbol};
use lyra_ffi::fmi2::description::model_description;
use lyra_ffi::fmi2::types::*;
use lyra_ffi::fmi2::Fmu;
use lyra_ffi::variables::index;
use std::ffi::CString;
use std::io::Read;
use std::path::{Path, PathBuf};

fn fmu_path(fmu: Fmu) -> PathBuf {
    let p = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../target/fmu")
        .join(format!("{}.fmu", fmu.model_identifier()));
    assert!(
        p.exists(),
        "{} is missing: run `cargo xtask fmu` first",
        p.display()
    );
    p
}

fn read_entry(fmu: Fmu, name: &str) -> Vec<u8> {
    let mut z = zip::ZipArchive::new(std::fs::File::open(fmu_path(fmu)).unwrap()).unwrap();
    let mut f = z.by_name(name).unwrap();
    let mut out = Vec::new();
    f.read_to_end(&mut out).unwrap();
    out
}

#[test]
fn packaged_model_descriptions_match_the_variable_tables() {
    for fmu in Fmu::ALL {
        let xml = String::from_utf8(read_entry(fmu, "modelDescription.xml")).unwrap();
        assert_eq!(
            xml,
            model_description(fmu),
            "{}: stale .fmu, run `cargo xtask fmu`",
            fmu.model_identifier()
        );
        // And the XML says what the table says, variable by variable.
        let declared: Vec<(String, usize)> = xml
            .lines()
            .filter(|l| l.contains("<ScalarVariable "))
            .map(|l| {
                let attr = |a: &str| {
                    l.split(&format!("{a}=\""))
                        .nth(1)
                        .unwrap()
                        .split('"')
                        .next()
                        .unwrap()
                        .to_string()
                };
                (attr("name"), attr("valueReference").parse().unwrap())
            })
            .collect();
        let table = fmu.table();
        assert_eq!(declared.len(), table.len());
        for ((name, vr), (k, v)) in declared.iter().zip(table.iter().enumerate()) {
            assert_eq!((name.as_str(), *vr), (v.name.as_str(), k));
        }
    }
}

type Instantiate = unsafe extern "C" fn(
    Fmi2String,
    Fmi2Type,
    Fmi2String,
    Fmi2String,
    *const Fmi2CallbackFunctions,
    Fmi2Boolean,
    Fmi2Boolean,
) -> Fmi2Component;
type NoArg = unsafe extern "C" fn(Fmi2Component) -> Fmi2Status;
type Setup =
    unsafe extern "C" fn(Fmi2Component, Fmi2Boolean, f64, f64, Fmi2Boolean, f64) -> Fmi2Status;
type Values = unsafe extern "C" fn(Fmi2Component, *const u32, usize, *mut f64) -> Fmi2Status;
type SetValues = unsafe extern "C" fn(Fmi2Component, *const u32, usize, *const f64) -> Fmi2Status;
type DoStep = unsafe extern "C" fn(Fmi2Component, f64, f64, Fmi2Boolean) -> Fmi2Status;
type Free = unsafe extern "C" fn(Fmi2Component);

struct Host {
    lib: Library,
}

impl Host {
    fn open(fmu: Fmu, dir: &Path) -> Self {
        let id = fmu.model_identifier();
        let so = dir.join(format!("{id}.so"));
        std::fs::write(&so, read_entry(fmu, &format!("binaries/linux64/{id}.so"))).unwrap();
        Self {
            lib: unsafe { Library::new(&so).unwrap() },
        }
    }

    fn sym<T>(&self, name: &str) -> Symbol<'_, T> {
        unsafe { self.lib.get(name.as_bytes()).unwrap() }
    }

    fn start(&self, fmu: Fmu) -> Fmi2Component {
        let name = CString::new(fmu.model_identifier()).unwrap();
        let guid = CString::new(fmu.guid()).unwrap();
        unsafe {
            let c = self.sym::<Instantiate>("fmi2Instantiate")(
                name.as_ptr(),
                FMI2_CO_SIMULATION,
                guid.as_ptr(),
                std::ptr::null(),
                std::ptr::null(),
                0,
                0,
            );
            assert!(!c.is_null());
            assert_eq!(
                self.sym::<Setup>("fmi2SetupExperiment")(c, 0, 0.0, 0.0, 0, 0.0),
                FMI2_OK
            );
            assert_eq!(self.sym::<NoArg>("fmi2EnterInitializationMode")(c), FMI2_OK);
            assert_eq!(self.sym::<NoArg>("fmi2ExitInitializationMode")(c), FMI2_OK);
            c
        }
    }
}

#[test]
fn dlopened_fmus_close_the_loop_like_lyra_run() {
    let dir = std::env::temp_dir().join(format!("lyra-fmu-test-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let (ch, ph) = (
        Host::open(Fmu::Controller, &dir),
        Host::open(Fmu::Plant, &dir),
    );
    let (c, p) = (ch.start(Fmu::Controller), ph.start(Fmu::Plant));
    let names = [
        "q[1]", "q[2]", "q[3]", "q[4]", "w[1]", "w[2]", "w[3]", "h[1]", "h[2]", "h[3]",
    ];
    let state: Vec<u32> = names
        .iter()
        .map(|n| index(Fmu::Plant.table(), n) as u32)
        .collect();
    let ctrl_in: Vec<u32> = names
        .iter()
        .map(|n| index(Fmu::Controller.table(), n) as u32)
        .collect();
    let hdot_out: Vec<u32> = (1..=3)
        .map(|i| index(Fmu::Controller.table(), &format!("hdot[{i}]")) as u32)
        .collect();
    let hdot_in: Vec<u32> = (1..=3)
        .map(|i| index(Fmu::Plant.table(), &format!("hdot[{i}]")) as u32)
        .collect();

    let scenario = lyra::scenario::Scenario::load(
        &Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenarios/fmu_loop.toml"),
    )
    .unwrap();
    let (rec, _) = lyra::simulation::Simulation::from_scenario(scenario)
        .unwrap()
        .run(|_| {})
        .unwrap();
    let columns = [
        "q_w", "q_x", "q_y", "q_z", "w_x", "w_y", "w_z", "h_x", "h_y", "h_z",
    ];
    let expected: Vec<Vec<f64>> = columns.iter().map(|c| rec.column(c).unwrap()).collect();

    let (get_c, get_p) = (
        ch.sym::<Values>("fmi2GetReal"),
        ph.sym::<Values>("fmi2GetReal"),
    );
    let (set_c, set_p) = (
        ch.sym::<SetValues>("fmi2SetReal"),
        ph.sym::<SetValues>("fmi2SetReal"),
    );
    let (step_c, step_p) = (
        ch.sym::<DoStep>("fmi2DoStep"),
        ph.sym::<DoStep>("fmi2DoStep"),
    );
    let mut y = [0.0; 10];
    let mut u = [0.0; 3];
    let mut worst: f64 = 0.0;
    for k in 0..rec.rows() {
        let t = k as f64 * 0.1;
        unsafe {
            assert_eq!(get_p(p, state.as_ptr(), 10, y.as_mut_ptr()), FMI2_OK);
            for (i, e) in expected.iter().enumerate() {
                worst = worst.max((y[i] - e[k]).abs());
            }
            // §4.2.4: outputs are read after a doStep, never between setting inputs and
            // stepping.
            assert_eq!(set_c(c, ctrl_in.as_ptr(), 10, y.as_ptr()), FMI2_OK);
            assert_eq!(step_c(c, t, 0.1, 1), FMI2_OK);
            assert_eq!(get_c(c, hdot_out.as_ptr(), 3, u.as_mut_ptr()), FMI2_OK);
            assert_eq!(set_p(p, hdot_in.as_ptr(), 3, u.as_ptr()), FMI2_OK);
            assert_eq!(step_p(p, t, 0.1, 1), FMI2_OK);
        }
    }
    // The same core through the same calls. The packaged library is a release build and this
    // test's runner a test build; they agree to rounding (measured: one ulp).
    assert!(
        worst <= 1e-12,
        "FMU loop differs from lyra run by {worst:e}"
    );
    unsafe {
        ch.sym::<Free>("fmi2FreeInstance")(c);
        ph.sym::<Free>("fmi2FreeInstance")(p);
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// ModelStructure tells a master what feeds through: the plant's outputs are its states, which
/// depend on nothing else, and its sensors' samples, which depend on nothing the master sets (no
/// input reaches them within a step), so a plant–controller loop has no algebraic loop; the
/// controller's outputs keep the default, a dependency on every input.
#[test]
fn model_structure_declares_the_plant_free_of_feedthrough() {
    for fmu in Fmu::ALL {
        let xml = model_description(fmu);
        let outputs = xml
            .split("<Outputs>")
            .nth(1)
            .unwrap()
            .split("</Outputs>")
            .next()
            .unwrap();
        let unknowns: Vec<&str> = outputs.lines().filter(|l| l.contains("<Unknown")).collect();
        assert!(!unknowns.is_empty());
        for u in unknowns {
            let index = u
                .split("index=\"")
                .nth(1)
                .unwrap()
                .split('"')
                .next()
                .unwrap();
            let sensed = ["gyro", "st_", "st2_", "st3_"].iter().any(|p| {
                let name = lyra_ffi::fmi2::Fmu::Plant.table()[index.parse::<usize>().unwrap() - 1]
                    .name
                    .as_str();
                name.starts_with(p)
            });
            match fmu {
                Fmu::Plant if sensed => assert!(
                    u.contains("dependencies=\"\""),
                    "{u}: a sensor output depends on no input"
                ),
                Fmu::Plant => assert!(
                    u.contains(&format!("dependencies=\"{index}\"")),
                    "{u}: a plant output must depend on its own state only"
                ),
                Fmu::Controller => assert!(!u.contains("dependencies"), "{u}"),
            }
        }
    }
}
