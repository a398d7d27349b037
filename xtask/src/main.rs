//! lyra's build tasks.
//!
//! - `cargo xtask fmu [--debug] [--no-build]`: build lyra-ffi and package
//!   `target/fmu/LyraController.fmu` and `target/fmu/LyraPlant.fmu` (FMI 2.0), and the same two
//!   as FMI 3.0 in `target/fmu/fmi3/`, and `target/fmu/LyraLoop.ssp` and
//!   `target/fmu/LyraLoopEstimated.ssp` (the loop as SSP 1.0 systems of the two FMI 2.0 FMUs,
//!   on truth and on estimated knowledge, `lyra_ffi::ssp`); `--library PATH` packages another build
//!   of the library and `--out DIR` writes elsewhere; with `--no-build`,
//!   package the library an earlier build left in `target/release` (or `target/debug`), such
//!   as the test command's one workspace build;
//! - `cargo xtask header`: regenerate `ffi/include/lyra.h` from `ffi/src/capi.rs` and
//!   `flight/include/lyra_flight.h` from `flight/src` (cbindgen).
//!   A test fails while the committed header differs from what cbindgen makes;
//! - `cargo xtask variables`: the README's tables of FMU variables (a test keeps them current).
//!
//! Each .fmu is a zip holding `modelDescription.xml` (generated from the variable tables by
//! `lyra_ffi::fmi2::description` or `lyra_ffi::fmi3::description`) and the one lyra-ffi shared
//! library under each model's name, at `binaries/linux64/<modelIdentifier>.so` (FMI 2.0) or
//! `binaries/x86_64-linux/<modelIdentifier>.so` (FMI 3.0's platform tuple); the library
//! exports both generations' functions. Archives are written to a temporary name and
//! renamed, so a failed run never leaves a half-written FMU.

use lyra_ffi::fmi2::{description::model_description, Fmu};
use lyra_ffi::fmi3::description::model_description as model_description_fmi3;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::{Command, ExitCode};

/// Why a task failed.
#[derive(Debug, thiserror::Error)]
enum TaskError {
    /// A file operation on `path`.
    #[error("{}: {source}", path.display())]
    Io {
        path: PathBuf,
        source: std::io::Error,
    },
    /// Writing an FMU archive.
    #[error("{}: {source}", path.display())]
    Zip {
        path: PathBuf,
        source: zip::result::ZipError,
    },
    /// cargo could not be run, or the build failed.
    #[error("building lyra-ffi: {0}")]
    Build(String),
    /// The library the FMUs wrap is not there.
    #[error("{} is missing: build lyra-ffi first, or drop --no-build", .0.display())]
    MissingLibrary(PathBuf),
    /// cbindgen refused the C API or its configuration.
    #[error("cbindgen: {0}")]
    Header(String),
    /// An unknown command line.
    #[error("usage: cargo xtask fmu [--debug] [--no-build] [--library PATH] [--out DIR] | cargo xtask header | cargo xtask variables")]
    Usage,
}

fn io(path: &Path) -> impl FnOnce(std::io::Error) -> TaskError + '_ {
    move |source| TaskError::Io {
        path: path.to_path_buf(),
        source,
    }
}

fn workspace_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .expect("xtask sits in the workspace")
        .to_path_buf()
}

/// The FMI generations packaged: the model description's writer and the binaries folder.
#[derive(Clone, Copy)]
enum Generation {
    Fmi2,
    Fmi3,
}

impl Generation {
    fn description(self, fmu: Fmu) -> String {
        match self {
            Generation::Fmi2 => model_description(fmu),
            Generation::Fmi3 => model_description_fmi3(fmu),
        }
    }

    fn platform(self) -> &'static str {
        match self {
            Generation::Fmi2 => "linux64",
            Generation::Fmi3 => "x86_64-linux",
        }
    }
}

fn package(
    fmu: Fmu,
    generation: Generation,
    library: &Path,
    out_dir: &Path,
) -> Result<PathBuf, TaskError> {
    let id = fmu.model_identifier();
    let target = out_dir.join(format!("{id}.fmu"));
    let partial = out_dir.join(format!(".{id}.fmu.partial"));
    let binary = std::fs::read(library).map_err(io(library))?;
    let file = std::fs::File::create(&partial).map_err(io(&partial))?;
    let mut zip = zip::ZipWriter::new(file);
    let options = zip::write::SimpleFileOptions::default()
        .compression_method(zip::CompressionMethod::Deflated);
    let so_options = options.unix_permissions(0o755);
    let z = |source: zip::result::ZipError| TaskError::Zip {
        path: partial.clone(),
        source,
    };
    zip.start_file("modelDescription.xml", options).map_err(z)?;
    zip.write_all(generation.description(fmu).as_bytes())
        .map_err(io(&partial))?;
    let platform = generation.platform();
    zip.add_directory("binaries/", options).map_err(z)?;
    zip.add_directory(format!("binaries/{platform}/"), options)
        .map_err(z)?;
    zip.start_file(format!("binaries/{platform}/{id}.so"), so_options)
        .map_err(z)?;
    zip.write_all(&binary).map_err(io(&partial))?;
    zip.finish().map_err(z)?;
    std::fs::rename(&partial, &target).map_err(io(&target))?;
    Ok(target)
}

