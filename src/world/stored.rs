//! Changes that must be durable before they are answered: parameters (PARAM_SET) and the
//! mission and fence lists (a committed upload or clear). Each is made on a candidate, saved
//! through the world's [`super::sink::StateSink`], and only then swapped in and answered; a
//! failed save answers ERROR and leaves the state as it was. A stored parameter is applied at
//! once (configs re-derived), or the answer says when it will be (`params::Apply`).

use super::World;
use super::outbound::{LinkId, Outbound};
use crate::mission::store::MissionStore;
use crate::params::Apply;
use crate::protocol::MavId;
use crate::protocol::mission_protocol::Refusal;
use crate::protocol::param_protocol;
use crate::time::SimTime;
use mavlink::dialects::common::{MavMessage, MavMissionResult, MavSeverity};

/// MIS_ITEMS_MAX as the mission service's limit (the metadata range fits; clamp anyway).
pub(super) fn max_items(params: &crate::params::ParamStore) -> u16 {
    params.get_i32("MIS_ITEMS_MAX").map_or(1000, |n| n.clamp(1, i32::from(u16::MAX)) as u16)
}

impl World {
    /// PARAM_REQUEST_LIST / READ / SET: a changed value is stored first, then applied and
    /// echoed; a failed store answers PARAM_ERROR with the unchanged value.
    pub(super) fn handle_params(
        &mut self,
        link: LinkId,
        from: MavId,
        msg: &MavMessage,
        now: SimTime,
        out: &mut Vec<Outbound>,
    ) {
        let before = matches!(msg, MavMessage::PARAM_SET(_)).then(|| self.params.clone());
        let mut r = self.param_svc.handle(now, from, msg, &mut self.params);
        let mut stored = Vec::new();
        if let (Some(name), Some(before)) = (r.changed.first().cloned(), before) {
            match self.sink.save_params(&self.params) {
                Ok(()) => stored = std::mem::take(&mut r.changed),
                Err(e) => {
                    tracing::error!("{e}");
                    self.params = before;
                    r = param_protocol::store_failed(from, &name, &e.to_string(), &self.params);
                }
            }
        }
        out.extend(r.replies.into_iter().map(|(to, m)| super::reply(link, to, m)));
        self.say_all(r.notices, out);
        if !stored.is_empty() {
            self.apply_params(&stored, out);
        }
    }

    /// Re-derives everything read from parameters and says which of `changed` do not apply
    /// at once.
    fn apply_params(&mut self, changed: &[String], out: &mut Vec<Outbound>) {
        self.mission_svc.set_max_items(max_items(&self.params));
        let waiting = self.vehicle.apply_params(&self.params);
        for name in changed {
            let when = match self.params.meta(name).map(|m| m.apply) {
                Some(Apply::Restart) => "applies after restart",
                Some(Apply::Never) => "no effect in flight",
                Some(Apply::Disarmed) if waiting => "applies when disarmed on the ground",
                _ => continue,
            };
            let text = format!("{name} stored; {when}");
            self.say_mav(MavSeverity::MAV_SEVERITY_NOTICE, &text, out);
        }
    }

    /// Saves `next` and swaps it in; a failed save is MISSION_ACK ERROR naming the file and
    /// the OS error, the lists as they were.
    pub(super) fn store_missions(&mut self, next: MissionStore) -> Result<(), Refusal> {
        if let Err(e) = self.sink.save_missions(&next) {
            tracing::error!("{e}");
            return Err(Refusal {
                result: MavMissionResult::MAV_MISSION_ERROR,
                text: format!("Mission not stored, unchanged: {e}"),
            });
        }
        self.missions = next;
        Ok(())
    }
}
