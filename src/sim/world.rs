//! The simulated world the tool touches: springs along an axis and planes,
//! with contact loss (a contact pushes, never pulls), optional surface
//! friction, a linear or progressive stiffness law ([`ContactLaw`]), and on
//! planes a deterministic vibration of the contact force ([`Vibration`], the
//! process vibration of grinding). The tool tip is a point or a sphere
//! ([`Tool::radius`]). Parameters can change while a program runs
//! (disturbances).
//!
//! All forces are those the robot exerts on the world (LANGUAGE.md, "Sign
//! convention"), in base coordinates; torques are taken about the tool tip
//! (the tool centre point). Evaluating the world allocates nothing.
//!
//! Invariant: with the defaults (linear law, no vibration, a point tip) every
//! force is computed by the same floating-point operations as before these
//! extensions, so traces of existing programs do not change.

use nalgebra::Vector3;

use crate::control::Six;

pub use crate::spec::world::{
    ContactLaw, Object, Shape, Vibration, World, DEFAULT_REFERENCE_DEPTH,
};

/// What the world sees of the tool now, all in base.
///
/// A sphere tip of radius `r` ends at the tool tip: its centre is `r`
/// behind the tip along the tool's z axis, so that with the tool
/// perpendicular to a surface the sphere touches it exactly where a point
/// tip would, and tilting the tool moves the contact point off the tool axis.
#[derive(Clone, Copy, PartialEq, Debug)]
pub struct Tool {
    /// The tool tip, the tool centre point (m).
    pub tip: Vector3<f64>,
    /// The tool's z axis (unit).
    pub z_axis: Vector3<f64>,
    /// The tool's rotation from its orientation at the start, as a rotation
    /// vector (rad): the coordinates rotational springs act on.
    pub rotation: Vector3<f64>,
    /// The tip's velocity (m/s), for friction.
    pub velocity: Vector3<f64>,
    /// The radius of a sphere tip (m); 0 for a point.
    pub radius: f64,
}

/// An object's stiffness where the tool touches it
/// ([`World::stiffness_near`]).
#[derive(Clone, Copy, PartialEq, Debug)]
pub struct Stiffness {
    /// The object's index in the world.
    pub object: usize,
    /// Its local stiffness (N/m; Nm/rad for a rotational spring).
    pub stiffness: f64,
    /// The unit direction (base) of its force, or of its torque.
    pub direction: Vector3<f64>,
    /// From the tool tip to where the force acts (m; zero for a torque).
    pub lever: Vector3<f64>,
    /// A torque about `direction`, not a force along it.
    pub rotational: bool,
}

/// The decoupled plant's world when it is springs with the linear law
/// only, its usual world: each spring's axis, position and stiffness, in
/// the objects' order, so that [`Springs::wrench`] runs [`World::wrench`]'s
/// operations without matching shapes or laws. Built in `new` with room
/// for the world's objects; [`Springs::refresh`] after the world changed.
#[derive(Clone, Debug)]
pub struct Springs {
    springs: Vec<LinearSpring>,
    /// Whether every object is a linear spring on one of the six axes and
    /// they fit in `springs`; else [`World::wrench`] applies.
    only: bool,
}

/// A spring of [`Springs`]: `axis` < 6.
#[derive(Clone, Copy, Debug)]
struct LinearSpring {
    axis: usize,
    at: f64,
    stiffness: f64,
}

impl Springs {
    /// The springs of `world`, with room for as many as it has objects.
    pub fn new(world: &World) -> Springs {
        let mut springs = Springs {
            springs: Vec::with_capacity(world.objects.len()),
            only: false,
        };
        springs.refresh(world);
        springs
    }

    /// Takes the springs of `world` again; allocates nothing (a world of
    /// more objects than there is room for takes [`World::wrench`]).
    pub fn refresh(&mut self, world: &World) {
        self.springs.clear();
        self.only = world.objects.len() <= self.springs.capacity();
        for o in &world.objects {
            match o.shape {
                Shape::Spring {
                    axis,
                    at,
                    stiffness,
                    law,
                } if axis < 6 && law.exponent == 1.0 && self.only => {
                    self.springs.push(LinearSpring {
                        axis,
                        at,
                        stiffness,
                    });
                }
                _ => self.only = false,
            }
        }
    }

