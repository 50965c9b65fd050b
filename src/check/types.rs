//! The kinds of values the checker tracks, and how they read in messages.
//!
//! [`Ty::Unknown`] stands for a value whose kind could not be found because of
//! an error already reported; every rule accepts it silently so one mistake
//! gives one diagnostic. Dimension arithmetic here never overflows: exponents
//! that leave `i8` are reported as errors by the caller.

use std::fmt;

use super::builtins::SensorKind;
use crate::units::Dim;

/// The kind of a value, with the dimension of quantities.
#[derive(Clone, PartialEq, Eq, Hash, Debug)]
pub enum Ty {
    /// A number with a dimension (`Dim::NONE` for a bare number).
    Quantity(Dim),
    /// `true` or `false`.
    Bool,
    /// A string.
    Str,
    /// A vector `(a, b, c)` of quantities, one dimension per element.
    Vector(Vec<Dim>),
    /// A pose (frame).
    Frame,
    /// A joint vector (six angles).
    Joints,
    /// A task: the tasks (indices into the context's tasks) it may be;
    /// more than one when which is known only when the program runs (a
    /// function returning one of several, a variable assigned another
    /// task).
    Task(TaskSet),
    /// A sensor.
    Sensor(SensorKind),
    /// A function.
    Function,
    /// What a call that returns nothing gives.
    Nothing,
    /// Not known because of an earlier error; accepted everywhere.
    Unknown,
}

impl Ty {
    /// True for [`Ty::Unknown`].
    pub fn is_unknown(&self) -> bool {
        matches!(self, Ty::Unknown)
    }

    /// The dimension, for a quantity.
    pub fn dim(&self) -> Option<Dim> {
        match self {
            Ty::Quantity(d) => Some(*d),
            _ => None,
        }
    }
}

impl fmt::Display for Ty {
    /// Writes the kind with an article, as in "expected a force (N)".
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Ty::Quantity(d) => f.write_str(&describe_dim(*d)),
            Ty::Bool => f.write_str("a truth value (bool)"),
            Ty::Str => f.write_str("a string"),
            Ty::Vector(dims) => {
                let parts: Vec<String> = dims.iter().map(|d| unit_text(*d)).collect();
                write!(f, "a vector ({})", parts.join(", "))
            }
            Ty::Frame => f.write_str("a frame"),
            Ty::Joints => f.write_str("a joint vector"),
            Ty::Task(_) => f.write_str("a task"),
            Ty::Sensor(k) => write!(f, "a {} sensor", k.name()),
            Ty::Function => f.write_str("a function"),
            Ty::Nothing => f.write_str("no value"),
            Ty::Unknown => f.write_str("an unknown value"),
        }
    }
}

/// The tasks a value may be, by index into the context's tasks: sorted,
/// without repetition, never empty.
#[derive(Clone, PartialEq, Eq, Hash, Debug)]
pub struct TaskSet(Vec<usize>);

impl TaskSet {
    /// Task `i` alone.
    pub fn one(i: usize) -> TaskSet {
        TaskSet(vec![i])
    }

    /// The task, when there is only one.
    pub fn single(&self) -> Option<usize> {
        match self.0.as_slice() {
            [i] => Some(*i),
            _ => None,
        }
    }

    /// The tasks, in declaration order.
    pub fn tasks(&self) -> &[usize] {
        &self.0
    }

    /// True if every task of `other` is one of these.
    pub fn holds(&self, other: &TaskSet) -> bool {
        other.0.iter().all(|i| self.0.binary_search(i).is_ok())
    }

    /// The tasks of both.
    pub fn union(&self, other: &TaskSet) -> TaskSet {
        let mut all: Vec<usize> = self.0.iter().chain(&other.0).copied().collect();
        all.sort_unstable();
        all.dedup();
        TaskSet(all)
    }
}

/// The name of a dimension in words, if it has one ("force", "length").
pub fn dim_word(d: Dim) -> Option<&'static str> {
    const WORDS: &[(Dim, &str)] = &[
        (Dim::NONE, "number"),
        (Dim::LENGTH, "length"),
        (Dim::MASS, "mass"),
        (Dim::TIME, "time"),
        (Dim::ANGLE, "angle"),
        (Dim::FORCE, "force"),
        (Dim::TORQUE, "torque"),
        (Dim::RATE, "rate"),
        (Dim::VELOCITY, "velocity"),
        (Dim::ACCELERATION, "acceleration"),
        (Dim::ANGULAR_VELOCITY, "angular velocity"),
        (Dim::ANGULAR_ACCELERATION, "angular acceleration"),
        (Dim::STIFFNESS, "stiffness"),
        (Dim::ROTATIONAL_STIFFNESS, "rotational stiffness"),
    ];
    WORDS.iter().find(|(w, _)| *w == d).map(|(_, n)| *n)
}

/// The unit of a dimension as written in fprog ("N", "m/s^2"; "1" for none).
pub fn unit_text(d: Dim) -> String {
    if d.is_none() {
        "1".to_string()
    } else {
        d.to_string()
    }
}

/// A dimension with an article and its unit: "a force (N)", "an angle
/// (rad)", "a number (no unit)", "a quantity in m/(N*s)".
pub fn describe_dim(d: Dim) -> String {
    match dim_word(d) {
        Some("number") => "a number (no unit)".to_string(),
        Some(word) => {
            let article = if word.starts_with(['a', 'e', 'i', 'o', 'u']) {
                "an"
            } else {
                "a"
            };
            format!("{article} {word} ({d})")
        }
        None => format!("a quantity in {d}"),
    }
}

/// The product of two dimensions, `None` if an exponent overflows.
pub fn dim_mul(a: Dim, b: Dim) -> Option<Dim> {
    Some(Dim::new(
        a.length.checked_add(b.length)?,
        a.mass.checked_add(b.mass)?,
        a.time.checked_add(b.time)?,
        a.angle.checked_add(b.angle)?,
    ))
}

/// A dimension to an integer power, `None` if an exponent overflows.
pub fn dim_pow(a: Dim, k: i64) -> Option<Dim> {
    let k = i8::try_from(k).ok()?;
    Some(Dim::new(
        a.length.checked_mul(k)?,
        a.mass.checked_mul(k)?,
        a.time.checked_mul(k)?,
        a.angle.checked_mul(k)?,
    ))
}

/// The quotient of two dimensions, `None` if an exponent overflows.
pub fn dim_div(a: Dim, b: Dim) -> Option<Dim> {
    dim_mul(a, dim_pow(b, -1)?)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn describes_dimensions_with_their_units() {
        assert_eq!(describe_dim(Dim::FORCE), "a force (N)");
        assert_eq!(describe_dim(Dim::ANGLE), "an angle (rad)");
        assert_eq!(describe_dim(Dim::NONE), "a number (no unit)");
        assert_eq!(
            describe_dim(Dim::LENGTH.div(Dim::FORCE.mul(Dim::TIME))),
            "a quantity in m/(N*s)"
        );
    }

    #[test]
    fn overflowing_exponents_are_refused() {
        assert_eq!(dim_pow(Dim::LENGTH, 200), None);
        assert_eq!(dim_pow(Dim::new(100, 0, 0, 0), 2), None);
        assert_eq!(dim_div(Dim::NONE, Dim::new(-128, 0, 0, 0)), None);
    }
}
