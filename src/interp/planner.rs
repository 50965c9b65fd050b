//! The trajectory planner: a trapezoidal velocity profile of the path
//! parameter, every coordinate synchronised, along a path of the decoupled
//! plant's coordinates, of joints (`move ptp`) or of the tool pose
//! (`move lin`: position linearly, orientation by slerp); and the stop
//! along the path within the profile's acceleration.

use nalgebra::{Isometry3, Translation3, Vector3};

use crate::robot::six_of;

/// Default Cartesian speed of `move lin` without `speed` (m/s).
pub(super) const DEFAULT_SPEED: f64 = 0.05;
/// Default Cartesian acceleration (m/s²).
pub(super) const DEFAULT_ACCEL: f64 = 0.5;
/// Largest rotational speed of a move (rad/s) and acceleration (rad/s²).
pub(super) const ROT_SPEED: f64 = 0.5;
pub(super) const ROT_ACCEL: f64 = 2.0;

/// A trapezoidal profile of the path parameter s from 0 to 1.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) struct Profile {
    pub(super) v: f64,
    pub(super) a: f64,
    t_acc: f64,
    t_flat: f64,
}

impl Profile {
    pub(super) fn new(v: f64, a: f64) -> Profile {
        let t_acc = v / a;
        if v * t_acc >= 1.0 {
            let v = a.sqrt();
            Profile {
                v,
                a,
                t_acc: v / a,
                t_flat: 0.0,
            }
        } else {
            Profile {
                v,
                a,
                t_acc,
                t_flat: (1.0 - v * t_acc) / v,
            }
        }
    }

    pub(super) fn duration(&self) -> f64 {
        2.0 * self.t_acc + self.t_flat
    }

    /// (s, ds/dt) at time t.
    pub(super) fn at(&self, t: f64) -> (f64, f64) {
        let total = self.duration();
        if t <= 0.0 {
            (0.0, 0.0)
        } else if t < self.t_acc {
            (0.5 * self.a * t * t, self.a * t)
        } else if t < self.t_acc + self.t_flat {
            (
                0.5 * self.v * self.t_acc + self.v * (t - self.t_acc),
                self.v,
            )
        } else if t < total {
            let r = total - t;
            (1.0 - 0.5 * self.a * r * r, self.a * r)
        } else {
            (1.0, 0.0)
        }
    }
}

/// What a motion interpolates.
#[derive(Clone, Debug, PartialEq)]
pub(super) enum Path {
    /// The decoupled plant's six coordinates, each linearly.
    Coordinates { from: [f64; 6], to: [f64; 6] },
    /// Joint angles, each linearly (`move ptp` on an arm).
    Joints { from: [f64; 6], to: [f64; 6] },
    /// The tool pose: position linearly, orientation by slerp (`move lin`).
    Cartesian {
        from: Isometry3<f64>,
        to: Isometry3<f64>,
    },
}

/// One sample of a motion.
pub(super) struct Sample {
    pub(super) pose: Option<[f64; 6]>,
    pub(super) joints: Option<[f64; 6]>,
    pub(super) velocity: [f64; 6],
    pub(super) done: bool,
}

/// A motion in progress from one pose to another, in whole cycles: its
/// time is the count of cycles since it started times the cycle, never a
/// sum of cycles (which drifts from it by rounding).
#[derive(Clone, Debug, PartialEq)]
pub(super) struct Motion {
    pub(super) path: Path,
    pub(super) profile: Profile,
    /// The cycle (s).
    dt: f64,
    /// Cycles since the start.
    steps: u64,
    /// (s, ds/dt, cycles since the start) when a stop began.
    stopping: Option<(f64, f64, u64)>,
    /// A Cartesian path's turn from its start to its end, as a rotation
    /// vector (in the start's frame): the sample's angular velocity per
    /// unit ds/dt (zero for the other paths).
    turn: Vector3<f64>,
}

impl Motion {
    /// A motion along `path` with `profile`, sampled every `dt` (s).
    pub(super) fn new(path: Path, profile: Profile, dt: f64) -> Motion {
        let turn = match &path {
            Path::Cartesian { from, to } => (from.rotation.inverse() * to.rotation).scaled_axis(),
            _ => Vector3::zeros(),
        };
        Motion {
            path,
            profile,
            dt,
            steps: 0,
            stopping: None,
            turn,
        }
    }

    /// Time since the start (s).
    pub(super) fn t(&self) -> f64 {
        self.steps as f64 * self.dt
    }

    /// Cycles since the start: the number of the last sample (1-based).
    pub(super) fn steps(&self) -> u64 {
        self.steps
    }

    /// True once a stop has begun.
    pub(super) fn stopping(&self) -> bool {
        self.stopping.is_some()
    }

    /// Stops along the path within the profile's acceleration.
    pub(super) fn stop(&mut self) {
        if self.stopping.is_none() {
            let (s, v) = self.profile.at(self.t());
            self.stopping = Some((s, v, self.steps));
        }
    }

    /// Advances by one cycle.
    pub(super) fn advance(&mut self) -> Sample {
        self.steps += 1;
        let t = self.t();
        let (s, v, done) = match self.stopping {
            None => {
                let (s, v) = self.profile.at(t);
                (s, v, t >= self.profile.duration())
            }
            Some((s0, v0, k0)) => {
                let a = self.profile.a;
                // Done when the stopping time is reached: `v0 - a * (v0 / a)`
                // may round to a speed above zero, which never ended the stop.
                let stop_time = v0 / a;
                let tau = ((self.steps - k0) as f64 * self.dt).min(stop_time);
                (
                    s0 + v0 * tau - 0.5 * a * tau * tau,
                    v0 - a * tau,
                    tau >= stop_time || v0 - a * tau <= 0.0,
                )
            }
        };
        let lerp = |from: &[f64; 6], to: &[f64; 6]| -> ([f64; 6], [f64; 6]) {
            (
                core::array::from_fn(|i| from[i] + s * (to[i] - from[i])),
                core::array::from_fn(|i| v * (to[i] - from[i])),
            )
        };
        match &self.path {
            Path::Coordinates { from, to } => {
                let (pose, velocity) = lerp(from, to);
                Sample {
                    pose: Some(pose),
                    joints: None,
                    velocity,
                    done,
                }
            }
            Path::Joints { from, to } => {
                let (joints, _) = lerp(from, to);
                Sample {
                    pose: None,
                    joints: Some(joints),
                    velocity: [0.0; 6],
                    done,
                }
            }
            Path::Cartesian { from, to } => {
                let t = from.translation.vector.lerp(&to.translation.vector, s);
                let r = from.rotation.slerp(&to.rotation, s);
                let pose = six_of(&Isometry3::from_parts(Translation3::from(t), r));
                let dt = (to.translation.vector - from.translation.vector) * v;
                let dr = self.turn * v;
                let velocity = [dt[0], dt[1], dt[2], dr[0], dr[1], dr[2]];
                Sample {
                    pose: Some(pose),
                    joints: None,
                    velocity,
                    done,
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn trapezoid_reaches_the_end_at_rest() {
        for (v, a) in [(0.5, 1.0), (10.0, 1.0), (0.01, 100.0)] {
            let p = Profile::new(v, a);
            let (s, sd) = p.at(p.duration());
            assert!((s - 1.0).abs() < 1e-12 && sd == 0.0);
            // continuous at the corners
            let (s1, _) = p.at(p.t_acc - 1e-9);
            let (s2, _) = p.at(p.t_acc + 1e-9);
            assert!((s1 - s2).abs() < 1e-6);
            assert!(p.at(p.duration() / 2.0).1 <= v + 1e-12);
        }
    }
}
