//! The MAVLink parameter service (sans-IO): PARAM_REQUEST_LIST / PARAM_REQUEST_READ /
//! PARAM_SET in, PARAM_VALUE (plus PARAM_ERROR and STATUSTEXT on refusals) out.
//!
//! Rules (after PX4's `mavlink_parameters.cpp`; documented in docs/protocol.md):
//! - `param_count` is the store's constant length; `param_index` the stable name order.
//! - Reads by index (`param_index >= 0`) ignore the name; reads by name use index −1. Replies
//!   always carry the real index. An unknown name or index gets PARAM_ERROR DOES_NOT_EXIST.
//! - PARAM_SET is applied and echoed with the stored value, type and index. A refused set
//!   (unknown name, wrong type, NaN/inf, non-integral, out of range) stores nothing and answers
//!   PARAM_ERROR, then (for known names) the echo of the unchanged value, then one STATUSTEXT.
//! - Wire encoding is byte-wise, as PX4 (`MAV_PROTOCOL_CAPABILITY_PARAM_ENCODE_BYTEWISE`): an
//!   INT32's bits are the float field's bits. Like PX4 since 1.12, a PARAM_SET whose
//!   `param_type` differs from the parameter's type is refused (TYPE_MISMATCH), not converted.
//! - Addressing: `target_system` ours or 0, `target_component` ours or 0 (MAV_COMP_ID_ALL).
//! - `_HASH_CHECK` (PX4's cache handshake, which we never start) and empty names are ignored.
//!
//! Replies are addressed to the requester (`(from, message)`); PARAM_VALUE itself carries no
//! target, so the runtime may also broadcast echoes to every ground station.

use std::collections::BTreeMap;

use mavlink::dialects::common::{
    MavMessage, MavParamError, MavParamType, MavSeverity, PARAM_ERROR_DATA, PARAM_VALUE_DATA,
};

use super::{MavId, Notice};
use crate::params::{ParamError, ParamStore, ParamType, ParamValue, format_number};
use crate::time::SimTime;

/// `param_index` for unsolicited PARAM_VALUE messages (a value changed by the vehicle itself).
pub const PARAM_INDEX_UNSOLICITED: u16 = 65535;

/// What one call produced.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ParamOutput {
    /// Messages to send, each with the peer it answers.
    pub replies: Vec<(MavId, MavMessage)>,
    /// Names whose stored value changed (persist them; re-read configs).
    pub changed: Vec<String>,
    /// STATUSTEXTs to send (after the replies).
    pub notices: Vec<Notice>,
}

/// The parameter service of one component.
#[derive(Debug, Clone)]
pub struct ParamService {
    own: MavId,
    max_per_poll: Option<usize>,
    streams: BTreeMap<MavId, usize>,
}

/// Encodes a value for PARAM_VALUE / PARAM_SET: REAL32 as the float, INT32 byte-wise.
pub fn encode_value(value: ParamValue) -> (f32, MavParamType) {
    match value {
        ParamValue::Real32(v) => (v, MavParamType::MAV_PARAM_TYPE_REAL32),
        ParamValue::Int32(v) => (f32::from_bits(v as u32), MavParamType::MAV_PARAM_TYPE_INT32),
    }
}

/// Decodes a wire value of `ty` (byte-wise for INT32); `None` for types hexpilot does not use.
pub fn decode_value(raw: f32, ty: MavParamType) -> Option<ParamValue> {
    match ty {
        MavParamType::MAV_PARAM_TYPE_REAL32 => Some(ParamValue::Real32(raw)),
        MavParamType::MAV_PARAM_TYPE_INT32 => Some(ParamValue::Int32(raw.to_bits() as i32)),
        _ => None,
    }
}

/// The name in a 16-byte `param_id` (up to the first NUL; all 16 bytes if none). `None` if it
/// is not valid UTF-8.
pub fn param_id_str(id: &[u8]) -> Option<&str> {
    let end = id.iter().position(|&b| b == 0).unwrap_or(id.len());
    std::str::from_utf8(&id[..end]).ok()
}

/// A PARAM_VALUE for the parameter at `index` (`None` if out of range). Pass
/// [`PARAM_INDEX_UNSOLICITED`]-style overrides through `index_field` when broadcasting a change
/// the vehicle made itself; otherwise use `index as u16`.
pub fn param_value_message(
    store: &ParamStore,
    index: usize,
    index_field: u16,
) -> Option<MavMessage> {
    let (meta, value) = store.at(index)?;
    let (param_value, param_type) = encode_value(value);
    Some(MavMessage::PARAM_VALUE(PARAM_VALUE_DATA {
        param_value,
        param_count: count_u16(store),
        param_index: index_field,
        param_id: meta.name.as_str().into(),
        param_type,
    }))
}

