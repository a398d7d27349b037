//! The FMI 3.0 view of the one variable table: FMI 3.0 has arrays, so the elements `q[1]` …
//! `q[4]` of the table become one variable `q` with `<Dimension start="4"/>`, and the 3×3
//! `J[i,j]` one variable with two dimensions (row-major, as FMI 3.0 serialises arrays). A
//! variable's value reference is its position in this list; its values are the table's
//! elements `first .. first + len`.

use crate::variables::{Kind, Variable};

/// One FMI 3.0 variable over consecutive elements of the table.
#[derive(Clone, Debug, PartialEq)]
pub struct ArrayVariable {
    /// The name without element indices: `q`, `J`, `der(q)`, `law`.
    pub name: String,
    /// The table index of its first element.
    pub first: usize,
    /// The dimensions (empty for a scalar).
    pub dimensions: Vec<usize>,
}

impl ArrayVariable {
    /// How many values it holds.
    pub fn value_count(&self) -> usize {
        self.dimensions.iter().product()
    }

    /// The table's elements it holds.
    pub fn elements(&self) -> std::ops::Range<usize> {
        self.first..self.first + self.value_count()
    }
}

/// `q[2]` → (`q`, [2]); `J[1,3]` → (`J`, [1, 3]); `der(q[2])` → (`der(q)`, [2]); a scalar
/// name → (itself, []).
pub fn split_indices(name: &str) -> (String, Vec<usize>) {
    let Some(open) = name.find('[') else {
        return (name.to_string(), Vec::new());
    };
    let close = name[open..].find(']').map_or(name.len(), |k| open + k);
    let indices = name[open + 1..close]
        .split(',')
        .filter_map(|k| k.trim().parse().ok())
        .collect();
    (format!("{}{}", &name[..open], &name[close + 1..]), indices)
}

/// The table grouped into FMI 3.0 variables, in table order.
pub fn array_variables(table: &[Variable]) -> Vec<ArrayVariable> {
    let mut out: Vec<ArrayVariable> = Vec::new();
    for (at, v) in table.iter().enumerate() {
        let (name, indices) = split_indices(&v.name);
        match out.last_mut() {
            Some(last) if last.name == name && !indices.is_empty() => {
                // The last element's indices are the dimensions (1-based, row-major).
                last.dimensions = indices;
            }
            _ => out.push(ArrayVariable {
                name,
                first: at,
                dimensions: indices,
            }),
        }
    }
    out
}

/// The FMI 3.0 type an element of the table has: Float64 for Reals, Int64 for the
/// enumerations (FMI 3.0 reads and writes them through fmi3GetInt64/fmi3SetInt64), Int32 for
/// other Integers.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Fmi3Type {
    Float64,
    Int32,
    Int64,
}

/// The FMI 3.0 type of a table element.
pub fn fmi3_type(v: &Variable) -> Fmi3Type {
    match (v.kind, v.enumeration) {
        (Kind::Real, _) => Fmi3Type::Float64,
        (Kind::Integer, Some(_)) => Fmi3Type::Int64,
        (Kind::Integer, None) => Fmi3Type::Int32,
    }
}
