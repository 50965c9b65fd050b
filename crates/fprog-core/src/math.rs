//! The elementary float functions of the core: every `exp`, `sqrt`, `sin`,
//! `atan2`, `hypot`... that [`crate::control`] and [`crate::robot`] compute
//! goes through this module, and this module is the only place of the crate
//! that names `std`.
//!
//! With the feature `std` each function is std's `f64` method (on Linux the
//! platform's libm, glibc), as it was before the core became a `no_std`
//! crate: fprog's interpreter enables the feature, so its traces stay bit for
//! bit what they were. Without it the functions are the `libm` crate's
//! (a port of musl's), for a target without std. The two can differ in the
//! last bit of `exp`, `sin`, `cos`, `atan2` and `hypot`; `sqrt` and `round`
//! are exact in both. nalgebra's own calls (the matrix exponential, the
//! rotations) follow the same switch: the feature `std` turns on nalgebra's.

#[cfg(feature = "std")]
extern crate std;

use nalgebra::Matrix3;

/// Euler's number, e (eq. 18).
pub const E: f64 = core::f64::consts::E;
/// π.
pub const PI: f64 = core::f64::consts::PI;
/// π/2.
pub const FRAC_PI_2: f64 = core::f64::consts::FRAC_PI_2;
/// 2π, a whole turn.
pub const TAU: f64 = core::f64::consts::TAU;

/// e^x.
#[inline]
pub fn exp(x: f64) -> f64 {
    #[cfg(feature = "std")]
    return f64::exp(x);
    #[cfg(not(feature = "std"))]
    return libm::exp(x);
}

/// The natural logarithm.
#[inline]
pub fn ln(x: f64) -> f64 {
    #[cfg(feature = "std")]
    return f64::ln(x);
    #[cfg(not(feature = "std"))]
    return libm::log(x);
}

/// Square root (correctly rounded in both).
#[inline]
pub fn sqrt(x: f64) -> f64 {
    #[cfg(feature = "std")]
    return f64::sqrt(x);
    #[cfg(not(feature = "std"))]
    return libm::sqrt(x);
}

/// Sine of `x` (rad).
#[inline]
pub fn sin(x: f64) -> f64 {
    #[cfg(feature = "std")]
    return f64::sin(x);
    #[cfg(not(feature = "std"))]
    return libm::sin(x);
}

/// Cosine of `x` (rad).
#[inline]
pub fn cos(x: f64) -> f64 {
    #[cfg(feature = "std")]
    return f64::cos(x);
    #[cfg(not(feature = "std"))]
    return libm::cos(x);
}

/// `(sin x, cos x)`.
#[inline]
pub fn sin_cos(x: f64) -> (f64, f64) {
    #[cfg(feature = "std")]
    return f64::sin_cos(x);
    #[cfg(not(feature = "std"))]
    return libm::sincos(x);
}

/// The angle of the point `(x, y)`: atan2(y, x) in [-π, π].
#[inline]
pub fn atan2(y: f64, x: f64) -> f64 {
    #[cfg(feature = "std")]
    return f64::atan2(y, x);
    #[cfg(not(feature = "std"))]
    return libm::atan2(y, x);
}

/// sqrt(x² + y²) without overflow or underflow on the way.
#[inline]
pub fn hypot(x: f64, y: f64) -> f64 {
    #[cfg(feature = "std")]
    return f64::hypot(x, y);
    #[cfg(not(feature = "std"))]
    return libm::hypot(x, y);
}

/// `x` rounded to the nearest integer, halves away from zero (exact in both).
#[inline]
pub fn round(x: f64) -> f64 {
    #[cfg(feature = "std")]
    return f64::round(x);
    #[cfg(not(feature = "std"))]
    return libm::round(x);
}

/// `x` to the integer power `n`. Without std, by repeated squaring in the
/// order of LLVM's own `powi` (compiler-rt's `__powidf2`), so that small
/// powers such as `powi(x, 2) = x * x` agree with std to the bit.
#[inline]
pub fn powi(x: f64, n: i32) -> f64 {
    #[cfg(feature = "std")]
    return f64::powi(x, n);
    #[cfg(not(feature = "std"))]
    return powi_by_squaring(x, n);
}

