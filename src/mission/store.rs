//! The vehicle's stored item lists: the mission, the fence (items plus the parsed [`Fence`]),
//! the current mission seq and a version counter per list. Rally points are not stored.
//!
//! The store only changes as a whole: [`MissionStore::replace`] validates the complete list
//! first and leaves everything untouched on error, so a refused upload never leaves a partial
//! list behind.

use super::fence::Fence;
use super::item::{MissionItem, MissionKind};
use super::validate::{ValidationError, validate_list};

/// The stored lists. Fields are private so the parsed fence always matches the fence items.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct MissionStore {
    mission: Vec<MissionItem>,
    fence_items: Vec<MissionItem>,
    fence: Fence,
    current_seq: u16,
    mission_version: u32,
    fence_version: u32,
}

impl MissionStore {
    /// An empty store (no mission, no fence, current seq 0, versions 0).
    pub fn new() -> Self {
        Self::default()
    }

    /// The stored items of `kind` (rally is always empty).
    pub fn items(&self, kind: MissionKind) -> &[MissionItem] {
        match kind {
            MissionKind::Mission => &self.mission,
            MissionKind::Fence => &self.fence_items,
            MissionKind::Rally => &[],
        }
    }

    /// Number of stored items of `kind`, saturated to u16 (MISSION_COUNT's field).
    pub fn count(&self, kind: MissionKind) -> u16 {
        u16::try_from(self.items(kind).len()).unwrap_or(u16::MAX)
    }

    /// The parsed fence (empty when no fence is stored).
    pub fn fence(&self) -> &Fence {
        &self.fence
    }

    /// The current (active) mission seq; 0 when the mission is empty.
    pub fn current_seq(&self) -> u16 {
        self.current_seq
    }

    /// How many times the list of `kind` was replaced or cleared (rally: always 0).
    pub fn version(&self, kind: MissionKind) -> u32 {
        match kind {
            MissionKind::Mission => self.mission_version,
            MissionKind::Fence => self.fence_version,
            MissionKind::Rally => 0,
        }
    }

    /// Replaces the whole list of `kind` after validating it. For the mission, the current
    /// seq becomes the first item flagged `current`, else 0 (as PX4 does).
    ///
    /// # Errors
    /// The first validation problem; the store is unchanged. Rally lists are refused with
    /// [`ValidationError::WrongList`] unless empty.
    pub fn replace(
        &mut self,
        kind: MissionKind,
        items: Vec<MissionItem>,
    ) -> Result<(), ValidationError> {
        validate_list(kind, &items)?;
        match kind {
            MissionKind::Mission => {
                self.current_seq = items.iter().position(|i| i.current).unwrap_or(0) as u16;
                self.mission = items;
                self.mission_version = self.mission_version.wrapping_add(1);
            }
            MissionKind::Fence => {
                self.fence = Fence::from_items(&items)?;
                self.fence_items = items;
                self.fence_version = self.fence_version.wrapping_add(1);
            }
            MissionKind::Rally => {
                if let Some(first) = items.first() {
                    return Err(ValidationError::WrongList {
                        seq: first.seq,
                        command: first.command,
                        kind,
                    });
                }
            }
        }
        Ok(())
    }

    /// Clears the list of `kind` (the mission's current seq returns to 0).
    pub fn clear(&mut self, kind: MissionKind) {
        match kind {
            MissionKind::Mission => {
                self.mission.clear();
                self.current_seq = 0;
                self.mission_version = self.mission_version.wrapping_add(1);
            }
            MissionKind::Fence => {
                self.fence_items.clear();
                self.fence = Fence::default();
                self.fence_version = self.fence_version.wrapping_add(1);
            }
            MissionKind::Rally => {}
        }
    }

    /// Sets the current mission seq; returns false (and changes nothing) if `seq` is not an
    /// item of the stored mission.
    pub fn set_current(&mut self, seq: u16) -> bool {
        if usize::from(seq) < self.mission.len() {
            self.current_seq = seq;
            true
        } else {
            false
        }
    }

    /// Restores a store from persisted parts, validating everything.
    ///
    /// # Errors
    /// A list that does not validate.
    pub fn from_parts(
        mission: Vec<MissionItem>,
        fence_items: Vec<MissionItem>,
        current_seq: u16,
        versions: (u32, u32),
    ) -> Result<Self, ValidationError> {
        let mut s = MissionStore::new();
        s.replace(MissionKind::Mission, mission)?;
        s.replace(MissionKind::Fence, fence_items)?;
        if !s.set_current(current_seq) {
            s.current_seq = 0;
        }
        s.mission_version = versions.0;
        s.fence_version = versions.1;
        Ok(s)
    }
}
