//! The `[controller]` section: which law, with which gains (1.x laws of chapter 1, the
//! keep-out law of chapter 2).

use super::locator::Locator;
use crate::error::ScenarioError;
use lyra_controller::keepout::plan::gains::Gain;
use lyra_controller::{ThreeAxisLaw, Unwinding};
use serde::Deserialize;

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct ControllerFile {
    pub(super) law: LawName,
    pub(super) k_a: Option<GainValue>,
    pub(super) k_q: Option<GainValue>,
    pub(super) k_w: Option<GainValue>,
    pub(super) k_r: Option<GainValue>,
    pub(super) k: Option<GainValue>,
    pub(super) p: Option<GainValue>,
    /// What "auto" gains of a three-axis law are chosen to certify.
    pub(super) requirement: Option<RequirementFile>,
    #[serde(default)]
    pub(super) unwinding: UnwindingName,
    /// The command computed at t_k acts from t_k + delay_s, s.
    #[serde(default)]
    pub(super) delay_s: f64,
}

/// The accuracy "auto" three-axis gains certify (`lyra_controller::bounds::held_design`): on
/// every axis, the sampled loop's attitude (on an estimate, the true error's pointing) and
/// rate bounds under the unmodelled disturbances' bounds.
#[derive(Debug, Deserialize, Clone, Copy, PartialEq)]
#[serde(deny_unknown_fields)]
pub(super) struct RequirementFile {
    pub(super) attitude_deg: f64,
    pub(super) rate_deg_s: f64,
}

/// A gain as a file writes it: a number, or "auto" (the keep-out law's planner picks it, or a
/// three-axis law's design with a `requirement`).
#[derive(Debug, Deserialize, Clone, Copy, PartialEq)]
#[serde(untagged)]
pub(super) enum GainValue {
    Number(f64),
    Word(AutoWord),
}

#[derive(Debug, Deserialize, Clone, Copy, PartialEq)]
#[serde(rename_all = "snake_case")]
pub(super) enum AutoWord {
    Auto,
}

impl GainValue {
    /// The keep-out planner's form.
    pub(super) fn gain(self) -> Gain {
        match self {
            GainValue::Number(v) => Gain::Given(v),
            GainValue::Word(AutoWord::Auto) => Gain::Auto,
        }
    }
}

#[derive(Debug, Deserialize, Clone, Copy, PartialEq)]
#[serde(rename_all = "snake_case")]
pub(super) enum LawName {
    Dcm,
    Quaternion,
    Mrp,
    Keepout,
}

#[derive(Debug, Default, Deserialize, Clone, Copy)]
#[serde(rename_all = "snake_case")]
pub(super) enum UnwindingName {
    None,
    SignQ0,
    #[default]
    PositiveScalar,
}

impl ControllerFile {
    /// The gain `name`, which the chosen law needs: present (its value is checked by the law,
    /// [`ThreeAxisLaw::checked`], or for the keep-out law here).
    pub(super) fn gain<T>(
        &self,
        loc: &Locator,
        name: &str,
        v: Option<T>,
    ) -> Result<T, ScenarioError> {
        v.ok_or_else(|| {
            loc.error(
                "controller",
                format!("the {:?} law needs `{name}`", self.law).to_lowercase(),
            )
        })
    }

    /// The gain `name` of a three-axis law: a number, or with `designed` (the DCM-equivalent
    /// gain the design chose, when the file says "auto") that gain in the law's form.
    fn number(
        &self,
        loc: &Locator,
        name: &str,
        v: Option<GainValue>,
        designed: Option<f64>,
    ) -> Result<f64, ScenarioError> {
        match (self.gain(loc, name, v)?, designed) {
            (GainValue::Number(x), _) => Ok(x),
            (GainValue::Word(_), Some(x)) => Ok(x),
            (GainValue::Word(_), None) => Err(loc.error(
                &format!("controller.{name}"),
                format!(
                    "\"auto\" three-axis gains are chosen to certify controller.requirement = {{ attitude_deg, rate_deg_s }}, which the {:?} law's section does not give",
                    self.law
                )
                .to_lowercase(),
            )),
        }
    }

