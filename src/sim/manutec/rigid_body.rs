//! Link-side rigid-body dynamics of the arm, in base coordinates:
//! `M(q) qdd + b(q, qd) = tau`, with `b` the gravity, Coriolis and
//! centrifugal torques.
//!
//! `M` is summed from the bodies' Jacobians
//! (`sum m Jv^T Jv + Jw^T I Jw`), `b` by a recursive Newton-Euler pass with
//! zero joint acceleration and the base accelerated upwards by g. Both are
//! O(n²) over the six joints and allocate nothing.
//!
//! Both take the bodies as [`world_bodies`] places them once per cycle. A
//! body without mass, or without inertia, leaves out the terms that are
//! then exact zeros: the sums they would enter start at +0 and never
//! become -0, so adding a zero changes no bit, and the results are those
//! of the full sums bit for bit.

use super::params::Body;
use crate::robot::manutec::Chain;
use nalgebra::{Matrix3, Matrix6, Point3, Vector3, Vector6};

/// Centre of mass and inertia (at the centre, base axes) of body k.
fn world_body(chain: &Chain, body: &Body, k: usize) -> (Point3<f64>, Matrix3<f64>) {
    let rotation = chain.rotations[k].matrix();
    let centre = chain.origins[k] + rotation * body.centre;
    (centre, rotation * body.inertia * rotation.transpose())
}

/// The bodies of links 1-6 with the load added to link 6, as (link, body) pairs.
fn bodies_with_load<'a>(
    bodies: &'a [Body; 6],
    load: &'a Body,
) -> impl Iterator<Item = (usize, &'a Body)> {
    bodies.iter().enumerate().chain(std::iter::once((5, load)))
}

/// One body in base coordinates.
#[derive(Clone, Copy, Debug)]
pub(crate) struct WorldBody {
    /// The link it moves with (0-5).
    link: usize,
    mass: f64,
    /// Centre of mass.
    centre: Point3<f64>,
    /// Inertia about the centre, base axes.
    inertia: Matrix3<f64>,
    /// Whether the inertia is not all zeros.
    rotates: bool,
}

/// The bodies of one configuration (links 1-6, then the load), those
/// without mass and inertia left out.
#[derive(Clone, Copy, Debug)]
pub(crate) struct WorldBodies {
    count: usize,
    bodies: [WorldBody; 7],
}

impl WorldBodies {
    fn iter(&self) -> impl Iterator<Item = &WorldBody> {
        self.bodies[..self.count].iter()
    }
}

/// Every body's centre and inertia at the chain's configuration.
pub(crate) fn world_bodies(chain: &Chain, bodies: &[Body; 6], load: Body) -> WorldBodies {
    let mut world = WorldBodies {
        count: 0,
        bodies: [WorldBody {
            link: 0,
            mass: 0.0,
            centre: Point3::origin(),
            inertia: Matrix3::zeros(),
            rotates: false,
        }; 7],
    };
    for (k, body) in bodies_with_load(bodies, &load) {
        let rotates = body.inertia != Matrix3::zeros();
        if body.mass == 0.0 && !rotates {
            continue;
        }
        let (centre, inertia) = world_body(chain, body, k);
        world.bodies[world.count] = WorldBody {
            link: k,
            mass: body.mass,
            centre,
            inertia,
            rotates,
        };
        world.count += 1;
    }
    world
}

/// Joint-space mass matrix (kg·m²) with `reflected` (e.g. i² J_motor of rigid
/// drives) added on the diagonal.
pub(crate) fn mass_matrix(
    chain: &Chain,
    world: &WorldBodies,
    reflected: &Vector6<f64>,
) -> Matrix6<f64> {
    // The lower triangle, row by row; the upper one is the same sums.
    let mut lower = [[0.0; 6]; 6];
    for (j, row) in lower.iter_mut().enumerate() {
        row[j] = reflected[j];
    }
    for body in world.iter() {
        let k = body.link;
        // The centre's velocity and the body's angular momentum per unit
        // speed of each joint up to k, once.
        let mut v = [Vector3::zeros(); 6];
        let mut iw = [Vector3::zeros(); 6];
        for i in 0..k + 1 {
            v[i] = chain.axes[i].cross(&(body.centre - chain.origins[i]));
            iw[i] = body.inertia * chain.axes[i];
        }
        let (mass, axes) = (body.mass, &chain.axes);
        match (mass != 0.0, body.rotates) {
            (true, true) => add_lower(&mut lower, k, |i, j| {
                mass * v[i].dot(&v[j]) + axes[j].dot(&iw[i])
            }),
            (true, false) => add_lower(&mut lower, k, |i, j| mass * v[i].dot(&v[j])),
            _ => add_lower(&mut lower, k, |i, j| axes[j].dot(&iw[i])),
        }
    }
    Matrix6::from_fn(|i, j| if j <= i { lower[i][j] } else { lower[j][i] })
}

