//! The `Target` trait: what the interpreter drives, simulated or real.
