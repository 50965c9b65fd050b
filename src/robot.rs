//! Robot kinematics (nalgebra only): the Manutec r2's forward and inverse
//! kinematics, Jacobian and singularities.