/// Adds `term(i, j)` to the lower triangle's rows and columns up to `k`,
/// row by row: the same terms in the same order as one loop over both
/// with the kind of body chosen inside it, which cost 1.6 M instructions
/// more in grinding's 5,275 cycles.
#[inline(always)]
fn add_lower(lower: &mut [[f64; 6]; 6], k: usize, term: impl Fn(usize, usize) -> f64) {
    for (i, row) in lower.iter_mut().enumerate().take(k + 1) {
        for (j, x) in row.iter_mut().enumerate().take(i + 1) {
            *x += term(i, j);
        }
    }
}

/// Adds `term(j)` to the torques of the joints up to `k`.
#[inline(always)]
fn add_up_to(tau: &mut [f64; 6], k: usize, term: impl Fn(usize) -> f64) {
    for (j, x) in tau.iter_mut().enumerate().take(k + 1) {
        *x += term(j);
    }
}

/// `m^-1` by its Cholesky factor, or `None` where the factor has a zero
/// or a non-positive pivot: the operations of nalgebra's
/// `m.cholesky().map(|c| c.inverse())` in its order, so bit for bit its
/// result, without its generic views.
pub(crate) fn inverse_spd(m: &Matrix6<f64>) -> Option<Matrix6<f64>> {
    // Columns of the factor L (lower triangle), as nalgebra stores them.
    let mut l: [[f64; 6]; 6] = core::array::from_fn(|c| core::array::from_fn(|r| m[(r, c)]));
    for j in 0..6 {
        // Indexed: as slices of two columns, the loop was not unrolled and
        // the inverse took 2.5 times the instructions.
        #[allow(clippy::needless_range_loop)]
        for k in 0..j {
            let factor = -l[k][j];
            for r in j..6 {
                l[j][r] += factor * l[k][r];
            }
        }
        let diag = l[j][j];
        if diag.is_nan() || diag <= 0.0 {
            return None;
        }
        let denom = diag.sqrt();
        l[j][j] = denom;
        for x in &mut l[j][j + 1..] {
            *x /= denom;
        }
    }
    let mut inverse = Matrix6::identity();
    for c in 0..6 {
        let mut b: [f64; 6] = core::array::from_fn(|r| inverse[(r, c)]);
        // L y = e_c
        for i in 0..6 {
            let coeff = b[i] / l[i][i];
            b[i] = coeff;
            for r in i + 1..6 {
                b[r] += -coeff * l[i][r];
            }
        }
        // L^T x = y
        for i in (0..6).rev() {
            let mut dot = 0.0;
            for r in i + 1..6 {
                dot += l[i][r] * b[r];
            }
            b[i] = (b[i] - dot) / l[i][i];
        }
        for (r, x) in b.iter().enumerate() {
            inverse[(r, c)] = *x;
        }
    }
    Some(inverse)
}

