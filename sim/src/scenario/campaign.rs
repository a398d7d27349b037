//! The file form of a campaign: a base scenario, dispersions, a number of runs and a seed.

use super::{positive, Locator};
use crate::error::ScenarioError;
use serde::Deserialize;
use std::path::{Path, PathBuf};

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct File {
    name: String,
    #[serde(default)]
    description: String,
    /// The base scenario, relative to the campaign file.
    base: String,
    runs: usize,
    seed: u64,
    #[serde(default)]
    inertia_policy: PolicyName,
    #[serde(default)]
    dispersion: Vec<DispersionFile>,
}

#[derive(Debug, Default, Deserialize, Clone, Copy, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
enum PolicyName {
    #[default]
    Resample,
    Reject,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct DispersionFile {
    field: String,
    kind: KindName,
    sigma: Option<f64>,
    half_width: Option<f64>,
    #[serde(default)]
    relative: bool,
}

#[derive(Debug, Deserialize, Clone, Copy, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
enum KindName {
    Normal,
    Uniform,
}

/// What to do with a draw that makes the inertia non-physical.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum InertiaPolicy {
    /// Draw again (up to [`MAX_RESAMPLES`] times), counting the redraws.
    Resample,
    /// Keep the run as rejected, counted.
    Reject,
}

/// Redraws allowed per run before it is rejected anyway.
pub const MAX_RESAMPLES: usize = 100;

/// The distribution of a dispersion.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Spread {
    /// Nominal + N(0, σ²).
    Normal(f64),
    /// Nominal + U(−w, w).
    Uniform(f64),
}

/// One dispersion.
#[derive(Clone, Debug, PartialEq)]
pub struct Dispersion {
    /// A number in the base scenario, as a dotted path with [i] indices
    /// (`spacecraft.inertia[0]`, `controller.k_q`, `disturbance[0].torque[2]`,
    /// `keepout.zones[1].half_angle_deg`, `reference.route.l`), or `initial.attitude`: a
    /// rotation of the nominal attitude by an angle (deg) drawn from the spread (its absolute
    /// value for the normal) about a uniformly random axis.
    pub field: String,
    /// The spread.
    pub spread: Spread,
    /// σ or w is a fraction of the nominal value.
    pub relative: bool,
}

/// A validated campaign.
#[derive(Clone, Debug)]
pub struct CampaignSpec {
    /// Name.
    pub name: String,
    /// One line.
    pub description: String,
    /// The base scenario's path.
    pub base_path: PathBuf,
    /// Its text.
    pub base_text: String,
    /// Number of runs.
    pub runs: usize,
    /// Where `runs` is written: the campaign file's path and its 1-based line.
    pub runs_at: (String, Option<usize>),
    /// Seed: run i draws from Xoshiro256++ seeded with seed + i.
    pub seed: u64,
    /// Non-physical inertia handling.
    pub inertia_policy: InertiaPolicy,
    /// The dispersions, drawn in this order.
    pub dispersions: Vec<Dispersion>,
}

