//! The world a program declares for a simulation to touch: springs along an
//! axis and planes, with their stiffness law ([`ContactLaw`]) and, on
//! planes, a deterministic vibration ([`Vibration`]). This is the
//! description only; what the tool feels is the simulator's
//! (`crate::sim::world`). The interpreter builds and changes it (`world { }`,
//! `table.stiffness = ...`) without knowing the simulator.

use nalgebra::Vector3;

/// How the pressing force grows with the depth `d` of contact: linear
/// `k * d` (exponent 1), or progressive `k * d0 * (d / d0)^n` with the
/// reference depth `d0` at which the force is `k * d0`, so that `k` keeps
/// its unit (N/m, Nm/rad) whatever the exponent. An exponent of 1.5 is
/// Hertz's law for a sphere pressed into a flat surface.
#[derive(Clone, Copy, PartialEq, Debug)]
pub struct ContactLaw {
    /// The exponent n (1 or more).
    pub exponent: f64,
    /// The reference depth d0 (m, or rad on a rotational spring): the depth
    /// where the secant stiffness is the declared one.
    pub reference: f64,
}

impl ContactLaw {
    /// The linear law `k * d`.
    pub const LINEAR: ContactLaw = ContactLaw {
        exponent: 1.0,
        reference: DEFAULT_REFERENCE_DEPTH,
    };

    /// The pressing force (or torque) at depth `depth` > 0 with stiffness `k`.
    pub fn force(&self, stiffness: f64, depth: f64) -> f64 {
        if self.exponent == 1.0 {
            stiffness * depth
        } else {
            stiffness * self.reference * (depth / self.reference).powf(self.exponent)
        }
    }

    /// The local stiffness d force / d depth at depth `depth` >= 0 with
    /// stiffness `k` (N/m or Nm/rad): `k` for the linear law.
    pub fn stiffness_at(&self, stiffness: f64, depth: f64) -> f64 {
        if self.exponent == 1.0 {
            stiffness
        } else {
            stiffness * self.exponent * (depth.max(0.0) / self.reference).powf(self.exponent - 1.0)
        }
    }
}

/// The reference depth when none is declared: 1 mm (or 1 mrad).
pub const DEFAULT_REFERENCE_DEPTH: f64 = 1e-3;

/// A deterministic vibration added along a plane's normal while the tool is
/// in contact: `amplitude * sin(2 pi frequency t)`. The total normal force is
/// never below 0 (the surface still does not pull).
#[derive(Clone, Copy, PartialEq, Debug)]
pub struct Vibration {
    /// Amplitude (N).
    pub amplitude: f64,
    /// Frequency (Hz).
    pub frequency: f64,
}

impl Vibration {
    /// No vibration.
    pub const NONE: Vibration = Vibration {
        amplitude: 0.0,
        frequency: 0.0,
    };

    /// The force added at time `t` (s).
    pub fn at(&self, t: f64) -> f64 {
        if self.amplitude == 0.0 {
            0.0
        } else {
            self.amplitude * (std::f64::consts::TAU * self.frequency * t).sin()
        }
    }
}

/// The geometry and stiffness of one world object.
#[derive(Clone, Copy, PartialEq, Debug)]
pub enum Shape {
    /// A 1-D spring along a base axis: pressed when the coordinate exceeds
    /// `at`, pushing back with `law.force(stiffness, p - at)`. On a rotational
    /// axis the coordinate is the tool's rotation about that base axis from
    /// its orientation at the start (see `crate::sim::world::Tool::rotation`) and the spring
    /// exerts a torque.
    Spring {
        /// The axis index 0..6 (x y z rx ry rz).
        axis: usize,
        /// Where contact starts (m or rad).
        at: f64,
        /// Stiffness (N/m or Nm/rad).
        stiffness: f64,
        /// Linear or progressive.
        law: ContactLaw,
    },
    /// A plane through `point` with outward `normal`; contact where the tool
    /// tip is behind it.
    Plane {
        /// A point on the surface (m).
        point: Vector3<f64>,
        /// Unit outward normal.
        normal: Vector3<f64>,
        /// Stiffness along the normal (N/m).
        stiffness: f64,
        /// Coulomb friction coefficient along the surface.
        friction: f64,
        /// Linear or progressive.
        law: ContactLaw,
        /// Vibration of the normal force in contact.
        vibration: Vibration,
    },
}

/// One object, optionally named in the program.
#[derive(Clone, PartialEq, Debug)]
pub struct Object {
    /// The name the program gave it (`table`), if any.
    pub name: Option<String>,
    /// Geometry and stiffness.
    pub shape: Shape,
}

/// All objects of a simulated world.
#[derive(Clone, PartialEq, Debug, Default)]
pub struct World {
    /// The objects in declaration order.
    pub objects: Vec<Object>,
}

impl World {
    /// The object with this name, or the only unnamed object of this kind
    /// (`spring`, `plane`) when `name` is the kind.
    pub fn find_mut(&mut self, name: &str) -> Option<&mut Object> {
        if let Some(i) = self
            .objects
            .iter()
            .position(|o| o.name.as_deref() == Some(name))
        {
            return self.objects.get_mut(i);
        }
        let mut unnamed = self
            .objects
            .iter_mut()
            .filter(|o| o.name.is_none() && o.shape.kind() == name);
        let first = unnamed.next()?;
        if unnamed.next().is_some() {
            return None;
        }
        Some(first)
    }
}

impl Shape {
    /// `spring` or `plane`.
    pub fn kind(&self) -> &'static str {
        match self {
            Shape::Spring { .. } => "spring",
            Shape::Plane { .. } => "plane",
        }
    }

    /// Moves the object `distance` (m) away from the tool (an injected
    /// `contact-away`): a spring's contact starts farther along its axis,
    /// a plane moves back along its outward normal.
    pub fn retreat(&mut self, distance: f64) {
        match self {
            Shape::Spring { at, .. } => *at += distance,
            Shape::Plane { point, normal, .. } => *point -= *normal * distance,
        }
    }

    /// The stiffness law of either kind.
    pub fn law_mut(&mut self) -> &mut ContactLaw {
        match self {
            Shape::Spring { law, .. } | Shape::Plane { law, .. } => law,
        }
    }
}