    /// Whether the three-axis law's gains are to be designed: both "auto", with a
    /// requirement. One "auto" beside a number, a requirement with numbers, or a requirement
    /// of the keep-out law are refused, naming the field.
    pub(super) fn designs_gains(&self, loc: &Locator) -> Result<bool, ScenarioError> {
        let gains: [(&str, Option<GainValue>); 2] = match self.law {
            LawName::Dcm => [("k_a", self.k_a), ("k_w", self.k_w)],
            LawName::Quaternion => [("k_q", self.k_q), ("k_w", self.k_w)],
            LawName::Mrp => [("k", self.k), ("p", self.p)],
            LawName::Keepout => {
                return match self.requirement {
                    Some(_) => Err(loc.error(
                        "controller.requirement",
                        "is for a three-axis law's \"auto\" gains: the keep-out law's planner certifies its own".into(),
                    )),
                    None => Ok(false),
                }
            }
        };
        let auto = |v: Option<GainValue>| matches!(v, Some(GainValue::Word(AutoWord::Auto)));
        match (gains.map(|(_, v)| auto(v)), self.requirement) {
            ([true, true], Some(r)) => {
                for (field, value) in [
                    ("attitude_deg", r.attitude_deg),
                    ("rate_deg_s", r.rate_deg_s),
                ] {
                    if !(value.is_finite() && value > 0.0) {
                        return Err(loc.error(
                            &format!("controller.requirement.{field}"),
                            format!("{value} must be finite and positive"),
                        ));
                    }
                }
                Ok(true)
            }
            ([true, true], None) => Err(loc.error(
                &format!("controller.{}", gains[0].0),
                format!(
                    "\"auto\" three-axis gains are chosen to certify controller.requirement = {{ attitude_deg, rate_deg_s }}, which the {:?} law's section does not give",
                    self.law
                )
                .to_lowercase(),
            )),
            ([false, false], None) => Ok(false),
            ([false, false], Some(_)) => Err(loc.error(
                "controller.requirement",
                format!(
                    "applies to \"auto\" gains: set {} and {} to \"auto\", or drop it",
                    gains[0].0, gains[1].0
                ),
            )),
            ([a, _], _) => {
                let (auto_one, number) = if a {
                    (gains[0].0, gains[1].0)
                } else {
                    (gains[1].0, gains[0].0)
                };
                Err(loc.error(
                    &format!("controller.{auto_one}"),
                    format!(
                        "\"auto\" beside a number for {number}: the design chooses both gains of the {:?} law, to certify controller.requirement, or neither",
                        self.law
                    )
                    .to_lowercase(),
                ))
            }
        }
    }

    /// The three-axis law (1.x) the section names, or `None` for the keep-out law, whose gains
    /// the slew takes. A gain the law does not use is refused, so that a typo is not ignored.
    /// `designed`: the DCM loop's (k_a, k_ω) a design chose, for gains the file sets to "auto".
    pub(super) fn three_axis_law(
        &self,
        loc: &Locator,
        designed: Option<(f64, f64)>,
    ) -> Result<Option<ThreeAxisLaw>, ScenarioError> {
        let (k_a, k_w) = (designed.map(|d| d.0), designed.map(|d| d.1));
        let law = match self.law {
            LawName::Dcm => Some(ThreeAxisLaw::Dcm {
                k_a: self.number(loc, "k_a", self.k_a, k_a)?,
                k_w: self.number(loc, "k_w", self.k_w, k_w)?,
            }),
            LawName::Quaternion => Some(ThreeAxisLaw::Quaternion {
                k_q: self.number(loc, "k_q", self.k_q, k_a.map(|k| 4.0 * k))?,
                k_w: self.number(loc, "k_w", self.k_w, k_w)?,
                unwinding: match self.unwinding {
                    UnwindingName::None => Unwinding::None,
                    UnwindingName::SignQ0 => Unwinding::SignQ0,
                    UnwindingName::PositiveScalar => Unwinding::PositiveScalar,
                },
            }),
            LawName::Mrp => Some(ThreeAxisLaw::Mrp {
                k: self.number(loc, "k", self.k, k_a.map(|k| 8.0 * k))?,
                p: self.number(loc, "p", self.p, k_w)?,
            }),
            LawName::Keepout => None,
        };
        let unused = [
            ("k_a", self.k_a.is_some() && self.law != LawName::Dcm),
            ("k_q", self.k_q.is_some() && self.law != LawName::Quaternion),
            ("k_w", self.k_w.is_some() && self.law == LawName::Mrp),
            ("k_r", self.k_r.is_some() && self.law != LawName::Keepout),
            ("k", self.k.is_some() && self.law != LawName::Mrp),
            ("p", self.p.is_some() && self.law != LawName::Mrp),
        ]
        .into_iter()
        .find_map(|(n, bad)| bad.then_some(n));
        if let Some(first) = unused {
            return Err(loc.error(
                &format!("controller.{first}"),
                format!("the {:?} law does not use `{first}`", self.law).to_lowercase(),
            ));
        }
        law.map(|l| {
            l.checked().map_err(|e| {
                loc.error(
                    &format!("controller.{}", e.gain),
                    format!("{} must be positive", e.value),
                )
            })
        })
        .transpose()
    }
}
