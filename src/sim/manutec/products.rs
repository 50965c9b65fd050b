//! The small fixed products of the arm's sub-steps on plain arrays, in the
//! order of nalgebra's own, so bit for bit its results.
//!
//! nalgebra multiplies a matrix by a vector column by column (its `gemv`):
//! `y = m_0 x_0`, then `y = m_j x_j + y` for each further column `j`, every
//! component summed from the first column to the last. The same sums on
//! arrays are what the compiler turns into packed instructions; nalgebra's
//! generic ones, inlined into the sub-steps, stayed one instruction per
//! operation. No reassociation and no fused multiply-add: each product and
//! each sum is rounded as nalgebra rounds it.

use nalgebra::{Matrix6, Vector6};

/// `m x`, nalgebra's `m * x` to the bit.
#[inline]
pub(crate) fn times(m: &Matrix6<f64>, x: &Vector6<f64>) -> Vector6<f64> {
    Vector6::from(columns_times::<6>(&m.data.0, &x.data.0[0]))
}

/// The first three components of `m x` (the tool tip's linear velocity
/// from the Jacobian's three upper rows), nalgebra's
/// `m.fixed_rows::<3>(0) * x` to the bit.
#[inline]
pub(crate) fn times_upper(m: &Matrix6<f64>, x: &Vector6<f64>) -> [f64; 3] {
    columns_times::<3>(&m.data.0, &x.data.0[0])
}

/// The first `R` rows of the matrix of columns `columns` times `x`, the
/// columns summed in order. Indexed with constant bounds: as zipped and
/// skipped iterators, the loops were not unrolled and the products took
/// more instructions than nalgebra's.
#[inline(always)]
// `y[i] = m x + y[i]`, not `y[i] += m x`: nalgebra's operands in its order
#[allow(clippy::needless_range_loop, clippy::assign_op_pattern)]
fn columns_times<const R: usize>(columns: &[[f64; 6]; 6], x: &[f64; 6]) -> [f64; R] {
    let mut y = [0.0; R];
    for i in 0..R {
        y[i] = columns[0][i] * x[0];
    }
    for j in 1..6 {
        for i in 0..R {
            y[i] = columns[j][i] * x[j] + y[i];
        }
    }
    y
}

/// Whether every component of every vector is finite.
#[inline]
pub(crate) fn all_finite<const N: usize>(vectors: [&Vector6<f64>; N]) -> bool {
    let mut finite = true;
    for v in vectors {
        for x in &v.data.0[0] {
            finite &= x.is_finite();
        }
    }
    finite
}

#[cfg(test)]
mod tests {
    use super::*;

    fn bits(v: &[f64]) -> Vec<u64> {
        v.iter().map(|x| x.to_bits()).collect()
    }

    /// The array products equal nalgebra's to the bit, on random matrices
    /// and vectors of widely spread magnitudes and signs, zeros included.
    #[test]
    fn products_are_nalgebras_bit_for_bit() {
        let mut state = 0x0a4d_u64;
        let mut random = || {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            let unit = (state >> 11) as f64 / (1u64 << 53) as f64 - 0.5;
            match state % 7 {
                0 => 0.0,
                1 => -0.0,
                k => unit * 10f64.powi(k as i32 * 3 - 9),
            }
        };
        for _ in 0..5000 {
            let m = Matrix6::from_fn(|_, _| random());
            let x = Vector6::from_fn(|_, _| random());
            assert_eq!(
                bits(times(&m, &x).as_slice()),
                bits((m * x).as_slice()),
                "{m} {x}"
            );
            let upper = m.fixed_rows::<3>(0) * x;
            assert_eq!(bits(&times_upper(&m, &x)), bits(upper.as_slice()));
        }
    }

    #[test]
    fn all_finite_finds_a_nan_or_an_infinity_anywhere() {
        let finite = Vector6::from_fn(|i, _| i as f64 - 2.5);
        assert!(all_finite([&finite, &finite, &finite]));
        for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
            for i in 0..6 {
                let mut v = finite;
                v[i] = bad;
                assert!(!all_finite([&v]));
                assert!(!all_finite([&finite, &finite, &v]));
            }
        }
    }
}
