//! Signing state in the state directory: the key (`signing.key`, one hex line, mode 0600,
//! written atomically) and the own timestamp with the replay table (`signing_state.txt`, saved
//! every [`SAVE_EVERY`] while it changes and at exit), so a restart keeps the vehicle's
//! timestamp monotonic and still refuses frames it accepted shortly before.
//!
//! Also the one wall-clock read signing needs ([`wall_timestamp`]) and the rate-limited log of
//! dropped frames ([`DropLog`]: at most one line a second per peer address).

use crate::persist::{self, SaveError};
use crate::protocol::signing::{
    DEFAULT_STREAM_CAPACITY, KeyFileError, OwnTimestamp, SignTimestamp, SigningKey, StreamKey,
    load_key_file,
};
use crate::world::signing::{DropCause, KeyChange, SigningSnapshot};
use std::collections::BTreeMap;
use std::net::SocketAddr;
use std::path::{Path, PathBuf};
use std::time::Duration;
use tokio::time::Instant;

/// The stored key, in the state directory.
pub const KEY_FILE: &str = "signing.key";
/// The stored own timestamp and replay table, in the state directory.
pub const STATE_FILE: &str = "signing_state.txt";
/// How often the own timestamp and replay table are saved while they change (wall time).
pub const SAVE_EVERY: Duration = Duration::from_secs(10);
/// Added to the persisted own timestamp at start (10 s in 10 µs units, one save interval): a
/// vehicle killed between two saves signed frames up to about that much later, so the first
/// timestamp after a restart is past them even when the wall clock went back.
const RESTART_MARGIN: u64 = 1_000_000;

/// The wall clock as a signing timestamp (the only wall-clock date signing reads).
#[expect(clippy::disallowed_methods, reason = "signing timestamps are wall-clock dates")]
pub fn wall_timestamp() -> SignTimestamp {
    let unix_us = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| u64::try_from(d.as_micros()).unwrap_or(u64::MAX));
    SignTimestamp::from_unix_us(unix_us)
}

/// The key stored in `dir`, if any.
///
/// # Errors
/// The stored file is unreadable, not private (0600) or not a key: one line naming the fix.
pub fn load_key(dir: &Path) -> Result<Option<SigningKey>, KeyFileError> {
    let path = dir.join(KEY_FILE);
    if !path.exists() {
        return Ok(None);
    }
    load_key_file(&path).map(Some)
}

/// Stores (0600, atomically) or removes the key in `dir`.
///
/// # Errors
/// [`SaveError`] naming the file and the step.
pub fn save_key(dir: &Path, change: &KeyChange) -> Result<(), SaveError> {
    let path = dir.join(KEY_FILE);
    match change {
        KeyChange::Set(key) => {
            persist::save_private(&path, format!("{}\n", key.to_hex()).as_bytes())
        }
        KeyChange::Cleared => match std::fs::remove_file(&path) {
            Err(e) if e.kind() != std::io::ErrorKind::NotFound => {
                Err(SaveError { path, step: "removing the stored key", source: e })
            }
            _ => Ok(()),
        },
    }
}

/// The own timestamp (plus the restart margin) and replay table stored in `dir`; a missing
/// file is a first boot, a line that does not parse is skipped with a warning.
pub fn load_state(dir: &Path) -> (OwnTimestamp, Vec<(StreamKey, SignTimestamp)>) {
    let path = dir.join(STATE_FILE);
    let Ok(text) = std::fs::read_to_string(&path) else {
        return (OwnTimestamp::new(), Vec::new());
    };
    let (own, streams, bad) = parse_state(&text);
    if bad > 0 {
        tracing::warn!("{}: skipped {bad} lines that do not parse", path.display());
    }
    (OwnTimestamp::from_persisted(own.saturating_add(RESTART_MARGIN)), streams)
}

fn parse_state(text: &str) -> (u64, Vec<(StreamKey, SignTimestamp)>, usize) {
    let (mut own, mut streams, mut bad) = (0, Vec::new(), 0);
    for line in text.lines().map(str::trim).filter(|l| !l.is_empty() && !l.starts_with('#')) {
        let f: Vec<&str> = line.split_whitespace().collect();
        match f.as_slice() {
            ["own", t] => match t.parse() {
                Ok(t) => own = t,
                Err(_) => bad += 1,
            },
            ["stream", s, c, l, t] => match (s.parse(), c.parse(), l.parse(), t.parse()) {
                (Ok(system_id), Ok(component_id), Ok(link_id), Ok(t)) => {
                    streams.push((
                        StreamKey { system_id, component_id, link_id },
                        SignTimestamp::new(t),
                    ));
                }
                _ => bad += 1,
            },
            _ => bad += 1,
        }
    }
    // The table keeps at most its capacity; the last lines are the most recent streams.
    let extra = streams.len().saturating_sub(DEFAULT_STREAM_CAPACITY);
    streams.drain(..extra);
    (own, streams, bad)
}

