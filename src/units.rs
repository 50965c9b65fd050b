//! Physical dimensions and units of fprog quantities.
//!
//! A [`Dim`] is a vector of integer exponents over the base dimensions length,
//! mass, time and angle (SI, with the plane angle kept as a dimension of its own
//! so that a rotational axis can never be given a translational set point).
//! Force is `M·L·T⁻²`, torque `M·L²·T⁻²`. Values are always stored in SI base
//! units (m, kg, s, rad); [`unit`] converts a unit name into its scale and
//! dimension. The checker and the interpreter share this module, so a unit means
//! the same thing before and while a program runs.

use std::fmt;

mod param;

pub use param::ParamMessage;

/// Exponents of the base dimensions length, mass, time and angle.
#[derive(Clone, Copy, PartialEq, Eq, Hash, Debug, Default)]
pub struct Dim {
    /// Exponent of length (m).
    pub length: i8,
    /// Exponent of mass (kg).
    pub mass: i8,
    /// Exponent of time (s).
    pub time: i8,
    /// Exponent of plane angle (rad).
    pub angle: i8,
}

impl Dim {
    /// A pure number.
    pub const NONE: Dim = Dim::new(0, 0, 0, 0);
    /// Metre.
    pub const LENGTH: Dim = Dim::new(1, 0, 0, 0);
    /// Kilogram.
    pub const MASS: Dim = Dim::new(0, 1, 0, 0);
    /// Second.
    pub const TIME: Dim = Dim::new(0, 0, 1, 0);
    /// Radian.
    pub const ANGLE: Dim = Dim::new(0, 0, 0, 1);
    /// Newton, kg·m/s².
    pub const FORCE: Dim = Dim::new(1, 1, -2, 0);
    /// Newton-metre, kg·m²/s².
    pub const TORQUE: Dim = Dim::new(2, 1, -2, 0);
    /// 1/s: a frequency, a pole, a bandwidth.
    pub const RATE: Dim = Dim::new(0, 0, -1, 0);
    /// m/s.
    pub const VELOCITY: Dim = Dim::new(1, 0, -1, 0);
    /// m/s².
    pub const ACCELERATION: Dim = Dim::new(1, 0, -2, 0);
    /// rad/s.
    pub const ANGULAR_VELOCITY: Dim = Dim::new(0, 0, -1, 1);
    /// rad/s².
    pub const ANGULAR_ACCELERATION: Dim = Dim::new(0, 0, -2, 1);
    /// N/m.
    pub const STIFFNESS: Dim = Dim::new(0, 1, -2, 0);
    /// Nm/rad.
    pub const ROTATIONAL_STIFFNESS: Dim = Dim::new(2, 1, -2, -1);

    /// A dimension from its exponents of length, mass, time and angle.
    pub const fn new(length: i8, mass: i8, time: i8, angle: i8) -> Dim {
        Dim {
            length,
            mass,
            time,
            angle,
        }
    }

    /// The dimension of a product.
    pub const fn mul(self, other: Dim) -> Dim {
        Dim::new(
            self.length + other.length,
            self.mass + other.mass,
            self.time + other.time,
            self.angle + other.angle,
        )
    }

    /// The dimension of a quotient.
    pub const fn div(self, other: Dim) -> Dim {
        self.mul(other.powi(-1))
    }

    /// The dimension raised to an integer power.
    pub const fn powi(self, k: i8) -> Dim {
        Dim::new(
            self.length * k,
            self.mass * k,
            self.time * k,
            self.angle * k,
        )
    }

    /// The dimension of a square root, if every exponent is even.
    pub fn sqrt(self) -> Option<Dim> {
        let even = |e: i8| (e % 2 == 0).then_some(e / 2);
        Some(Dim::new(
            even(self.length)?,
            even(self.mass)?,
            even(self.time)?,
            even(self.angle)?,
        ))
    }

    /// True for a pure number.
    pub fn is_none(self) -> bool {
        self == Dim::NONE
    }
}

impl fmt::Display for Dim {
    /// Writes the dimension in the units a robot programmer reads: `N`, `N/m`,
    /// `m/s^2`, `Nm/rad`, falling back to SI base units.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if let Some(name) = NAMED.iter().find(|(d, _)| d == self).map(|(_, n)| n) {
            return f.write_str(name);
        }
        // Express mass·length·time⁻² as N where the force exponent allows.
        let mut rest = *self;
        let mut num: Vec<String> = Vec::new();
        let mut den: Vec<String> = Vec::new();
        let newtons = rest.mass;
        if newtons != 0 {
            rest = rest.div(Dim::FORCE.powi(newtons));
            push_power(&mut num, &mut den, "N", newtons);
        }
        push_power(&mut num, &mut den, "m", rest.length);
        push_power(&mut num, &mut den, "s", rest.time);
        push_power(&mut num, &mut den, "rad", rest.angle);
        match (num.is_empty(), den.is_empty()) {
            (true, true) => f.write_str("1 (no unit)"),
            (false, true) => f.write_str(&num.join("*")),
            (true, false) => write!(f, "1/{}", den_text(&den)),
            (false, false) => write!(f, "{}/{}", num.join("*"), den_text(&den)),
        }
    }
}

