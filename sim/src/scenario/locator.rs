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
        let root = toml::de::DeTable::parse(text).map_err(|e| {
            let at = e.span().map(|s| s.start);
            ScenarioError {
                file: file.to_string(),
                line: at.map(|a| line_of(text, a)),
                field: at.and_then(|a| field_at(text, a)).unwrap_or_default(),
                value: None,
                message: e.message().to_string(),
                cause: None,
            }
        })?;
        Ok(Self {
            text,
            file: file.to_string(),
            root,
        })
    }

    /// The error at `field`. The checks write values into `message` with `{}`, which lays an
    /// f64 out plainly at any magnitude, so its long numbers are shortened here, once for all
    /// of them ([`lyra_controller::figure::shortened`]).
    pub(super) fn error(&self, field: &str, message: String) -> ScenarioError {
        ScenarioError {
            file: self.file.clone(),
            line: self.line(field),
            field: field.to_string(),
            value: self.value_text(field),
            message: lyra_controller::figure::shortened(&message).into_owned(),
            cause: None,
        }
    }

    pub(super) fn toml_error(&self, e: &toml::de::Error) -> ScenarioError {
        let at = e.span().map(|s| s.start);
        let field = at.and_then(|a| field_at(self.text, a)).unwrap_or_default();
        let message = e.message().trim();
        // serde's word for a value that fits no form of an untagged enum names the Rust type;
        // the user wants the forms.
        let message = if message.contains("untagged enum InertiaFile") {
            "expected three principal moments [A, B, C] (kg·m²) or a 3×3 matrix [[..], [..], [..]]"
                .to_string()
        } else {
            message.to_string()
        };
        ScenarioError {
            file: self.file.clone(),
            line: at.map(|a| line_of(self.text, a)),
            value: (!field.is_empty())
                .then(|| self.value_text(&field))
                .flatten(),
            field,
            message,
            cause: None,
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
                            cause: None,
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

/// The dotted path of the key whose line holds `offset` (like `spacecraft.inertia` or
/// `wheels[1].axis`), read from the text: the table headers above it and the key left of its
/// `=`. None on a line with no key (a header, a comment, a continued array).
pub(super) fn field_at(text: &str, offset: usize) -> Option<String> {
    let line = line_of(text, offset);
    let mut prefix = String::new();
    let mut arrays: std::collections::HashMap<String, usize> = Default::default();
    for (n, l) in text.lines().enumerate() {
        let l = l.trim();
        if n + 1 == line {
            let key = l.split_once('=')?.0.trim().trim_matches('"');
            if key.is_empty() || key.starts_with('[') || key.starts_with('#') {
                return None;
            }
            return Some(if prefix.is_empty() {
                key.to_string()
            } else {
                format!("{prefix}.{key}")
            });
        }
        if let Some(name) = l.strip_prefix("[[").and_then(|r| r.split("]]").next()) {
            let name = name.trim().to_string();
            let k = arrays.entry(name.clone()).or_insert(0);
            prefix = format!("{name}[{k}]");
            *k += 1;
        } else if let Some(name) = l.strip_prefix('[').and_then(|r| r.split(']').next()) {
            prefix = name.trim().to_string();
        }
    }
    None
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

    /// A value of the wrong type, one that overflows, or one of no form the field takes is
    /// named by its field, from the file's headers and key: the serde and parse errors carry
    /// only a position.
    #[test]
    fn type_and_overflow_errors_name_the_field() {
        let text = |duration: &str, inertia: &str| {
            format!(
                "duration = {duration}\n[spacecraft]\ninertia = {inertia}\n[[wheels]]\naxis = [1, 0, 0]\n[[wheels]]\naxis = \"z\"\n"
            )
        };
        let t = text("1e400", "[1.0, 2.0, 3.0]");
        let overflow = toml::from_str::<toml::Table>(&t).unwrap_err();
        let e = match Locator::new(&t, "s.toml") {
            Ok(loc) => loc.toml_error(&overflow),
            Err(e) => e,
        };
        assert_eq!((e.line, e.field.as_str()), (Some(1), "duration"));
        let t = text("\"600 s\"", "[1.0, 2.0]");
        let loc = Locator::new(&t, "s.toml").unwrap();
        assert_eq!(
            field_at(&t, t.find("600").unwrap()).as_deref(),
            Some("duration")
        );
        assert_eq!(
            field_at(&t, t.find("[1.0").unwrap()).as_deref(),
            Some("spacecraft.inertia")
        );
        assert_eq!(
            field_at(&t, t.find("\"z\"").unwrap()).as_deref(),
            Some("wheels[1].axis")
        );
        assert_eq!(field_at(&t, t.find("[[wheels]]").unwrap()), None);
        assert_eq!(
            loc.value_text("spacecraft.inertia").as_deref(),
            Some("[1.0, 2.0]")
        );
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