fn format_state(snap: &SigningSnapshot) -> String {
    let mut s = String::from(
        "# hexpilot signing state: own timestamp, then the last accepted timestamp per\n\
         # stream (system id, component id, link id); 10 us units since 2015-01-01 UTC\n",
    );
    s.push_str(&format!("own {}\n", snap.own));
    for (k, t) in &snap.streams {
        let line =
            format!("stream {} {} {} {}\n", k.system_id, k.component_id, k.link_id, t.units_10us());
        s.push_str(&line);
    }
    s
}

/// Saves the signing state of a running vehicle when it changed, at most every [`SAVE_EVERY`].
#[derive(Debug)]
pub struct StateSaver {
    dir: PathBuf,
    last: Option<SigningSnapshot>,
    last_at: Option<Instant>,
}

impl StateSaver {
    /// A saver for the state directory `dir`.
    pub fn new(dir: PathBuf) -> Self {
        Self { dir, last: None, last_at: None }
    }

    /// Whether a save is due: `force` (exit) or [`SAVE_EVERY`] passed since the last attempt.
    pub fn due(&self, force: bool) -> bool {
        force || self.last_at.is_none_or(|t| t.elapsed() >= SAVE_EVERY)
    }

    /// Saves `snap` if it differs from the last one saved (call when [`StateSaver::due`]).
    pub fn save(&mut self, snap: SigningSnapshot) {
        self.last_at = Some(Instant::now());
        if self.last.as_ref() == Some(&snap) {
            return;
        }
        match persist::save(&self.dir.join(STATE_FILE), format_state(&snap).as_bytes()) {
            Ok(()) => self.last = Some(snap),
            Err(e) => tracing::error!("{e}"),
        }
    }
}

/// Peers whose drops are remembered for rate limiting; the least recently logged is forgotten.
const MAX_LOGGED_PEERS: usize = 64;
/// At most one log line per peer in this time.
const LOG_EVERY: Duration = Duration::from_secs(1);

/// Logs dropped frames at most once a second per peer address, with the count suppressed since.
#[derive(Debug, Default)]
pub struct DropLog {
    peers: BTreeMap<SocketAddr, (Instant, u64)>,
}

impl DropLog {
    /// Notes one dropped frame from `addr` on the link named `link`.
    pub fn note(&mut self, link: &str, addr: SocketAddr, cause: DropCause) {
        let now = Instant::now();
        if let Some((at, suppressed)) = self.peers.get_mut(&addr)
            && now.duration_since(*at) < LOG_EVERY
        {
            *suppressed += 1;
            return;
        }
        let suppressed = self.peers.get(&addr).map_or(0, |p| p.1);
        if !self.peers.contains_key(&addr)
            && self.peers.len() >= MAX_LOGGED_PEERS
            && let Some(oldest) = self.peers.iter().min_by_key(|(_, (at, _))| *at).map(|(a, _)| *a)
        {
            self.peers.remove(&oldest);
        }
        self.peers.insert(addr, (now, 0));
        tracing::warn!(
            "{link} link: dropped a frame from {addr}: {} ({suppressed} more from it since the last line)",
            cause.as_str()
        );
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn state_text_round_trips_and_skips_bad_lines() {
        let k = StreamKey { system_id: 255, component_id: 190, link_id: 3 };
        let snap = SigningSnapshot { own: 42, streams: vec![(k, SignTimestamp::new(40))] };
        let text = format_state(&snap) + "stream x 1 2 3\nnonsense\n";
        let (own, streams, bad) = parse_state(&text);
        assert_eq!((own, streams, bad), (42, snap.streams, 2));
    }

    #[test]
    fn a_restart_starts_past_the_saved_timestamp() {
        let dir = tempfile::tempdir().expect("tempdir");
        let snap = SigningSnapshot { own: 5_000, streams: Vec::new() };
        persist::save(&dir.path().join(STATE_FILE), format_state(&snap).as_bytes()).expect("save");
        let (own, _) = load_state(dir.path());
        assert_eq!(own.to_persisted(), 5_000 + RESTART_MARGIN);
        assert_eq!(load_state(&dir.path().join("none")).0.to_persisted(), 0);
    }
}