fn push_power(num: &mut Vec<String>, den: &mut Vec<String>, name: &str, exp: i8) {
    let term = |e: i8| {
        if e == 1 {
            name.to_string()
        } else {
            format!("{name}^{e}")
        }
    };
    match exp {
        0 => {}
        e if e > 0 => num.push(term(e)),
        e => den.push(term(-e)),
    }
}

fn den_text(den: &[String]) -> String {
    if den.len() == 1 {
        den[0].clone()
    } else {
        format!("({})", den.join("*"))
    }
}

/// Dimensions with a name of their own, shown instead of a product of powers.
const NAMED: &[(Dim, &str)] = &[
    (Dim::NONE, "1 (no unit)"),
    (Dim::LENGTH, "m"),
    (Dim::MASS, "kg"),
    (Dim::TIME, "s"),
    (Dim::ANGLE, "rad"),
    (Dim::FORCE, "N"),
    (Dim::TORQUE, "Nm"),
    (Dim::RATE, "1/s"),
    (Dim::VELOCITY, "m/s"),
    (Dim::ACCELERATION, "m/s^2"),
    (Dim::ANGULAR_VELOCITY, "rad/s"),
    (Dim::ANGULAR_ACCELERATION, "rad/s^2"),
    (Dim::STIFFNESS, "N/m"),
    (Dim::ROTATIONAL_STIFFNESS, "Nm/rad"),
];

/// A unit name's scale to SI base units and its dimension.
#[derive(Clone, Copy, PartialEq, Debug)]
pub struct Unit {
    /// Multiply a number in this unit by `scale` to get SI base units.
    pub scale: f64,
    /// The unit's dimension.
    pub dim: Dim,
}

/// Every unit name fprog knows, with its scale and dimension.
pub const UNITS: &[(&str, Unit)] = &[
    ("m", u(1.0, Dim::LENGTH)),
    ("cm", u(1e-2, Dim::LENGTH)),
    ("mm", u(1e-3, Dim::LENGTH)),
    ("um", u(1e-6, Dim::LENGTH)),
    ("rad", u(1.0, Dim::ANGLE)),
    ("mrad", u(1e-3, Dim::ANGLE)),
    ("deg", u(std::f64::consts::PI / 180.0, Dim::ANGLE)),
    ("s", u(1.0, Dim::TIME)),
    ("ms", u(1e-3, Dim::TIME)),
    ("us", u(1e-6, Dim::TIME)),
    ("min", u(60.0, Dim::TIME)),
    ("Hz", u(1.0, Dim::RATE)),
    ("N", u(1.0, Dim::FORCE)),
    ("kN", u(1e3, Dim::FORCE)),
    ("Nm", u(1.0, Dim::TORQUE)),
    ("Nmm", u(1e-3, Dim::TORQUE)),
    ("kg", u(1.0, Dim::MASS)),
    ("g", u(1e-3, Dim::MASS)),
];

const fn u(scale: f64, dim: Dim) -> Unit {
    Unit { scale, dim }
}

/// Looks up a unit by its exact name.
pub fn unit(name: &str) -> Option<Unit> {
    UNITS.iter().find(|(n, _)| *n == name).map(|(_, u)| *u)
}

/// The names of all known units, for suggestions.
pub fn unit_names() -> impl Iterator<Item = &'static str> {
    UNITS.iter().map(|(n, _)| *n)
}

/// A number with a dimension, in SI base units.
#[derive(Clone, Copy, PartialEq, Debug)]
pub struct Quantity {
    /// The value in SI base units (m, kg, s, rad).
    pub value: f64,
    /// The dimension.
    pub dim: Dim,
}

impl Quantity {
    /// A quantity from an SI value and a dimension.
    pub const fn new(value: f64, dim: Dim) -> Quantity {
        Quantity { value, dim }
    }

    /// A pure number.
    pub const fn number(value: f64) -> Quantity {
        Quantity::new(value, Dim::NONE)
    }
}

