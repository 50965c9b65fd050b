//! The lock-step runtime, the controller side of every target: each cycle
//! the measurements go into the controller core ([`crate::control`]), its
//! correction through the joint-space interface of Fig. 1 ([`joint`]) to
//! the target as joint set points, and the supervision ([`supervise`])
//! watches the result. The interpreter drives it; the paper's tests, the
//! tuner, the allocation test and the benches use it without one.

pub mod joint;
pub mod lockstep;
pub mod supervise;

pub use lockstep::Lockstep;
