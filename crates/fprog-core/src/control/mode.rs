//! The five controller kinds an axis of a task frame can have.

/// The kind of controller on one axis (paper, section 9).
#[derive(Clone, Copy, PartialEq, Eq, Debug, Default, Hash)]
pub enum ModeKind {
    /// Halt: the planned trajectory is not corrected.
    #[default]
    Position,
    /// A corrective velocity.
    Velocity,
    /// Explicit force control (sections 4-7).
    Force,
    /// Impedance control (section 8).
    Impedance,
    /// Distance control (eq. 1 with k_s = -1).
    Distance,
}

impl ModeKind {
    /// All kinds, in the order of the trace contract.
    pub const ALL: [ModeKind; 5] = [
        ModeKind::Position,
        ModeKind::Velocity,
        ModeKind::Force,
        ModeKind::Impedance,
        ModeKind::Distance,
    ];

    /// The name used in programs and traces.
    pub const fn name(self) -> &'static str {
        match self {
            ModeKind::Position => "position",
            ModeKind::Velocity => "velocity",
            ModeKind::Force => "force",
            ModeKind::Impedance => "impedance",
            ModeKind::Distance => "distance",
        }
    }

    /// The kind with this name.
    pub fn from_name(name: &str) -> Option<ModeKind> {
        ModeKind::ALL.into_iter().find(|k| k.name() == name)
    }
}
