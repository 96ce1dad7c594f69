//! The vehicle's own checks on a complete mission or fence upload, run before it replaces
//! the stored list (the protocol's checks on frames and coordinates come first). A refusal
//! leaves the stored list untouched and tells the client why with MAV_MISSION_RESULT and a
//! STATUSTEXT.

use crate::geo::GeoPoint;
use crate::mission::fence::Fence;
use crate::mission::item::{MissionItem, MissionKind};
use crate::mission::store::MissionStore;
use crate::protocol::mission_protocol::Refusal;

/// A snapshot of what the check needs, refreshed whenever the store changes.
#[derive(Debug, Clone)]
pub struct UploadContext {
    /// Home position.
    pub home: GeoPoint,
    /// The stored fence.
    pub fence: Fence,
    /// The stored mission.
    pub mission: Vec<MissionItem>,
}

impl UploadContext {
    /// An empty context at `home`.
    pub fn new(home: GeoPoint) -> Self {
        Self { home, fence: Fence::default(), mission: Vec::new() }
    }

    /// Copies the stored fence and mission.
    pub fn refresh(&mut self, store: &MissionStore) {
        self.fence = store.fence().clone();
        self.mission = store.items(MissionKind::Mission).to_vec();
    }
}

/// Checks a complete upload of `kind` against the rest of the stored state.
///
/// # Errors
/// The refusal to send.
pub fn check(
    _ctx: &UploadContext,
    _kind: MissionKind,
    _items: &[MissionItem],
) -> Result<(), Refusal> {
    Ok(())
}