fn count_u16(store: &ParamStore) -> u16 {
    u16::try_from(store.len()).unwrap_or(u16::MAX - 1)
}

fn value_at(store: &ParamStore, index: usize) -> Option<MavMessage> {
    let field = u16::try_from(index).ok()?;
    param_value_message(store, index, field)
}

fn param_error(to: MavId, name: &str, index: i16, error: MavParamError) -> MavMessage {
    MavMessage::PARAM_ERROR(PARAM_ERROR_DATA {
        param_index: index,
        target_system: to.system_id,
        target_component: to.component_id,
        param_id: name.into(),
        error,
    })
}

impl ParamOutput {
    fn warn(&mut self, text: impl Into<String>) {
        self.notices
            .push(Notice { severity: MavSeverity::MAV_SEVERITY_WARNING, text: text.into() });
    }
}

/// The short STATUSTEXT line for a refused set (fits 50 bytes for 16-character names).
fn refusal_text(store: &ParamStore, err: &ParamError) -> String {
    match err {
        ParamError::Unknown { name } => format!("Param {name}: unknown"),
        ParamError::WrongType { name, expected, .. } => format!("Param {name}: send as {expected}"),
        ParamError::NotFinite { name, .. } => format!("Param {name}: value not finite"),
        ParamError::NotIntegral { name, value } => format!("Param {name}={value:.3}: not int"),
        ParamError::OutOfRange { name, value, min, max, .. } => {
            let ty = store.meta(name).map_or(ParamType::Real32, |m| m.ty);
            let (v, lo, hi) = (short(ty, *value), short(ty, *min), short(ty, *max));
            format!("{name}={v} refused: {lo}..{hi}")
        }
        ParamError::NotListed { name, value, values } => {
            format!("{name}={value} refused: one of {values}")
        }
    }
}

/// A number short enough for a 50-byte STATUSTEXT: plain below 1e6, else 3-digit exponent form.
fn short(ty: ParamType, v: f64) -> String {
    if v.abs() >= 1e6 { format!("{v:.2e}") } else { format_number(ty, v) }
}

impl ParamService {
    /// A service for component `own` that answers PARAM_REQUEST_LIST with one burst.
    pub fn new(own: MavId) -> Self {
        ParamService { own, max_per_poll: None, streams: BTreeMap::new() }
    }

    /// A service that streams PARAM_REQUEST_LIST answers through [`ParamService::poll`], at
    /// most `max_per_poll` messages per call (for slow links; loopback clients take bursts).
    pub fn paced(own: MavId, max_per_poll: usize) -> Self {
        ParamService { own, max_per_poll: Some(max_per_poll.max(1)), streams: BTreeMap::new() }
    }

    /// Whether a paced list download is still in progress.
    pub fn is_streaming(&self) -> bool {
        !self.streams.is_empty()
    }

    /// Handles one incoming message; anything that is not a parameter message for us yields an
    /// empty output. Never panics.
    pub fn handle(
        &mut self,
        _now: SimTime,
        from: MavId,
        msg: &MavMessage,
        store: &mut ParamStore,
    ) -> ParamOutput {
        let mut out = ParamOutput::default();
        match msg {
            MavMessage::PARAM_REQUEST_LIST(d)
                if self.own.is_addressed_by(d.target_system, d.target_component) =>
            {
                self.request_list(from, store, &mut out);
            }
            MavMessage::PARAM_REQUEST_READ(d)
                if self.own.is_addressed_by(d.target_system, d.target_component) =>
            {
                read(from, d.param_index, &d.param_id[..], store, &mut out);
            }
            MavMessage::PARAM_SET(d)
                if self.own.is_addressed_by(d.target_system, d.target_component) =>
            {
                set(from, &d.param_id[..], d.param_value, d.param_type, store, &mut out);
            }
            _ => {}
        }
        out
    }

    fn request_list(&mut self, from: MavId, store: &ParamStore, out: &mut ParamOutput) {
        if self.max_per_poll.is_some() {
            // A repeated request restarts that peer's stream from index 0.
            self.streams.insert(from, 0);
            return;
        }
        for index in 0..store.len() {
            if let Some(m) = value_at(store, index) {
                out.replies.push((from, m));
            }
        }
    }

