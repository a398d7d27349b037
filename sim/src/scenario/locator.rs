//! Where a field sits in a scenario file: dotted field paths to TOML lines, so that every
//! error names the file, the line, the field and its value.

use crate::error::ScenarioError;
use nalgebra::Vector3;

/// Maps a dotted field path to its line in the file.
pub(super) struct Locator<'a> {
    pub(super) text: &'a str,
    pub(super) file: String,
    pub(super) root: toml::Spanned<toml::de::DeTable<'a>>,
}

impl<'a> Locator<'a> {
    pub(super) fn new(text: &'a str, file: &str) -> Result<Self, ScenarioError> {
        let root = toml::de::DeTable::parse(text).map_err(|e| ScenarioError {
            file: file.to_string(),
            line: e.span().map(|s| line_of(text, s.start)),
            field: String::new(),
            value: None,
            message: e.message().to_string(),
        })?;
        Ok(Self {
            text,
            file: file.to_string(),
            root,
        })
    }

    pub(super) fn error(&self, field: &str, message: String) -> ScenarioError {
        ScenarioError {
            file: self.file.clone(),
            line: self.line(field),
            field: field.to_string(),
            value: self.value_text(field),
            message,
        }
    }

    pub(super) fn toml_error(&self, e: &toml::de::Error) -> ScenarioError {
        ScenarioError {
            file: self.file.clone(),
            line: e.span().map(|s| line_of(self.text, s.start)),
            field: String::new(),
            value: None,
            message: e.message().trim().to_string(),
        }
    }

    /// The line of `field` (like `wheels[1].axis`), or of its nearest existing parent.
    pub(super) fn line(&self, field: &str) -> Option<usize> {
        self.find(field)
            .map(|(span, _)| line_of(self.text, span.start))
    }

    /// The text of `field`'s value in the file, when the field itself (not only a parent) is
    /// there.
    pub(super) fn value_text(&self, field: &str) -> Option<String> {
        match self.find(field)? {
            (span, true) => self.text.get(span).map(|s| s.trim().to_string()),
            (_, false) => None,
        }
    }

    /// The span of `field`'s value, or of its nearest existing parent's, and whether it is the
    /// field's own.
    fn find(&self, field: &str) -> Option<(std::ops::Range<usize>, bool)> {
        let mut best = None;
        let mut exact = false;
        let mut node: Option<&toml::de::DeValue> = None;
        let mut table = Some(self.root.get_ref());
        for part in field.split('.') {
            let (key, index) = match part.find('[') {
                Some(k) => (
                    &part[..k],
                    part[k + 1..part.len() - 1].parse::<usize>().ok(),
                ),
                None => (part, None),
            };
            let current = match (table, node) {
                (Some(t), _) => t.get(key),
                _ => None,
            };
            exact = false;
            let Some(value) = current else { break };
            best = Some(value.span());
            let mut v = value.get_ref();
            match (index, v) {
                (Some(i), toml::de::DeValue::Array(items)) => match items.get(i) {
                    Some(item) => {
                        best = Some(item.span());
                        v = item.get_ref();
                    }
                    None => break,
                },
                (Some(_), _) => break,
                (None, _) => {}
            }
            exact = true;
            node = Some(v);
            table = v.as_table();
        }
        best.map(|span| (span, exact))
    }

    /// NaN or Inf anywhere is an error, named by its path.
    pub(super) fn reject_non_finite(&self) -> Result<(), ScenarioError> {
        fn walk(
            loc: &Locator,
            path: &str,
            value: &toml::Spanned<toml::de::DeValue>,
        ) -> Result<(), ScenarioError> {
            match value.get_ref() {
                toml::de::DeValue::Float(f) => {
                    let s = f.as_str().to_ascii_lowercase();
                    if s.contains("nan") || s.contains("inf") {
                        return Err(ScenarioError {
                            file: loc.file.clone(),
                            line: Some(line_of(loc.text, value.span().start)),
                            field: path.to_string(),
                            value: Some(f.as_str().to_string()),
                            message: format!("{s} is not a finite number"),
                        });
                    }
                }
                toml::de::DeValue::Array(items) => {
                    for (i, item) in items.iter().enumerate() {
                        walk(loc, &format!("{path}[{i}]"), item)?;
                    }
                }
                toml::de::DeValue::Table(t) => {
                    for (k, v) in t.iter() {
                        let p = if path.is_empty() {
                            k.get_ref().to_string()
                        } else {
                            format!("{path}.{}", k.get_ref())
                        };
                        walk(loc, &p, v)?;
                    }
                }
                _ => {}
            }
            Ok(())
        }
        for (k, v) in self.root.get_ref().iter() {
            walk(self, k.get_ref(), v)?;
        }
        Ok(())
    }
}

pub(super) fn line_of(text: &str, offset: usize) -> usize {
    text[..offset.min(text.len())].matches('\n').count() + 1
}

pub(super) fn positive(loc: &Locator, field: &str, value: f64) -> Result<f64, ScenarioError> {
    if value.is_finite() && value > 0.0 {
        Ok(value)
    } else {
        Err(loc.error(field, format!("{value} must be positive")))
    }
}

pub(super) fn vector(v: [f64; 3]) -> Vector3<f64> {
    Vector3::new(v[0], v[1], v[2])
}

#[cfg(test)]
mod tests {
    use super::*;

    const TEXT: &str = "duration = 10.0\n[spacecraft]\ninertia = [1.0, -2.5, 3.0]\n\n[[wheels]]\naxis = [0, 0, 1]\n";

    #[test]
    fn an_error_carries_the_line_and_the_value_as_written() {
        let loc = Locator::new(TEXT, "s.toml").expect("parses");
        let e = loc.error("spacecraft.inertia[1]", "must be positive".into());
        assert_eq!((e.line, e.value.as_deref()), (Some(3), Some("-2.5")));
        let e = loc.error("wheels[0].axis", "not a unit vector".into());
        assert_eq!((e.line, e.value.as_deref()), (Some(6), Some("[0, 0, 1]")));
        assert_eq!(e.to_string(), "s.toml:6: wheels[0].axis: not a unit vector");
    }

    #[test]
    fn a_missing_field_has_its_parents_line_and_no_value() {
        let loc = Locator::new(TEXT, "s.toml").expect("parses");
        let e = loc.error("spacecraft.mass", "is required".into());
        assert_eq!((e.line, e.value), (Some(2), None));
        let e = loc.error("spacecraft.inertia[7]", "out of range".into());
        assert_eq!((e.line, e.value), (Some(3), None));
    }
}
