//! `hexpilot run`'s signing options: which key (the command line's wins over the stored one)
//! and which links are exempt from enforcement under `MAV_SIGN_CFG` = 1.

use anyhow::{Result, anyhow};
use clap::ValueEnum;
use hexpilot::protocol::signing::load_key_file;
use hexpilot::runtime::signing_store;
use hexpilot::world::outbound::LinkId;
use hexpilot::world::signing::{KeyChange, SigningSetup};
use std::path::Path;

/// A link of `hexpilot run`, as `--unsigned-link` names it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum LinkName {
    /// The ground-station link (18570+N).
    Gcs,
    /// The API link (14580+N), where MAVSDK and companion software connect.
    Api,
}

impl LinkName {
    /// The world's id of this link (GCS first, API second).
    pub fn id(self) -> LinkId {
        match self {
            LinkName::Gcs => LINK_GCS,
            LinkName::Api => LINK_API,
        }
    }
}

/// The GCS link's id in the world.
pub const LINK_GCS: LinkId = LinkId(0);
/// The API link's id in the world.
pub const LINK_API: LinkId = LinkId(1);

/// The signing setup: `--signing-key` if given (stored in `state_dir` so a restart keeps it;
/// it replaces a different stored key, said in one log line), else the stored key, else none.
/// The own timestamp and replay table come from `state_dir`.
///
/// # Errors
/// The key file (given or stored) is unreadable, readable by others, or not a key: one line.
pub fn setup(
    key_file: Option<&Path>,
    unsigned: &[LinkName],
    state_dir: &Path,
) -> Result<SigningSetup> {
    let stored = signing_store::load_key(state_dir).map_err(|e| anyhow!("{e}"))?;
    let given = key_file.map(load_key_file).transpose().map_err(|e| anyhow!("{e}"))?;
    let key = match (given, stored) {
        (Some(k), stored) => {
            if stored.as_ref().is_some_and(|s| *s != k) {
                tracing::info!(
                    "--signing-key replaces the key stored in {}",
                    state_dir.join(signing_store::KEY_FILE).display()
                );
            }
            if stored.as_ref() != Some(&k)
                && let Err(e) = signing_store::save_key(state_dir, &KeyChange::Set(k.clone()))
            {
                tracing::error!(
                    "{e}; the key is used but a restart without --signing-key forgets it"
                );
            }
            Some(k)
        }
        (None, stored) => stored,
    };
    let (own, streams) = signing_store::load_state(state_dir);
    let mut unsigned_links: Vec<LinkId> = unsigned.iter().map(|l| l.id()).collect();
    unsigned_links.dedup();
    Ok(SigningSetup { key, own, streams, unsigned_links, local_link: Some(LINK_API) })
}
