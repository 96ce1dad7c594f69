//! The MAVLink vocabulary shared by the protocol services and telemetry: identities, unit
//! conversions and STATUSTEXT encoding. It depends on nothing else of the crate, so
//! `protocol/` and `telemetry/` can both use it without depending on each other.
pub mod statustext;
pub mod units;

/// A MAVLink identity: system and component id.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct MavId {
    /// System id.
    pub system_id: u8,
    /// Component id.
    pub component_id: u8,
}

impl MavId {
    /// Whether a message addressed to `(target_system, target_component)` is for `self`:
    /// the system must match (0 = broadcast) and the component must be ours, 0 (pymavlink's
    /// default) or broadcast. Mission messages additionally accept 190 (see the mission service).
    pub fn is_addressed_by(&self, target_system: u8, target_component: u8) -> bool {
        (target_system == self.system_id || target_system == 0)
            && (target_component == self.component_id || target_component == 0)
    }
}