/// Read and validate a campaign file (the base scenario must exist and be valid).
pub fn load(path: &Path) -> Result<CampaignSpec, ScenarioError> {
    let file = path.display().to_string();
    let text = super::read_file(path)?;
    let loc = Locator::new(&text, &file)?;
    loc.reject_non_finite()?;
    let raw: File = toml::from_str(&text).map_err(|e| loc.toml_error(&e))?;
    if raw.runs == 0 {
        return Err(loc.error("runs", "0 must be at least 1".into()));
    }
    let base_path = path.parent().unwrap_or(Path::new(".")).join(&raw.base);
    let base_text = std::fs::read_to_string(&base_path)
        .map_err(|e| loc.error("base", format!("cannot read {}: {e}", base_path.display())))?;
    let base_dir = base_path
        .parent()
        .map(Path::to_path_buf)
        .unwrap_or_default();
    let base_file = base_path.display().to_string();
    let valid = super::Scenario::from_toml(&base_text, &base_file, &base_dir).map(|_| ());
    valid.map_err(|e| loc.error("base", format!("the base scenario is invalid: {e}")))?;
    let base_table: toml::Table = toml::from_str(&base_text)
        .map_err(|e| loc.error("base", format!("{}: {e}", base_path.display())))?;
    let mut dispersions = Vec::new();
    for (i, d) in raw.dispersion.iter().enumerate() {
        let f = |name: &str| format!("dispersion[{i}].{name}");
        let spread = match (d.kind, d.sigma, d.half_width) {
            (KindName::Normal, Some(s), None) => Spread::Normal(positive(&loc, &f("sigma"), s)?),
            (KindName::Uniform, None, Some(w)) => {
                Spread::Uniform(positive(&loc, &f("half_width"), w)?)
            }
            (KindName::Normal, _, _) => {
                return Err(loc.error(&f("kind"), "normal takes sigma (and not half_width)".into()))
            }
            (KindName::Uniform, _, _) => {
                return Err(loc.error(
                    &f("kind"),
                    "uniform takes half_width (and not sigma)".into(),
                ))
            }
        };
        if d.field == "initial.attitude" {
            if d.relative {
                return Err(loc.error(
                    &f("relative"),
                    "an attitude dispersion is in degrees, not relative".into(),
                ));
            }
        } else {
            match lookup(&base_table, &d.field) {
                Some(v) if v.is_float() || v.is_integer() => {}
                Some(v) => {
                    return Err(loc.error(
                        &f("field"),
                        format!(
                            "`{}` is a {} in the base scenario, not a number",
                            d.field,
                            v.type_str()
                        ),
                    ))
                }
                None => {
                    return Err(loc.error(
                        &f("field"),
                        format!(
                            "`{}` is not in the base scenario {}",
                            d.field,
                            base_path.display()
                        ),
                    ))
                }
            }
        }
        dispersions.push(Dispersion {
            field: d.field.clone(),
            spread,
            relative: d.relative,
        });
    }
    Ok(CampaignSpec {
        name: raw.name,
        description: raw.description,
        base_path,
        base_text,
        runs: raw.runs,
        runs_at: (file.clone(), loc.line("runs")),
        seed: raw.seed,
        inertia_policy: match raw.inertia_policy {
            PolicyName::Resample => InertiaPolicy::Resample,
            PolicyName::Reject => InertiaPolicy::Reject,
        },
        dispersions,
    })
}

/// The segments of a dotted path with [i] indices.
fn segments(path: &str) -> Option<Vec<Segment<'_>>> {
    let mut out = Vec::new();
    for part in path.split('.') {
        let (key, mut rest) = match part.find('[') {
            Some(k) => (&part[..k], &part[k..]),
            None => (part, ""),
        };
        if key.is_empty() {
            return None;
        }
        out.push(Segment::Key(key));
        while let Some(stripped) = rest.strip_prefix('[') {
            let end = stripped.find(']')?;
            out.push(Segment::Index(stripped[..end].parse().ok()?));
            rest = &stripped[end + 1..];
        }
        if !rest.is_empty() {
            return None;
        }
    }
    Some(out)
}

enum Segment<'a> {
    Key(&'a str),
    Index(usize),
}

/// The value at `path`, if any.
pub fn lookup<'t>(table: &'t toml::Table, path: &str) -> Option<&'t toml::Value> {
    let segs = segments(path)?;
    let mut iter = segs.iter();
    let Some(Segment::Key(first)) = iter.next() else {
        return None;
    };
    let mut v = table.get(*first)?;
    for s in iter {
        v = match s {
            Segment::Key(k) => v.as_table()?.get(*k)?,
            Segment::Index(i) => v.as_array()?.get(*i)?,
        };
    }
    Some(v)
}

/// The value at `path`, mutably, if any.
pub fn lookup_mut<'t>(table: &'t mut toml::Table, path: &str) -> Option<&'t mut toml::Value> {
    let segs = segments(path)?;
    let mut iter = segs.iter();
    let Some(Segment::Key(first)) = iter.next() else {
        return None;
    };
    let mut v = table.get_mut(*first)?;
    for s in iter {
        v = match s {
            Segment::Key(k) => v.as_table_mut()?.get_mut(*k)?,
            Segment::Index(i) => v.as_array_mut()?.get_mut(*i)?,
        };
    }
    Some(v)
}
