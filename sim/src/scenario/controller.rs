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
    pub(super) k_a: Option<f64>,
    pub(super) k_q: Option<f64>,
    pub(super) k_w: Option<GainValue>,
    pub(super) k_r: Option<GainValue>,
    pub(super) k: Option<f64>,
    pub(super) p: Option<f64>,
    #[serde(default)]
    pub(super) unwinding: UnwindingName,
    /// The command computed at t_k acts from t_k + delay_s, s.
    #[serde(default)]
    pub(super) delay_s: f64,
}

/// A gain as a file writes it: a number, or "auto" (the keep-out law's planner picks it).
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

    /// The gain `name` of a three-axis law: a number ("auto" is the keep-out planner's).
    fn number(
        &self,
        loc: &Locator,
        name: &str,
        v: Option<GainValue>,
    ) -> Result<f64, ScenarioError> {
        match self.gain(loc, name, v)? {
            GainValue::Number(x) => Ok(x),
            GainValue::Word(_) => Err(loc.error(
                &format!("controller.{name}"),
                format!(
                    "\"auto\" is for the keep-out law's gains; the {:?} law needs a number",
                    self.law
                )
                .to_lowercase(),
            )),
        }
    }

    /// The three-axis law (1.x) the section names, or `None` for the keep-out law, whose gains
    /// the slew takes. A gain the law does not use is refused, so that a typo is not ignored.
    pub(super) fn three_axis_law(
        &self,
        loc: &Locator,
    ) -> Result<Option<ThreeAxisLaw>, ScenarioError> {
        let law = match self.law {
            LawName::Dcm => Some(ThreeAxisLaw::Dcm {
                k_a: self.gain(loc, "k_a", self.k_a)?,
                k_w: self.number(loc, "k_w", self.k_w)?,
            }),
            LawName::Quaternion => Some(ThreeAxisLaw::Quaternion {
                k_q: self.gain(loc, "k_q", self.k_q)?,
                k_w: self.number(loc, "k_w", self.k_w)?,
                unwinding: match self.unwinding {
                    UnwindingName::None => Unwinding::None,
                    UnwindingName::SignQ0 => Unwinding::SignQ0,
                    UnwindingName::PositiveScalar => Unwinding::PositiveScalar,
                },
            }),
            LawName::Mrp => Some(ThreeAxisLaw::Mrp {
                k: self.gain(loc, "k", self.k)?,
                p: self.gain(loc, "p", self.p)?,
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