#[cfg(any(test, not(feature = "std")))]
fn powi_by_squaring(mut x: f64, n: i32) -> f64 {
    let mut m = n.unsigned_abs();
    let mut r = 1.0;
    loop {
        if m & 1 == 1 {
            r *= x;
        }
        m /= 2;
        if m == 0 {
            break;
        }
        x *= x;
    }
    if n < 0 {
        1.0 / r
    } else {
        r
    }
}

/// The matrix exponential e^M of a 3x3 matrix (the zero-order-hold
/// discretisation of [`crate::control::model::SecondOrder`]). With std it is
/// nalgebra's (a Padé approximant with scaling and squaring), which needs
/// std; without, a Taylor series of M / 2^s with |M / 2^s| <= 1/2, squared s
/// times. A non-finite M gives a non-finite result in both; where the Padé
/// approximant overflows for a huge but finite M, the series may not.
pub fn exp_matrix3(m: &Matrix3<f64>) -> Matrix3<f64> {
    #[cfg(feature = "std")]
    return m.exp();
    #[cfg(not(feature = "std"))]
    return exp_by_squaring(m);
}

#[cfg(any(test, not(feature = "std")))]
fn exp_by_squaring(m: &Matrix3<f64>) -> Matrix3<f64> {
    if !m.iter().all(|x| x.is_finite()) {
        return Matrix3::repeat(f64::NAN);
    }
    // the largest column sum of |M|, the induced 1-norm
    let norm = m.abs().row_sum().max();
    let mut squarings = 0;
    let mut scale = 1.0;
    while norm * scale > 0.5 {
        scale *= 0.5;
        squarings += 1;
    }
    let x = m * scale;
    let mut term = Matrix3::identity();
    let mut sum = Matrix3::identity();
    // |x| <= 1/2: the k-th term is below 2^-k / k!, under 1e-17 of the sum by k = 14
    for k in 1..=24 {
        term = term * x / f64::from(k);
        sum += term;
    }
    for _ in 0..squarings {
        sum = sum * sum;
    }
    sum
}

/// Clamps `x` into `[-limit, limit]` (`limit >= 0`).
#[inline(always)]
pub fn clamp_abs(x: f64, limit: f64) -> f64 {
    // `f64::clamp` for a valid limit, as selects the compiler can
    // vectorise (clamp asserts its bounds, a branch in every lane)
    let mut x = x;
    if x < -limit {
        x = -limit;
    }
    if x > limit {
        x = limit;
    }
    x
}

/// A linear congruential generator for the tests' random cases (Knuth's
/// MMIX constants): the same numbers from the same seed on every machine,
/// without a dependency.
#[cfg(test)]
pub(crate) struct Lcg(pub u64);

