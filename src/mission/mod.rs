//! Missions: the stored item lists (mission, fence, rally) and their interpretation.
pub mod fence;
pub mod item;
pub mod nav;