/// What `cargo xtask fmu` was asked for.
#[derive(Debug, Default)]
struct FmuOptions {
    /// Package the debug build.
    debug: bool,
    /// Build lyra-ffi first.
    build: bool,
    /// Package this library instead of the workspace build's (`--library PATH`, implies no
    /// build): e.g. the one `scripts/portable-fmus.sh` links against an older glibc.
    library: Option<PathBuf>,
    /// Write the archives here instead of `target/fmu` (`--out DIR`).
    out: Option<PathBuf>,
}

fn fmu_options(args: &[String]) -> Result<FmuOptions, TaskError> {
    let mut o = FmuOptions {
        build: true,
        ..FmuOptions::default()
    };
    let mut args = args.iter();
    while let Some(a) = args.next() {
        match a.as_str() {
            "--debug" => o.debug = true,
            "--no-build" => o.build = false,
            "--library" => {
                o.library = Some(args.next().ok_or(TaskError::Usage)?.into());
                o.build = false;
            }
            "--out" => o.out = Some(args.next().ok_or(TaskError::Usage)?.into()),
            _ => return Err(TaskError::Usage),
        }
    }
    Ok(o)
}

fn fmu(options: &FmuOptions) -> Result<(), TaskError> {
    let FmuOptions { debug, build, .. } = *options;
    let root = workspace_root();
    if build {
        // cargo's own progress shows: a fresh build of the library takes minutes.
        eprintln!(
            "xtask: building lyra-ffi ({})",
            if debug { "debug" } else { "release" }
        );
        let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
        let mut cmd = Command::new(cargo);
        cmd.current_dir(&root).args(["build", "-p", "lyra-ffi"]);
        if !debug {
            cmd.arg("--release");
        }
        let status = cmd
            .status()
            .map_err(|e| TaskError::Build(format!("cannot run cargo: {e}")))?;
        if !status.success() {
            return Err(TaskError::Build(format!("cargo exited with {status}")));
        }
    }
    let profile = if debug { "debug" } else { "release" };
    let library = options
        .library
        .clone()
        .unwrap_or_else(|| root.join("target").join(profile).join("liblyra_ffi.so"));
    if !library.is_file() {
        return Err(TaskError::MissingLibrary(library));
    }
    let out_dir = options
        .out
        .clone()
        .unwrap_or_else(|| root.join("target").join("fmu"));
    std::fs::create_dir_all(&out_dir).map_err(io(&out_dir))?;
    // The FMUs ship the library without its symbol table and debug information (the release
    // build keeps them, for profiling): a third of the size, and the same exported functions,
    // which live in the dynamic symbol table that strip leaves alone.
    let stripped = out_dir.join(".liblyra_ffi.stripped.so");
    let status = Command::new("strip")
        .arg("--strip-all")
        .arg("-o")
        .arg(&stripped)
        .arg(&library)
        .status()
        .map_err(|e| TaskError::Build(format!("cannot run strip (binutils): {e}")))?;
    if !status.success() {
        return Err(TaskError::Build(format!("strip exited with {status}")));
    }
    let fmi3_dir = out_dir.join("fmi3");
    std::fs::create_dir_all(&fmi3_dir).map_err(io(&fmi3_dir))?;
    for f in Fmu::ALL {
        for (generation, dir) in [(Generation::Fmi2, &out_dir), (Generation::Fmi3, &fmi3_dir)] {
            let path = package(f, generation, &stripped, dir)?;
            println!("{}", path.display());
        }
    }
    for system in lyra_ffi::ssp::systems() {
        let path = ssp(&out_dir, &system)?;
        println!("{}", path.display());
    }
    Ok(())
}

/// `target/fmu/NAME.ssp`: a system structure (`lyra_ffi::ssp`) and the two FMI 2.0 FMUs just
/// written, under `resources/`. Written to a temporary name and renamed, as the FMUs.
fn ssp(out_dir: &Path, system: &lyra_ffi::ssp::System) -> Result<PathBuf, TaskError> {
    let target = out_dir.join(format!("{}.ssp", system.name));
    let partial = out_dir.join(format!(".{}.ssp.partial", system.name));
    let file = std::fs::File::create(&partial).map_err(io(&partial))?;
    let mut zip = zip::ZipWriter::new(file);
    let options = zip::write::SimpleFileOptions::default()
        .compression_method(zip::CompressionMethod::Deflated);
    let z = |source: zip::result::ZipError| TaskError::Zip {
        path: partial.clone(),
        source,
    };
    zip.start_file("SystemStructure.ssd", options).map_err(z)?;
    zip.write_all(lyra_ffi::ssp::system_structure(system).as_bytes())
        .map_err(io(&partial))?;
    zip.add_directory("resources/", options).map_err(z)?;
    for fmu in Fmu::ALL {
        let (_, source) = lyra_ffi::ssp::component(fmu);
        let fmu_path = out_dir.join(format!("{}.fmu", fmu.model_identifier()));
        let bytes = std::fs::read(&fmu_path).map_err(io(&fmu_path))?;
        // The FMUs are zips already: stored, not compressed again.
        let stored = options.compression_method(zip::CompressionMethod::Stored);
        zip.start_file(source, stored).map_err(z)?;
        zip.write_all(&bytes).map_err(io(&partial))?;
    }
    zip.finish().map_err(z)?;
    std::fs::rename(&partial, &target).map_err(io(&target))?;
    Ok(target)
}

