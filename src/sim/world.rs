//! The simulated world the tool touches: springs along an axis and planes,
//! with contact loss (a contact pushes, never pulls) and optional surface
//! friction. Parameters can change while a program runs (disturbances).
//!
//! All forces are those the robot exerts on the world (LANGUAGE.md, "Sign
//! convention"), in base coordinates.

use nalgebra::Vector3;

use crate::control::Six;

/// The geometry and stiffness of one world object.
#[derive(Clone, Copy, PartialEq, Debug)]
pub enum Shape {
    /// A 1-D spring along a base axis: pressed when the coordinate exceeds
    /// `at`, pushing back with `stiffness * (p - at)`.
    Spring {
        /// The axis index 0..6 (x y z rx ry rz).
        axis: usize,
        /// Where contact starts (m or rad).
        at: f64,
        /// Stiffness (N/m or Nm/rad).
        stiffness: f64,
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

/// Below this sliding speed, friction is scaled down linearly (m/s), so that
/// a surface at rest does not chatter.
const FRICTION_SPEED: f64 = 1e-4;

/// All objects of a simulated world.
#[derive(Clone, PartialEq, Debug, Default)]
pub struct World {
    /// The objects in declaration order.
    pub objects: Vec<Object>,
}

impl World {
    /// The wrench the robot exerts on the world with its tool at the
    /// decoupled coordinates `p` (x y z and small rotations rx ry rz) moving
    /// with velocity `v` (both in base).
    pub fn wrench(&self, p: &Six, v: &Six) -> Six {
        let mut w = [0.0; 6];
        for o in &self.objects {
            match o.shape {
                Shape::Spring {
                    axis,
                    at,
                    stiffness,
                } => {
                    let depth = p[axis] - at;
                    if depth > 0.0 {
                        w[axis] += stiffness * depth;
                    }
                }
                Shape::Plane { .. } => {
                    let f = plane_force(
                        &o.shape,
                        &Vector3::new(p[0], p[1], p[2]),
                        &Vector3::new(v[0], v[1], v[2]),
                    );
                    for i in 0..3 {
                        w[i] += f[i];
                    }
                }
            }
        }
        w
    }

    /// The force a point tool tip at `tip` moving with `velocity` exerts on
    /// the planes of the world (springs act along their axis on the tip's
    /// translational coordinates).
    pub fn tip_force(&self, tip: &Vector3<f64>, velocity: &Vector3<f64>) -> Vector3<f64> {
        let mut f = Vector3::zeros();
        for o in &self.objects {
            match o.shape {
                Shape::Spring {
                    axis,
                    at,
                    stiffness,
                } if axis < 3 => {
                    let depth = tip[axis] - at;
                    if depth > 0.0 {
                        f[axis] += stiffness * depth;
                    }
                }
                Shape::Spring { .. } => {}
                Shape::Plane { .. } => f += plane_force(&o.shape, tip, velocity),
            }
        }
        f
    }

    /// The distance from `origin` along the unit direction `dir` to the
    /// nearest surface in front, 0 when already in contact, `None` when
    /// nothing is in front.
    pub fn distance(&self, origin: &Vector3<f64>, dir: &Vector3<f64>) -> Option<f64> {
        let mut best: Option<f64> = None;
        let mut consider = |d: f64| {
            best = Some(best.map_or(d, |b: f64| b.min(d)));
        };
        for o in &self.objects {
            let (point, normal) = match o.shape {
                Shape::Spring { axis, at, .. } if axis < 3 => {
                    let mut n = Vector3::zeros();
                    n[axis] = -1.0;
                    let mut p = Vector3::zeros();
                    p[axis] = at;
                    (p, n)
                }
                Shape::Spring { .. } => continue,
                Shape::Plane { point, normal, .. } => (point, normal),
            };
            let height = (origin - point).dot(&normal);
            if height <= 0.0 {
                consider(0.0);
                continue;
            }
            let approach = -dir.dot(&normal);
            if approach > 1e-12 {
                consider(height / approach);
            }
        }
        best
    }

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
}

fn plane_force(shape: &Shape, tip: &Vector3<f64>, velocity: &Vector3<f64>) -> Vector3<f64> {
    let Shape::Plane {
        point,
        normal,
        stiffness,
        friction,
    } = *shape
    else {
        return Vector3::zeros();
    };
    let depth = (point - tip).dot(&normal);
    if depth <= 0.0 {
        return Vector3::zeros();
    }
    let pressing = stiffness * depth;
    let mut f = -normal * pressing;
    if friction > 0.0 {
        let tangential = velocity - normal * velocity.dot(&normal);
        let speed = tangential.norm();
        if speed > 0.0 {
            let scale = friction * pressing / speed.max(FRICTION_SPEED);
            f += tangential * scale;
        }
    }
    f
}

#[cfg(test)]
mod tests {
    use super::*;

    fn spring(at: f64) -> World {
        World {
            objects: vec![Object {
                name: None,
                shape: Shape::Spring {
                    axis: 2,
                    at,
                    stiffness: 1000.0,
                },
            }],
        }
    }

    #[test]
    fn spring_pushes_and_never_pulls() {
        let w = spring(0.0);
        assert_eq!(
            w.wrench(&[0.0, 0.0, 0.001, 0.0, 0.0, 0.0], &[0.0; 6])[2],
            1.0
        );
        assert_eq!(
            w.wrench(&[0.0, 0.0, -0.001, 0.0, 0.0, 0.0], &[0.0; 6])[2],
            0.0
        );
    }

    #[test]
    fn table_pressed_from_above_is_minus_z() {
        let w = World {
            objects: vec![Object {
                name: Some("table".into()),
                shape: Shape::Plane {
                    point: Vector3::new(0.6, 0.0, 0.4),
                    normal: Vector3::z(),
                    stiffness: 12000.0,
                    friction: 0.0,
                },
            }],
        };
        let f = w.tip_force(&Vector3::new(0.6, 0.1, 0.399), &Vector3::zeros());
        assert!((f[2] + 12.0).abs() < 1e-9);
        let d = w
            .distance(&Vector3::new(0.6, 0.0, 0.41), &-Vector3::z())
            .unwrap();
        assert!((d - 0.01).abs() < 1e-12);
    }

    #[test]
    fn distance_to_a_spring_surface_along_z() {
        let w = spring(0.010);
        let d = w.distance(&Vector3::zeros(), &Vector3::z()).unwrap();
        assert!((d - 0.010).abs() < 1e-15);
        assert_eq!(
            w.distance(&Vector3::new(0.0, 0.0, 0.02), &Vector3::z()),
            Some(0.0)
        );
    }
}