    /// [`World::wrench`] of `world`, whose springs these are: for a
    /// world of linear springs the same operations in the same order (the
    /// linear law's `stiffness * depth`), the time not needed.
    #[inline(always)]
    pub fn wrench(&self, world: &World, p: &Six, v: &Six, t: impl FnOnce() -> f64) -> Six {
        let mut w = [0.0; 6];
        self.wrench_into(&mut w, world, p, v, t);
        w
    }

    /// [`Springs::wrench`] into `w` (the tick's wrench stays where the
    /// sensor reads it, rather than copied out of a return value).
    #[inline(always)]
    pub fn wrench_into(
        &self,
        w: &mut Six,
        world: &World,
        p: &Six,
        v: &Six,
        t: impl FnOnce() -> f64,
    ) {
        if !self.only {
            *w = world.wrench(p, v, t());
            return;
        }
        *w = [0.0; 6];
        for s in &self.springs {
            let depth = p[s.axis] - s.at;
            // (NaN is not pressed either)
            if depth > 0.0 {
                w[s.axis] += s.stiffness * depth;
            }
        }
    }
}

/// Below this sliding speed, friction is scaled down linearly (m/s), so that
/// a surface at rest does not chatter.
const FRICTION_SPEED: f64 = 1e-4;

impl World {
    /// The wrench the robot exerts on the world with its tool at the
    /// decoupled coordinates `p` (x y z and small rotations rx ry rz) moving
    /// with velocity `v` (both in base), at time `t` (s). The decoupled
    /// plant's tool is a point parallel to base.
    ///
    /// [`World::tool_wrench`] of that tool to the bit, without its
    /// geometry: a point's centre is its tip (`tip - z * 0` is `tip`), a
    /// spring's depth along its axis is `p[axis] - at` (the general form's
    /// `+ radius` of `+0.0` changes only the sign of a zero depth, which
    /// presses no more than any depth `<= 0`), and a point exerts no torque
    /// about itself. Springs, the decoupled plant's usual world, cost a
    /// compare each; a plane is [`plane_force`] as there.
    #[inline]
    pub fn wrench(&self, p: &Six, v: &Six, t: f64) -> Six {
        let mut w = [0.0; 6];
        for o in &self.objects {
            match o.shape {
                Shape::Spring {
                    axis,
                    at,
                    stiffness,
                    law,
                } => {
                    let depth = p[axis] - at;
                    // (NaN is not pressed either)
                    if depth > 0.0 {
                        w[axis] += law.force(stiffness, depth);
                    }
                }
                Shape::Plane { .. } => {
                    if let Some(force) = point_plane_force(&o.shape, p, v, t) {
                        for i in 0..3 {
                            w[i] += force[i];
                        }
                    }
                }
            }
        }
        w
    }

    /// The wrench `[force; torque]` the tool exerts on the world at time `t`
    /// (s), in base, the torque about the tool tip: for each contact the
    /// moment of its force about the tip (lever from the tip to the contact
    /// point on the sphere; none for a point tip), plus the torques of
    /// rotational springs.
    pub fn tool_wrench(&self, tool: &Tool, t: f64) -> Six {
        let mut w = [0.0; 6];
        let centre = tool.tip - tool.z_axis * tool.radius;
        for o in &self.objects {
            let (force, contact) = match o.shape {
                Shape::Spring {
                    axis,
                    at,
                    stiffness,
                    law,
                } if axis < 3 => {
                    // the point of the sphere farthest along the axis
                    let depth = centre[axis] + tool.radius - at;
                    if depth.is_nan() || depth <= 0.0 {
                        continue;
                    }
                    let f = law.force(stiffness, depth);
                    // Straight into the array: a vector written by index
                    // and read whole stalls the cycle (store forwarding).
                    w[axis] += f;
                    if tool.radius == 0.0 {
                        continue;
                    }
                    let mut force = Vector3::zeros();
                    force[axis] = f;
                    let mut contact = centre;
                    contact[axis] += tool.radius;
                    let torque = (contact - tool.tip).cross(&force);
                    for i in 0..3 {
                        w[3 + i] += torque[i];
                    }
                    continue;
                }
                Shape::Spring {
                    axis,
                    at,
                    stiffness,
                    law,
                } => {
                    let depth = tool.rotation[axis - 3] - at;
                    if depth > 0.0 {
                        w[axis] += law.force(stiffness, depth);
                    }
                    continue;
                }
                Shape::Plane { .. } => match plane_force(&o.shape, &centre, tool, t) {
                    Some(contact) => contact,
                    None => continue,
                },
            };
            for i in 0..3 {
                w[i] += force[i];
            }
            if tool.radius > 0.0 {
                let torque = (contact - tool.tip).cross(&force);
                for i in 0..3 {
                    w[3 + i] += torque[i];
                }
            }
        }
        w
    }

