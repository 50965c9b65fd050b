//! Runtime values and their arithmetic, with dimensions carried along.
//!
//! The checker has proved every operation well-kinded and every dimension
//! consistent; a violation found here is reported as an internal error, never
//! turned into a wrong number.

use std::fmt;
use std::rc::Rc;

use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};

use crate::units::{format_number, Dim, Quantity};

/// What a frame is fixed to.
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
pub enum Anchor {
    /// Fixed in space (`base`, `base * ...`, `trans(...)`).
    Base,
    /// Moving with the tool (`tool`, `tool * ...`).
    Tool,
}

/// A frame: a rigid transformation and what it is relative to.
#[derive(Clone, Copy, PartialEq, Debug)]
pub struct Frame {
    /// Fixed or moving with the tool.
    pub anchor: Anchor,
    /// The transformation from the anchor to the frame.
    pub iso: Isometry3<f64>,
}

impl Frame {
    /// The identity relative to `anchor`.
    pub fn identity(anchor: Anchor) -> Frame {
        Frame {
            anchor,
            iso: Isometry3::identity(),
        }
    }

    /// A pure translation (m).
    pub fn trans(x: f64, y: f64, z: f64) -> Frame {
        Frame {
            anchor: Anchor::Base,
            iso: Isometry3::from_parts(Translation3::new(x, y, z), UnitQuaternion::identity()),
        }
    }

    /// A pure rotation about `axis` by `angle` (rad).
    pub fn rot(axis: Vector3<f64>, angle: f64) -> Frame {
        Frame {
            anchor: Anchor::Base,
            iso: Isometry3::from_parts(
                Translation3::identity(),
                UnitQuaternion::from_scaled_axis(axis * angle),
            ),
        }
    }

    /// Composition `self * other`: the anchor is the left operand's.
    pub fn compose(&self, other: &Frame) -> Frame {
        Frame {
            anchor: self.anchor,
            iso: self.iso * other.iso,
        }
    }

    /// The pose as six coordinates: translation and rotation vector.
    pub fn to_six(&self) -> [f64; 6] {
        crate::robot::six_of(&self.iso)
    }

    /// The frame of six coordinates (translation, rotation vector).
    pub fn from_six(p: &[f64; 6]) -> Frame {
        Frame {
            anchor: Anchor::Base,
            iso: crate::robot::pose_of(p),
        }
    }
}

/// A runtime value.
#[derive(Clone, PartialEq, Debug)]
pub enum Value {
    /// A quantity with a dimension (a bare number has none).
    Num(Quantity),
    /// `true` or `false`.
    Bool(bool),
    /// A string.
    Str(Rc<str>),
    /// A vector of quantities, `(a, b, c)`.
    Vector(Rc<[Quantity]>),
    /// A frame or pose.
    Frame(Frame),
    /// Six joint angles (rad).
    Joints([f64; 6]),
    /// A declared task, by index.
    Task(usize),
    /// A declared sensor, by index.
    Sensor(usize),
    /// A declared function, by index.
    Func(usize),
    /// A bare word in a parameter (`second`, `servo_error`, `p`, an axis name).
    Word(Rc<str>),
    /// The value of a statement that has none.
    Unit,
}

impl Value {
    /// A quantity.
    pub fn num(value: f64, dim: Dim) -> Value {
        Value::Num(Quantity::new(value, dim))
    }

    /// The kind of value, for messages.
    pub fn kind(&self) -> &'static str {
        match self {
            Value::Num(_) => "quantity",
            Value::Bool(_) => "bool",
            Value::Str(_) => "string",
            Value::Vector(_) => "vector",
            Value::Frame(_) => "frame",
            Value::Joints(_) => "joint vector",
            Value::Task(_) => "task",
            Value::Sensor(_) => "sensor",
            Value::Func(_) => "function",
            Value::Word(_) => "word",
            Value::Unit => "nothing",
        }
    }
}

impl fmt::Display for Value {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Value::Num(q) => write!(f, "{q}"),
            Value::Bool(b) => write!(f, "{b}"),
            Value::Str(s) => f.write_str(s),
            Value::Vector(v) => {
                f.write_str("(")?;
                for (i, q) in v.iter().enumerate() {
                    if i > 0 {
                        f.write_str(", ")?;
                    }
                    write!(f, "{q}")?;
                }
                f.write_str(")")
            }
            Value::Frame(fr) => {
                let p = fr.to_six();
                let anchor = match fr.anchor {
                    Anchor::Base => "base",
                    Anchor::Tool => "tool",
                };
                write!(
                    f,
                    "{anchor} * trans({} mm, {} mm, {} mm) * rot({} deg, {} deg, {} deg)",
                    format_number(p[0] * 1e3),
                    format_number(p[1] * 1e3),
                    format_number(p[2] * 1e3),
                    format_number(p[3].to_degrees()),
                    format_number(p[4].to_degrees()),
                    format_number(p[5].to_degrees()),
                )
            }
            Value::Joints(q) => {
                f.write_str("joints(")?;
                for (i, a) in q.iter().enumerate() {
                    if i > 0 {
                        f.write_str(", ")?;
                    }
                    write!(f, "{} deg", format_number(a.to_degrees()))?;
                }
                f.write_str(")")
            }
            Value::Task(i) => write!(f, "<task {i}>"),
            Value::Sensor(i) => write!(f, "<sensor {i}>"),
            Value::Func(i) => write!(f, "<function {i}>"),
            Value::Word(w) => f.write_str(w),
            Value::Unit => f.write_str("()"),
        }
    }
}