impl fmt::Display for Quantity {
    /// Writes the value in a unit a person reads: mm for lengths, ms for times,
    /// deg for angles, SI otherwise.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let (scale, name) = match self.dim {
            Dim::LENGTH => (1e-3, "mm".to_string()),
            Dim::TIME => (1e-3, "ms".to_string()),
            Dim::VELOCITY => (1e-3, "mm/s".to_string()),
            Dim::ANGLE => (std::f64::consts::PI / 180.0, "deg".to_string()),
            d if d.is_none() => (1.0, String::new()),
            d => (1.0, d.to_string()),
        };
        let v = self.value / scale;
        // a time of 1e308 s is not `inf ms`
        let (v, name) = if v.is_finite() || !self.value.is_finite() {
            (v, name)
        } else {
            (self.value, self.dim.to_string())
        };
        let text = format_number(v);
        if name.is_empty() {
            f.write_str(&text)
        } else if let Some(per) = name.strip_prefix("1/") {
            // `50/s`, as a program writes a rate, not `50 1/s`
            write!(f, "{text}/{per}")
        } else {
            write!(f, "{text} {name}")
        }
    }
}

/// Formats a number with up to six significant digits and no trailing zeros.
pub fn format_number(v: f64) -> String {
    if v == 0.0 || !v.is_finite() {
        return format!("{v}");
    }
    let magnitude = v.abs().log10().floor() as i32;
    if magnitude >= 15 {
        // `1e200`, not two hundred digits
        let s = format!("{v:.5e}");
        let (mantissa, exponent) = s.split_once('e').unwrap_or((&s, "0"));
        let mantissa = mantissa.trim_end_matches('0').trim_end_matches('.');
        return format!("{mantissa}e{exponent}");
    }
    let decimals = (5 - magnitude).clamp(0, 12) as usize;
    let s = format!("{v:.decimals$}");
    let s = if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s
    };
    if s == "-0" {
        "0".to_string()
    } else {
        s
    }
}

/// A number with every digit of a whole number up to 10^17 shown
/// (`9007199254740994`, not `9.0072e15`), a larger or smaller one as
/// [`format_number`] shows it.
pub fn format_exact(v: f64) -> String {
    if v.abs() < 1e17 && v.fract() == 0.0 {
        format!("{v}")
    } else {
        format_number(v)
    }
}

/// A number as [`format_number`] shows it, but one too small for its
/// decimals in short (`1e-300`, not `0`).
pub fn format_number_short(v: f64) -> String {
    let shown = format_number(v);
    if shown == "0" && v != 0.0 {
        format!("{v:e}")
    } else {
        shown
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn newton_is_kilogram_metre_per_second_squared() {
        let kg = unit("kg").unwrap().dim;
        let m = unit("m").unwrap().dim;
        let s = unit("s").unwrap().dim;
        assert_eq!(kg.mul(m).div(s.powi(2)), unit("N").unwrap().dim);
        assert_eq!(unit("Nm").unwrap().dim, Dim::FORCE.mul(Dim::LENGTH));
    }

    #[test]
    fn gain_of_the_proportional_baseline_is_metres_per_newton_second() {
        // kp = 0.5 * omega / ks: (1/s) / (N/m)
        let kp = Dim::RATE.div(Dim::STIFFNESS);
        assert_eq!(kp.to_string(), "m/(N*s)");
    }

    #[test]
    fn a_quantity_too_large_for_its_familiar_unit_is_said_in_si() {
        assert_eq!(Quantity::new(1e308, Dim::TIME).to_string(), "1e308 s");
        assert_eq!(Quantity::new(1e308, Dim::LENGTH).to_string(), "1e308 m");
        assert_eq!(
            Quantity::new(f64::INFINITY, Dim::TIME).to_string(),
            "inf ms"
        );
    }

    #[test]
    fn display_uses_familiar_names() {
        assert_eq!(Dim::STIFFNESS.to_string(), "N/m");
        assert_eq!(Dim::ROTATIONAL_STIFFNESS.to_string(), "Nm/rad");
        assert_eq!(Dim::new(0, 0, -3, 0).to_string(), "1/s^3");
        assert_eq!(Quantity::new(0.0105, Dim::LENGTH).to_string(), "10.5 mm");
        assert_eq!(Quantity::new(2.0, Dim::FORCE).to_string(), "2 N");
    }

    #[test]
    fn huge_numbers_print_with_an_exponent() {
        assert_eq!(format_number(1e200), "1e200");
        assert_eq!(format_number(-2.5e16), "-2.5e16");
        assert_eq!(format_number(123456.0), "123456");
    }

    #[test]
    fn rates_print_as_programs_write_them() {
        assert_eq!(Quantity::new(5000.0, Dim::RATE).to_string(), "5000/s");
        let per_newton_second = Dim::RATE.div(Dim::FORCE);
        assert_eq!(Quantity::new(2.0, per_newton_second).to_string(), "2/(N*s)");
    }

    #[test]
    fn square_root_needs_even_exponents() {
        assert_eq!(Dim::LENGTH.powi(2).sqrt(), Some(Dim::LENGTH));
        assert_eq!(Dim::LENGTH.sqrt(), None);
    }
}