#[cfg(test)]
impl Lcg {
    /// The next number, uniform in [-0.5, 0.5).
    pub fn unit(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (self.0 >> 11) as f64 / (1u64 << 53) as f64 - 0.5
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn powers_by_squaring_are_the_products() {
        for x in [0.3, -1.7, 1e-200, 3.0e150, f64::INFINITY] {
            assert_eq!(powi_by_squaring(x, 0), 1.0);
            assert_eq!(powi_by_squaring(x, 1), x);
            assert_eq!(powi_by_squaring(x, 2), x * x);
            assert_eq!(powi_by_squaring(x, 3), x * (x * x));
            assert_eq!(powi_by_squaring(x, 4), (x * x) * (x * x));
            assert_eq!(powi_by_squaring(x, -2), 1.0 / (x * x));
        }
    }

    /// The series agrees with nalgebra's Padé approximant (the std path) for
    /// the discretisations the core makes, from slow to fast loops, and
    /// gives no number for no number.
    #[cfg(feature = "std")]
    #[test]
    fn the_series_exponential_matches_nalgebras() {
        for (omega, zeta, dt) in [
            (50.0, 0.75, 0.002),
            (200.0, 0.3, 0.002),
            (1500.0, 1.0, 0.001),
            (5.0, 2.5, 0.01),
        ] {
            let w2 = omega * omega;
            #[rustfmt::skip]
            let m = Matrix3::new(
                0.0, 1.0, 0.0,
                -w2, -2.0 * zeta * omega, w2,
                0.0, 0.0, 0.0,
            ) * dt;
            let series = exp_by_squaring(&m);
            let pade = m.exp();
            let error = (series - pade).amax() / pade.amax();
            assert!(error < 1e-12, "omega {omega}, zeta {zeta}: {error:e}");
        }
        assert!(!exp_by_squaring(&Matrix3::repeat(f64::NAN))[0].is_finite());
    }

    /// The critically damped loop's ZOH discretisation in closed form, with
    /// w = omega, e = e^{-w dt}: e^{A dt} = e [[1 + w dt, dt], [-w^2 dt,
    /// 1 - w dt]], and the held input's column [1 - e (1 + w dt), w^2 dt e].
    #[test]
    fn the_series_exponential_matches_the_closed_form() {
        for (omega, dt) in [(50.0, 0.002), (200.0, 0.002), (1500.0, 0.001)] {
            let w2 = omega * omega;
            #[rustfmt::skip]
            let m = Matrix3::new(
                0.0, 1.0, 0.0,
                -w2, -2.0 * omega, w2,
                0.0, 0.0, 0.0,
            ) * dt;
            let e = exp(-omega * dt);
            let wt = omega * dt;
            #[rustfmt::skip]
            let exact = Matrix3::new(
                e * (1.0 + wt), e * dt, 1.0 - e * (1.0 + wt),
                -e * w2 * dt, e * (1.0 - wt), w2 * dt * e,
                0.0, 0.0, 1.0,
            );
            let series = exp_by_squaring(&m);
            // column by column, against the column's size (m/s against m);
            // measured: 5e-16 to 2e-15 for 50/s and 200/s, 4e-13 for the 13
            // squarings of 1500/s, where nalgebra's Padé approximant needs fewer
            for j in 0..3 {
                let scale = exact.column(j).amax();
                let error = (series.column(j) - exact.column(j)).amax() / scale;
                assert!(error < 1e-12, "omega {omega}, column {j}: {error:e}");
            }
        }
    }

    /// `clamp_abs` is `clamp` to the bit: inside, beyond either bound, at
    /// the bounds, zeros of both signs, infinities and NaN.
    #[test]
    fn clamp_abs_is_clamp_bit_for_bit() {
        let values = [
            0.0,
            -0.0,
            1.5,
            -1.5,
            9.0,
            -9.0,
            9.000000000000002,
            -1e300,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::NAN,
        ];
        for limit in [0.0, 9.0, 1e-300, f64::INFINITY] {
            for x in values {
                assert_eq!(
                    clamp_abs(x, limit).to_bits(),
                    x.clamp(-limit, limit).to_bits(),
                    "{x} within {limit}"
                );
            }
        }
    }

    #[test]
    fn the_functions_agree_with_their_closed_forms() {
        assert_eq!(sqrt(2.25), 1.5);
        assert_eq!(round(2.5), 3.0);
        assert_eq!(round(-2.5), -3.0);
        assert_eq!(hypot(3.0, 4.0), 5.0);
        assert!((exp(1.0) - E).abs() <= f64::EPSILON * E);
        assert!((ln(E) - 1.0).abs() <= f64::EPSILON);
        assert!((atan2(1.0, -1.0) - 0.75 * PI).abs() <= f64::EPSILON * PI);
        let (s, c) = sin_cos(PI / 6.0);
        assert!((s - 0.5).abs() < 1e-15 && (c - sqrt(0.75)).abs() < 1e-15);
        assert_eq!((sin(0.4), cos(0.4)), sin_cos(0.4));
    }
}