/// The C headers cbindgen makes: (crate folder, its sources, the header's path in the folder).
const HEADERS: [(&str, &[&str], &str); 2] = [
    ("ffi", &["src/capi.rs"], "include/lyra.h"),
    (
        "flight",
        &["src/config.rs", "src/io.rs", "src/capi.rs"],
        "include/lyra_flight.h",
    ),
];

/// The text of a header as cbindgen makes it from its crate's sources now.
fn header_text(crate_dir: &str, sources: &[&str]) -> Result<String, TaskError> {
    let dir = workspace_root().join(crate_dir);
    let config =
        cbindgen::Config::from_file(dir.join("cbindgen.toml")).map_err(TaskError::Header)?;
    let mut builder = cbindgen::Builder::new().with_config(config);
    for source in sources {
        builder = builder.with_src(dir.join(source));
    }
    let bindings = builder
        .generate()
        .map_err(|e| TaskError::Header(e.to_string()))?;
    let mut out = Vec::new();
    bindings.write(&mut out);
    String::from_utf8(out).map_err(|e| TaskError::Header(e.to_string()))
}

fn header() -> Result<(), TaskError> {
    for (crate_dir, sources, header) in HEADERS {
        let path = workspace_root().join(crate_dir).join(header);
        let dir = path.parent().unwrap_or(&path).to_path_buf();
        std::fs::create_dir_all(&dir).map_err(io(&dir))?;
        std::fs::write(&path, header_text(crate_dir, sources)?).map_err(io(&path))?;
        println!("{}", path.display());
    }
    Ok(())
}

/// The README's table of FMU variables, generated from the tables so the two cannot drift.
fn variables_markdown() -> String {
    use lyra_ffi::variables::{Causality, Kind, Variability};
    let mut out = String::new();
    for f in Fmu::ALL {
        out.push_str(&format!("\n**{}** ({})\n\n| variable | causality | type | unit | start | meaning |\n|---|---|---|---|---|---|\n", f.model_identifier(), if f.model_exchange() { "Co-Simulation and Model Exchange" } else { "Co-Simulation" }));
        for v in f.table() {
            let causality = match v.causality {
                Causality::Parameter if v.variability == Variability::Tunable => {
                    "parameter (tunable)"
                }
                Causality::Parameter => "parameter",
                Causality::Input => "input",
                Causality::Output => "output",
                Causality::Local => "local",
            };
            let (kind, start) = match (v.kind, v.causality) {
                (Kind::Integer, _) if v.enumeration.is_some() => {
                    ("Enumeration", format!("{}", v.start as i64))
                }
                (Kind::Integer, _) => ("Integer", format!("{}", v.start as i64)),
                (Kind::Real, Causality::Parameter | Causality::Input) => {
                    ("Real", format!("{}", v.start))
                }
                (Kind::Real, _) => ("Real", "calculated".to_string()),
            };
            out.push_str(&format!(
                "| `{}` | {causality} | {kind} | {} | {start} | {} |\n",
                v.name,
                v.unit.unwrap_or("1"),
                v.description
            ));
        }
    }
    out
}

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let result = match args.first().map(String::as_str) {
        Some("fmu") => fmu_options(&args[1..]).and_then(|o| fmu(&o)),
        Some("header") => header(),
        Some("variables") => {
            print!("{}", variables_markdown());
            Ok(())
        }
        _ => Err(TaskError::Usage),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("xtask: {e}");
            ExitCode::from(2)
        }
    }
}

#[cfg(test)]
mod tests {
    #[test]
    fn readme_lists_the_fmu_variables_as_the_tables_do() {
        let readme = std::fs::read_to_string(super::workspace_root().join("README.md")).unwrap();
        assert!(
            readme.contains(&super::variables_markdown()),
            "README.md's FMU variable tables are stale: paste `cargo xtask variables`"
        );
    }

    #[test]
    fn committed_c_headers_are_what_cbindgen_generates() {
        for (crate_dir, sources, header) in super::HEADERS {
            let path = super::workspace_root().join(crate_dir).join(header);
            let committed = std::fs::read_to_string(&path).unwrap_or_default();
            assert!(
                committed == super::header_text(crate_dir, sources).unwrap(),
                "{} is out of date: run `cargo xtask header`",
                path.display()
            );
        }
    }
}
