//! Missions: the stored item lists (mission, fence, rally), their validation and persistence,
//! and their interpretation into navigation steps.
pub mod feasibility;
pub mod fence;
pub mod geometry;
pub mod item;
pub mod nav;
pub mod persist;
pub mod store;
pub mod validate;
