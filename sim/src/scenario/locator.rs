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
            message,
        }
    }

    pub(super) fn toml_error(&self, e: &toml::de::Error) -> ScenarioError {
        ScenarioError {
            file: self.file.clone(),
            line: e.span().map(|s| line_of(self.text, s.start)),
            field: String::new(),
            message: e.message().trim().to_string(),
        }
    }

    /// The line of `field` (like `wheels[1].axis`), or of its nearest existing parent.
    pub(super) fn line(&self, field: &str) -> Option<usize> {
        let mut best = None;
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
            let Some(value) = current else { break };
            best = Some(value.span().start);
            let mut v = value.get_ref();
            if let (Some(i), toml::de::DeValue::Array(items)) = (index, v) {
                match items.get(i) {
                    Some(item) => {
                        best = Some(item.span().start);
                        v = item.get_ref();
                    }
                    None => break,
                }
            }
            node = Some(v);
            table = v.as_table();
        }
        best.map(|offset| line_of(self.text, offset))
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