    /// Emits the next part of paced list downloads (round-robin over peers, at most
    /// `max_per_poll` messages in total). Returns nothing for a burst-mode service.
    pub fn poll(&mut self, _now: SimTime, store: &ParamStore) -> ParamOutput {
        let mut out = ParamOutput::default();
        let Some(budget) = self.max_per_poll else {
            return out;
        };
        while out.replies.len() < budget && !self.streams.is_empty() {
            let peers: Vec<(MavId, usize)> = self.streams.iter().map(|(p, n)| (*p, *n)).collect();
            for (peer, next) in peers {
                if out.replies.len() >= budget {
                    break;
                }
                if let Some(m) = value_at(store, next) {
                    out.replies.push((peer, m));
                }
                if next + 1 >= store.len() {
                    self.streams.remove(&peer);
                } else {
                    self.streams.insert(peer, next + 1);
                }
            }
        }
        out
    }
}

fn read(from: MavId, index: i16, id: &[u8], store: &ParamStore, out: &mut ParamOutput) {
    let name = param_id_str(id).unwrap_or("");
    let found = if index >= 0 {
        value_at(store, index as usize)
    } else if name.is_empty() || name == "_HASH_CHECK" {
        return;
    } else {
        store.index_of(name).and_then(|i| value_at(store, i))
    };
    match found {
        Some(m) => out.replies.push((from, m)),
        None => {
            let shown = if index >= 0 { "" } else { name };
            out.replies.push((from, param_error(from, shown, index, missing())));
        }
    }
}

fn missing() -> MavParamError {
    MavParamError::MAV_PARAM_ERROR_DOES_NOT_EXIST
}

fn set(
    from: MavId,
    id: &[u8],
    raw: f32,
    ty: MavParamType,
    store: &mut ParamStore,
    out: &mut ParamOutput,
) {
    let Some(name) = param_id_str(id) else {
        let text = "Param set refused: name is not valid text";
        out.warn(text);
        return;
    };
    if name.is_empty() || name == "_HASH_CHECK" {
        return;
    }
    let Some(index) = store.index_of(name) else {
        let err = ParamError::Unknown { name: name.to_string() };
        tracing::debug!("PARAM_SET from {from:?} refused: {err}");
        out.replies.push((from, param_error(from, name, -1, missing())));
        let text = refusal_text(store, &err);
        out.warn(text);
        return;
    };
    let before = store.at(index).map(|(_, v)| v);
    let result = match decode_value(raw, ty) {
        Some(v) => store.set_index(index, v),
        None => Err(ParamError::WrongType {
            name: name.to_string(),
            expected: store.metas()[index].ty,
            got: format!("{ty:?}"),
        }),
    };
    match result {
        Ok(()) => {
            if before != store.at(index).map(|(_, v)| v) {
                out.changed.push(name.to_string());
            }
            if let Some(m) = value_at(store, index) {
                out.replies.push((from, m));
            }
        }
        Err(err) => refuse(from, index, &err, store, out),
    }
}

/// The answer to a PARAM_SET whose new value could not be stored (the owner has put the old
/// value back into `store`): PARAM_ERROR PERMISSION_DENIED (MAVLink has no "write failed"
/// code), the echo of the unchanged value and one STATUSTEXT with `why` (the path and the OS
/// error). Replaces the service's answer for that set.
pub fn store_failed(from: MavId, name: &str, why: &str, store: &ParamStore) -> ParamOutput {
    let mut out = ParamOutput::default();
    let index = store.index_of(name);
    let index_field = index.and_then(|i| i16::try_from(i).ok()).unwrap_or(-1);
    let code = MavParamError::MAV_PARAM_ERROR_PERMISSION_DENIED;
    out.replies.push((from, param_error(from, name, index_field, code)));
    if let Some(m) = index.and_then(|i| value_at(store, i)) {
        out.replies.push((from, m));
    }
    out.notices.push(Notice {
        severity: MavSeverity::MAV_SEVERITY_ERROR,
        text: format!("Param {name} not stored, unchanged: {why}"),
    });
    out
}

/// PARAM_ERROR, the echo of the unchanged value, and one STATUSTEXT for a refused set.
fn refuse(from: MavId, index: usize, err: &ParamError, store: &ParamStore, out: &mut ParamOutput) {
    tracing::debug!("PARAM_SET from {from:?} refused: {err}");
    let code = match err {
        ParamError::WrongType { .. } => MavParamError::MAV_PARAM_ERROR_TYPE_MISMATCH,
        ParamError::Unknown { .. } => missing(),
        _ => MavParamError::MAV_PARAM_ERROR_VALUE_OUT_OF_RANGE,
    };
    let name = store.at(index).map_or("", |(m, _)| m.name.as_str());
    let index_field = i16::try_from(index).unwrap_or(-1);
    out.replies.push((from, param_error(from, name, index_field, code)));
    if let Some(m) = value_at(store, index) {
        out.replies.push((from, m));
    }
    let text = refusal_text(store, err);
    out.warn(text);
}