    /// Calls `visit` with every object the tool touches or is within `gap`
    /// of touching (m; the second, rad, for a rotational spring): its index, the
    /// local stiffness it has (or will have `gap` deeper than now), and
    /// the direction of its force, with the lever from the tool tip to where
    /// the force acts. What the simulated arm checks its sub-step against
    /// ([`crate::sim::arm`]).
    pub fn stiffness_near(&self, tool: &Tool, gaps: [f64; 2], mut visit: impl FnMut(Stiffness)) {
        let centre = tool.tip - tool.z_axis * tool.radius;
        for (object, o) in self.objects.iter().enumerate() {
            let (depth, stiffness, law, direction, point, rotational) = match o.shape {
                Shape::Spring {
                    axis,
                    at,
                    stiffness,
                    law,
                } if axis < 3 => {
                    let mut point = centre;
                    point[axis] += tool.radius;
                    let mut e = Vector3::zeros();
                    e[axis] = 1.0;
                    (point[axis] - at, stiffness, law, e, point, false)
                }
                Shape::Spring {
                    axis,
                    at,
                    stiffness,
                    law,
                } => {
                    let mut e = Vector3::zeros();
                    e[axis - 3] = 1.0;
                    (
                        tool.rotation[axis - 3] - at,
                        stiffness,
                        law,
                        e,
                        tool.tip,
                        true,
                    )
                }
                Shape::Plane {
                    point,
                    normal,
                    stiffness,
                    law,
                    ..
                } => {
                    let (depth, contact) = plane_contact(&point, &normal, &centre, tool.radius);
                    (depth, stiffness, law, normal, contact, false)
                }
            };
            let gap = gaps[usize::from(rotational)];
            if depth.is_nan() || depth <= -gap {
                continue;
            }
            visit(Stiffness {
                object,
                stiffness: law.stiffness_at(stiffness, depth.max(0.0) + gap),
                direction,
                lever: point - tool.tip,
                rotational,
            });
        }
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
}

/// The decoupled plant's tool at the coordinates `p` moving with `v`: a
/// point parallel to base.
fn point_tool_at(p: &Six, v: &Six) -> Tool {
    Tool {
        tip: Vector3::new(p[0], p[1], p[2]),
        z_axis: Vector3::z(),
        rotation: Vector3::new(p[3], p[4], p[5]),
        velocity: Vector3::new(v[0], v[1], v[2]),
        radius: 0.0,
    }
}

/// The force of a plane on the decoupled plant's point tool at `p` moving
/// with `v` (see [`World::wrench`]); out of line, so that the tick of a
/// world of springs stays small and `tool_wrench` keeps [`plane_force`]
/// inlined.
#[inline(never)]
fn point_plane_force(shape: &Shape, p: &Six, v: &Six, t: f64) -> Option<Vector3<f64>> {
    let tool = point_tool_at(p, v);
    plane_force(shape, &tool.tip, &tool, t).map(|(force, _)| force)
}

/// The force of a plane on a tool whose sphere (or point) has its centre at
/// `centre`, and the contact point: the point of the sphere deepest behind
/// the surface. `None` without contact.
#[inline(always)]
fn plane_force(
    shape: &Shape,
    centre: &Vector3<f64>,
    tool: &Tool,
    t: f64,
) -> Option<(Vector3<f64>, Vector3<f64>)> {
    let Shape::Plane {
        point,
        normal,
        stiffness,
        friction,
        law,
        vibration,
    } = *shape
    else {
        return None;
    };
    let (depth, contact) = plane_contact(&point, &normal, centre, tool.radius);
    if depth.is_nan() || depth <= 0.0 {
        return None;
    }
    let pressing = (law.force(stiffness, depth) + vibration.at(t)).max(0.0);
    let mut f = -normal * pressing;
    if friction > 0.0 {
        let velocity = tool.velocity;
        let tangential = velocity - normal * velocity.dot(&normal);
        let speed = tangential.norm();
        if speed > 0.0 {
            let scale = friction * pressing / speed.max(FRICTION_SPEED);
            f += tangential * scale;
        }
    }
    Some((f, contact))
}

/// How deep a sphere of `radius` about `centre` is behind the plane
/// through `point` with the unit `normal`, and the point of it deepest
/// in (the contact point).
#[inline(always)]
fn plane_contact(
    point: &Vector3<f64>,
    normal: &Vector3<f64>,
    centre: &Vector3<f64>,
    radius: f64,
) -> (f64, Vector3<f64>) {
    (
        (point - centre).dot(normal) + radius,
        centre - normal * radius,
    )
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
                    law: ContactLaw::LINEAR,
                },
            }],
        }
    }

    fn table(stiffness: f64, law: ContactLaw, vibration: Vibration) -> World {
        World {
            objects: vec![Object {
                name: Some("table".into()),
                shape: Shape::Plane {
                    point: Vector3::new(0.6, 0.0, 0.4),
                    normal: Vector3::z(),
                    stiffness,
                    friction: 0.0,
                    law,
                    vibration,
                },
            }],
        }
    }

    fn point_tool(tip: Vector3<f64>) -> Tool {
        Tool {
            tip,
            z_axis: -Vector3::z(),
            rotation: Vector3::zeros(),
            velocity: Vector3::zeros(),
            radius: 0.0,
        }
    }

    #[test]
    fn spring_pushes_and_never_pulls() {
        let w = spring(0.0);
        assert_eq!(
            w.wrench(&[0.0, 0.0, 0.001, 0.0, 0.0, 0.0], &[0.0; 6], 0.0)[2],
            1.0
        );
        assert_eq!(
            w.wrench(&[0.0, 0.0, -0.001, 0.0, 0.0, 0.0], &[0.0; 6], 0.0)[2],
            0.0
        );
    }

    #[test]
    fn table_pressed_from_above_is_minus_z() {
        let w = table(12000.0, ContactLaw::LINEAR, Vibration::NONE);
        let f = w.tool_wrench(&point_tool(Vector3::new(0.6, 0.1, 0.399)), 0.0);
        assert!((f[2] + 12.0).abs() < 1e-9);
        // a point tip exerts no torque about itself
        assert_eq!(&f[3..], &[0.0; 3]);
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

    #[test]
    fn progressive_law_keeps_the_stiffness_at_the_reference_depth() {
        let law = ContactLaw {
            exponent: 1.5,
            reference: 0.002,
        };
        // k d0 (d / d0)^n: at d0 the force is k d0 = 2 N ...
        assert!((law.force(1000.0, 0.002) - 2.0).abs() < 1e-12);
        // ... at 4 d0 it is 2 N * 4^1.5 = 16 N, at d0 / 4 it is 2 N / 8
        assert!((law.force(1000.0, 0.008) - 16.0).abs() < 1e-12);
        assert!((law.force(1000.0, 0.0005) - 0.25).abs() < 1e-12);
        // the linear law is k d whatever the reference depth
        let linear = ContactLaw {
            exponent: 1.0,
            reference: 0.5,
        };
        assert_eq!(linear.force(1000.0, 0.003), 1000.0 * 0.003);
        let w = table(1000.0, law, Vibration::NONE);
        let f = w.tool_wrench(&point_tool(Vector3::new(0.6, 0.0, 0.392)), 0.0);
        assert!((f[2] + 16.0).abs() < 1e-9, "{f:?}");
    }

    #[test]
    fn vibration_adds_along_the_normal_in_contact_only_and_never_pulls() {
        let v = Vibration {
            amplitude: 2.0,
            frequency: 40.0,
        };
        let w = table(1000.0, ContactLaw::LINEAR, v);
        let pressed = point_tool(Vector3::new(0.6, 0.0, 0.397));
        // a quarter period after t = 0 the sine is at its peak: 3 N + 2 N
        let f = w.tool_wrench(&pressed, 1.0 / 160.0);
        assert!((f[2] + 5.0).abs() < 1e-9, "{f:?}");
        let f = w.tool_wrench(&pressed, 3.0 / 160.0);
        assert!((f[2] + 1.0).abs() < 1e-9, "{f:?}");
        // out of contact nothing
        let free = point_tool(Vector3::new(0.6, 0.0, 0.401));
        assert_eq!(w.tool_wrench(&free, 1.0 / 160.0), [0.0; 6]);
        // barely pressed, the trough of the vibration does not pull
        let light = point_tool(Vector3::new(0.6, 0.0, 0.3995));
        assert_eq!(w.tool_wrench(&light, 3.0 / 160.0)[2], 0.0);
    }

    /// A sphere tip of 10 mm on a tool tilted by 30 degrees about base x
    /// from pointing straight down, its tip 1 mm above the table (z 0.4 m).
    /// By hand: z_tool = (0, sin 30, -cos 30) = (0, 0.5, -0.8660), centre =
    /// tip - r z_tool = tip + (0, -5, 8.660) mm, height of the centre above
    /// the table 9.660 mm, depth 10 - 9.660 = 0.340 mm, force on the table
    /// -1000 N/m * 0.340 mm = -0.340 N along z, contact point centre - r z =
    /// tip + (0, -5, -1.340) mm, torque about the tip (lever x force) =
    /// (ly fz - lz fy, lz fx - lx fz, lx fy - ly fx) = (-5 mm * -0.340 N, 0,
    /// 0) = (1.699e-3, 0, 0) Nm.
    #[test]
    fn sphere_tip_touches_early_and_exerts_a_torque_about_the_tip() {
        let w = table(1000.0, ContactLaw::LINEAR, Vibration::NONE);
        let angle = 30f64.to_radians();
        let tool = Tool {
            tip: Vector3::new(0.6, 0.0, 0.401),
            z_axis: Vector3::new(0.0, angle.sin(), -angle.cos()),
            rotation: Vector3::zeros(),
            velocity: Vector3::zeros(),
            radius: 0.010,
        };
        let f = w.tool_wrench(&tool, 0.0);
        let depth = 0.010 - (0.001 + 0.010 * angle.cos());
        assert!((depth - 0.000_339_746).abs() < 1e-9);
        assert!((f[2] + 1000.0 * depth).abs() < 1e-12, "{f:?}");
        assert_eq!((f[0], f[1]), (0.0, 0.0));
        let torque_x = -0.005 * -(1000.0 * depth);
        assert!((f[3] - torque_x).abs() < 1e-12, "{f:?}");
        assert!((f[3] - 1.698_73e-3).abs() < 1e-8, "{f:?}");
        assert_eq!((f[4], f[5]), (0.0, 0.0));
        // the same tip as a point is not in contact
        let point = Tool {
            radius: 0.0,
            ..tool
        };
        assert_eq!(w.tool_wrench(&point, 0.0), [0.0; 6]);
    }

    #[test]
    fn sphere_on_a_spring_touches_with_its_far_side() {
        let w = spring(0.010);
        let tool = Tool {
            tip: Vector3::new(0.0, 0.0, 0.008),
            z_axis: Vector3::x(),
            rotation: Vector3::zeros(),
            velocity: Vector3::zeros(),
            radius: 0.005,
        };
        // centre (-5, 0, 8) mm, farthest along z at 13 mm: 3 mm deep, 3 N;
        // lever from the tip (-5, 0, 5) mm, torque = lever x (0, 0, 3 N)
        // = (0 * 3 - 5e-3 * 0, 5e-3 * 0 - (-5e-3) * 3, 0) = (0, 0.015, 0)
        let f = w.tool_wrench(&tool, 0.0);
        assert!((f[2] - 3.0).abs() < 1e-12, "{f:?}");
        assert!((f[4] - 0.015).abs() < 1e-12, "{f:?}");
        assert_eq!((f[3], f[5]), (0.0, 0.0));
    }

    #[test]
    fn rotational_spring_acts_on_the_rotation_from_the_start() {
        let w = World {
            objects: vec![Object {
                name: None,
                shape: Shape::Spring {
                    axis: 5,
                    at: 0.01,
                    stiffness: 20.0,
                    law: ContactLaw::LINEAR,
                },
            }],
        };
        let mut tool = point_tool(Vector3::zeros());
        tool.rotation = Vector3::new(0.0, 0.0, 0.05);
        let f = w.tool_wrench(&tool, 0.0);
        assert!((f[5] - 0.8).abs() < 1e-12, "{f:?}");
        tool.rotation[2] = 0.0;
        assert_eq!(w.tool_wrench(&tool, 0.0), [0.0; 6]);
    }

    /// `Springs::wrench` is `World::wrench` to the bit, for worlds of
    /// linear springs (two on one axis among them) and, through the
    /// general path, a progressive spring and a plane; and after the world
    /// changed and the springs were refreshed.
    #[test]
    fn the_springs_wrench_is_the_worlds_to_the_bit() {
        let spring = |axis, at, stiffness, law| Object {
            name: None,
            shape: Shape::Spring {
                axis,
                at,
                stiffness,
                law,
            },
        };
        let linear = ContactLaw::LINEAR;
        let progressive = ContactLaw {
            exponent: 1.5,
            reference: 0.002,
        };
        let mut worlds = vec![
            World {
                objects: vec![
                    spring(2, 0.0, 2260.0, linear),
                    spring(0, 0.0, 2260.0, linear),
                ],
            },
            World {
                objects: vec![
                    spring(2, 0.001, 1000.0, linear),
                    spring(2, -0.001, 3.0e4, linear),
                    spring(5, 0.01, 20.0, linear),
                    spring(3, -0.0, -5.0, linear),
                ],
            },
            World {
                objects: vec![
                    spring(2, 0.0, 1000.0, linear),
                    spring(1, 0.0, 1000.0, progressive),
                ],
            },
            table(12000.0, linear, Vibration::NONE),
            World { objects: vec![] },
        ];
        worlds[3].objects.push(spring(0, 0.0, 500.0, linear));
        let special = [0.0, -0.0, 0.01, f64::NAN, 1e-300, f64::INFINITY, 0.002, 0.4];
        for world in &mut worlds {
            let mut springs = Springs::new(world);
            for round in 0..2 {
                for k in 0..400 {
                    let p: Six = core::array::from_fn(|i| {
                        if k % 2 == 0 {
                            special[(k / 2 + i) % special.len()]
                        } else {
                            0.03 * ((k * 7 + i * 13) % 17) as f64 / 17.0 - 0.01
                        }
                    });
                    let v: Six = core::array::from_fn(|i| 0.1 * i as f64 - 0.2);
                    let t = 0.001 * k as f64;
                    let fast = springs.wrench(world, &p, &v, || t);
                    let general = world.wrench(&p, &v, t);
                    assert_eq!(fast.map(f64::to_bits), general.map(f64::to_bits), "{p:?}");
                }
                // the world changes: every spring moves and stiffens
                for o in &mut world.objects {
                    if let Shape::Spring { at, stiffness, .. } = &mut o.shape {
                        *at += 0.003 * (round + 1) as f64;
                        *stiffness *= 2.0;
                    }
                }
                springs.refresh(world);
            }
        }
        // a world of linear springs takes the springs' path
        assert!(Springs::new(&worlds[0]).only && !Springs::new(&worlds[2]).only);
    }

    /// `wrench` is `tool_wrench` of the point tool to the bit: springs on
    /// every axis and planes with friction, a progressive law and a
    /// vibration, at coordinates that are exactly at, inside and outside
    /// contact, signed zeros and NaN among them.
    #[test]
    fn the_decoupled_wrench_is_the_tool_wrench_of_a_point_to_the_bit() {
        use rand_chacha::rand_core::{RngCore, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
        let mut uniform = move || (rng.next_u64() >> 11) as f64 / (1u64 << 53) as f64;
        let progressive = ContactLaw {
            exponent: 1.5,
            reference: 0.002,
        };
        let mut objects: Vec<Object> = (0..6)
            .map(|axis| Object {
                name: None,
                shape: Shape::Spring {
                    axis,
                    at: if axis % 2 == 0 { 0.0 } else { 0.01 },
                    stiffness: 1000.0 + axis as f64,
                    law: if axis < 4 {
                        ContactLaw::LINEAR
                    } else {
                        progressive
                    },
                },
            })
            .collect();
        objects.push(Object {
            name: None,
            shape: Shape::Plane {
                point: Vector3::new(0.0, 0.0, 0.01),
                normal: Vector3::new(0.0, 0.6, 0.8),
                stiffness: 5000.0,
                friction: 0.3,
                law: progressive,
                vibration: Vibration {
                    amplitude: 2.0,
                    frequency: 40.0,
                },
            },
        });
        let world = World { objects };
        let special = [0.0, -0.0, 0.01, f64::NAN, 1e-300];
        for k in 0..20_000 {
            let mut p = [0.0; 6];
            let mut v = [0.0; 6];
            for i in 0..6 {
                p[i] = if k % 3 == 0 {
                    special[(k / 3 + i) % special.len()]
                } else {
                    0.04 * (uniform() - 0.5)
                };
                v[i] = if k % 5 == 0 { 0.0 } else { uniform() - 0.5 };
            }
            let t = 0.001 * k as f64;
            let fast = world.wrench(&p, &v, t);
            let general = world.tool_wrench(&point_tool_at(&p, &v), t);
            assert_eq!(fast.map(f64::to_bits), general.map(f64::to_bits), "{p:?}");
        }
    }
}
