//! The finiteness check of the arm's command, wrench and state, as a plain
//! loop over the vectors' arrays: as chained iterators (`iter().chain()
//! .all()`), the check of three vectors was not inlined and took about
//! 325 instructions a call.

use nalgebra::Vector6;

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
