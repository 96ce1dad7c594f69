//! Where the world makes a change durable before it ACKs it: the [`StateSink`] port.
//!
//! The world saves a candidate mission store or parameter store through the sink first and
//! answers only after that: MISSION_ACK ACCEPTED and the PARAM_VALUE echo mean "in use and
//! stored"; a failed save answers MISSION_ACK ERROR / PARAM_ERROR with the [`SaveError`] line
//! (path, step, OS error) as a STATUSTEXT and keeps the state as it was. The runtime passes a
//! [`DirSink`] over its state directory; `hexpilot fly` and tests keep the default
//! [`MemorySink`] (nothing to store).

use crate::mission::persist as mission_persist;
use crate::mission::store::MissionStore;
use crate::params::ParamStore;
use crate::persist::SaveError;
use std::path::PathBuf;

/// Makes mission and parameter state durable.
pub trait StateSink: std::fmt::Debug + Send {
    /// Stores the mission and fence lists.
    ///
    /// # Errors
    /// The save that failed; the stored copy is then the previous one.
    fn save_missions(&mut self, missions: &MissionStore) -> Result<(), SaveError>;

    /// Stores the parameters that differ from the startup baseline.
    ///
    /// # Errors
    /// The save that failed; the stored copy is then the previous one.
    fn save_params(&mut self, params: &ParamStore) -> Result<(), SaveError>;
}

/// Stores nothing (state lives as long as the process): `hexpilot fly` and tests.
#[derive(Debug, Default, Clone, Copy)]
pub struct MemorySink;

impl StateSink for MemorySink {
    fn save_missions(&mut self, _: &MissionStore) -> Result<(), SaveError> {
        Ok(())
    }
    fn save_params(&mut self, _: &ParamStore) -> Result<(), SaveError> {
        Ok(())
    }
}

/// Stores in a state directory: `missions.json` and `params.params`, each written atomically.
#[derive(Debug, Clone)]
pub struct DirSink {
    dir: PathBuf,
}

impl DirSink {
    /// A sink over `dir` (created on the first save).
    pub fn new(dir: PathBuf) -> Self {
        Self { dir }
    }
}

impl StateSink for DirSink {
    fn save_missions(&mut self, missions: &MissionStore) -> Result<(), SaveError> {
        mission_persist::save(&self.dir, missions)
    }
    fn save_params(&mut self, params: &ParamStore) -> Result<(), SaveError> {
        params.save_overrides(&self.dir)
    }
}