/// Bias torques `b(q, qd)` (Nm): gravity (g along -z) plus Coriolis and centrifugal terms.
pub(crate) fn bias(
    chain: &Chain,
    world: &WorldBodies,
    qd: &Vector6<f64>,
    gravity: f64,
) -> Vector6<f64> {
    let mut omega = Vector3::zeros();
    let mut alpha = Vector3::zeros();
    let mut point = chain.origins[0];
    let mut point_acceleration = Vector3::new(0.0, 0.0, gravity);
    let mut link_omega = [Vector3::zeros(); 6];
    let mut link_alpha = [Vector3::zeros(); 6];
    let mut link_point_acceleration = [Vector3::zeros(); 6];
    for k in 0..6 {
        let origin = chain.origins[k];
        let offset = origin - point;
        point_acceleration += alpha.cross(&offset) + omega.cross(&omega.cross(&offset));
        point = origin;
        let spin = chain.axes[k] * qd[k];
        alpha += omega.cross(&spin);
        omega += spin;
        link_omega[k] = omega;
        link_alpha[k] = alpha;
        link_point_acceleration[k] = point_acceleration;
    }
    // Per body: force on it at its centre, moment about its centre (base
    // axes); a massless body has no force, one without inertia no moment.
    // Each joint's torque sums the bodies beyond it in their order, as a
    // loop over the joints with the bodies inside it would.
    let mut tau = [0.0; 6];
    let (axes, origins) = (&chain.axes, &chain.origins);
    for body in world.iter() {
        let k = body.link;
        let (w, a) = (link_omega[k], link_alpha[k]);
        let force = (body.mass != 0.0).then(|| {
            let r = body.centre - origins[k];
            let acceleration = link_point_acceleration[k] + a.cross(&r) + w.cross(&w.cross(&r));
            acceleration * body.mass
        });
        let moment = body.rotates.then(|| {
            let inertia = body.inertia;
            inertia * a + w.cross(&(inertia * w))
        });
        let lever = |j: usize| body.centre - origins[j];
        match (force, moment) {
            (Some(f), Some(m)) => {
                add_up_to(&mut tau, k, |j| axes[j].dot(&(lever(j).cross(&f) + m)))
            }
            (Some(f), None) => add_up_to(&mut tau, k, |j| axes[j].dot(&lever(j).cross(&f))),
            (None, Some(m)) => add_up_to(&mut tau, k, |j| axes[j].dot(&m)),
            (None, None) => {}
        }
    }
    Vector6::from(tau)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::manutec::ArmParams;

    /// The mass matrix as it was first written: every body's terms, zeros
    /// included, both triangles summed.
    fn full_mass_matrix(
        chain: &Chain,
        bodies: &[Body; 6],
        load: Body,
        reflected: &Vector6<f64>,
    ) -> Matrix6<f64> {
        let mut mass = Matrix6::from_diagonal(reflected);
        for (k, body) in bodies_with_load(bodies, &load) {
            let (centre, inertia) = world_body(chain, body, k);
            let mut v = [Vector3::zeros(); 6];
            for (i, vi) in v.iter_mut().enumerate().take(k + 1) {
                *vi = chain.axes[i].cross(&(centre - chain.origins[i]));
            }
            for i in 0..=k {
                let vi = v[i];
                let iwi = inertia * chain.axes[i];
                for j in 0..=i {
                    let term = body.mass * vi.dot(&v[j]) + chain.axes[j].dot(&iwi);
                    mass[(i, j)] += term;
                    if i != j {
                        mass[(j, i)] += term;
                    }
                }
            }
        }
        mass
    }

    /// The bias torques as first written: every body's force and moment,
    /// zeros included.
    fn full_bias(
        chain: &Chain,
        bodies: &[Body; 6],
        load: Body,
        qd: &Vector6<f64>,
        gravity: f64,
    ) -> Vector6<f64> {
        let mut forces = [Vector3::zeros(); 7];
        let mut moments = [Vector3::zeros(); 7];
        let mut centres = [Point3::origin(); 7];
        let mut links = [0usize; 7];
        let mut omega = Vector3::zeros();
        let mut alpha = Vector3::zeros();
        let mut point = chain.origins[0];
        let mut point_acceleration = Vector3::new(0.0, 0.0, gravity);
        let mut link_omega = [Vector3::zeros(); 6];
        let mut link_alpha = [Vector3::zeros(); 6];
        let mut link_point_acceleration = [Vector3::zeros(); 6];
        for k in 0..6 {
            let origin = chain.origins[k];
            let offset = origin - point;
            point_acceleration += alpha.cross(&offset) + omega.cross(&omega.cross(&offset));
            point = origin;
            let spin = chain.axes[k] * qd[k];
            alpha += omega.cross(&spin);
            omega += spin;
            link_omega[k] = omega;
            link_alpha[k] = alpha;
            link_point_acceleration[k] = point_acceleration;
        }
        for (n, (k, body)) in bodies_with_load(bodies, &load).enumerate() {
            let (centre, inertia) = world_body(chain, body, k);
            let (w, a) = (link_omega[k], link_alpha[k]);
            let r = centre - chain.origins[k];
            let acceleration = link_point_acceleration[k] + a.cross(&r) + w.cross(&w.cross(&r));
            forces[n] = acceleration * body.mass;
            moments[n] = inertia * a + w.cross(&(inertia * w));
            centres[n] = centre;
            links[n] = k;
        }
        let mut tau = Vector6::zeros();
        for j in 0..6 {
            for n in 0..7 {
                if links[n] >= j {
                    let lever = centres[n] - chain.origins[j];
                    tau[j] += chain.axes[j].dot(&(lever.cross(&forces[n]) + moments[n]));
                }
            }
        }
        tau
    }

    fn bits<const R: usize, const C: usize>(m: &nalgebra::SMatrix<f64, R, C>) -> Vec<u64> {
        m.iter().map(|x| x.to_bits()).collect()
    }

    /// Leaving out the zero terms and the upper triangle's own sums, and
    /// inverting by hand, changes no bit: the mass matrix, the bias and the
    /// inverse equal the full sums and nalgebra's Cholesky inverse, with
    /// and without a load, at random configurations and speeds.
    #[test]
    fn dynamics_are_bit_for_bit_the_full_sums() {
        let mut state = 0x5eed_u64;
        let mut random = |scale: f64| {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((state >> 11) as f64 / (1u64 << 53) as f64 - 0.5) * scale
        };
        for load in [0.0, 7.5] {
            let params = ArmParams::r3().with_load(load);
            for _ in 0..500 {
                let q = Vector6::from_fn(|_, _| random(6.0));
                let qd = Vector6::from_fn(|_, _| random(4.0));
                let reflected =
                    Vector6::from_fn(|j, _| if j < 3 { 0.0 } else { random(1.0).abs() });
                let chain = params.kinematics.chain(&q);
                let world = world_bodies(&chain, &params.bodies, params.load());
                let mass = mass_matrix(&chain, &world, &reflected);
                let full = full_mass_matrix(&chain, &params.bodies, params.load(), &reflected);
                assert_eq!(bits(&mass), bits(&full), "{q}");
                let b = bias(&chain, &world, &qd, params.gravity);
                let full = full_bias(&chain, &params.bodies, params.load(), &qd, params.gravity);
                assert_eq!(bits(&b), bits(&full), "{q} {qd}");
                let inverse = inverse_spd(&mass).expect("positive definite");
                let nalgebra = mass.cholesky().expect("positive definite").inverse();
                assert_eq!(bits(&inverse), bits(&nalgebra), "{mass}");
            }
        }
        assert!(inverse_spd(&Matrix6::zeros()).is_none());
        assert!(inverse_spd(&-Matrix6::identity()).is_none());
    }

    /// Gravity torques equal the derivative of the potential energy.
    #[test]
    fn gravity_is_the_gradient_of_potential_energy() {
        let params = ArmParams::r3().with_load(10.0);
        let kin = params.kinematics;
        let potential = |q: &Vector6<f64>| {
            let chain = kin.chain(q);
            bodies_with_load(&params.bodies, &params.load())
                .map(|(k, body)| body.mass * params.gravity * world_body(&chain, body, k).0.z)
                .sum::<f64>()
        };
        let q = Vector6::new(0.3, -0.4, 1.1, 0.5, 0.9, -0.2);
        let chain = kin.chain(&q);
        let world = world_bodies(&chain, &params.bodies, params.load());
        let g = bias(&chain, &world, &Vector6::zeros(), params.gravity);
        for j in 0..6 {
            let h = 1e-6;
            let (mut plus, mut minus) = (q, q);
            plus[j] += h;
            minus[j] -= h;
            let numeric = (potential(&plus) - potential(&minus)) / (2.0 * h);
            assert!(
                (numeric - g[j]).abs() < 1e-5,
                "joint {j}: {numeric} vs {}",
                g[j]
            );
        }
    }

    /// Velocity terms satisfy qd^T b(qd) = qd^T (dM/dt qd) / 2 (energy balance without gravity).
    #[test]
    fn coriolis_terms_balance_kinetic_energy() {
        let params = ArmParams::r3().with_load(5.0);
        let kin = params.kinematics;
        let q = Vector6::new(0.3, -0.4, 1.1, 0.5, 0.9, -0.2);
        let qd = Vector6::new(0.5, -0.8, 1.2, 2.0, -1.5, 0.7);
        let chain = kin.chain(&q);
        let b = bias(
            &chain,
            &world_bodies(&chain, &params.bodies, params.load()),
            &qd,
            0.0,
        );
        let h = 1e-6;
        let mass = |q: Vector6<f64>| {
            let chain = kin.chain(&q);
            let world = world_bodies(&chain, &params.bodies, params.load());
            mass_matrix(&chain, &world, &Vector6::zeros())
        };
        let m_dot = (mass(q + qd * h) - mass(q - qd * h)) / (2.0 * h);
        let expected = 0.5 * qd.dot(&(m_dot * qd));
        assert!((qd.dot(&b) - expected).abs() < 1e-5 * expected.abs().max(1.0));
    }
}
