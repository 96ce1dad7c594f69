//! Offboard mode (PX4 main mode 6): the setpoints a companion or ground station streams, the
//! entry rule, the loss detector and what the helicopter flies.
//!
//! * Every decoded setpoint (`crate::protocol::setpoint`) is resolved at arrival with the
//!   vehicle's state, as PX4's receiver does: an offset is added to where the vehicle is, body
//!   axes turn with the heading it has, a geodetic point goes into the NED frame around home;
//!   the horizontal velocity is limited to MPC_XY_VEL_MAX. It is kept (with its arrival time)
//!   in any mode, so a stream can start before the switch.
//! * Entry: switching to Offboard is refused unless setpoints are arriving at 2 Hz or more:
//!   the newest is at most [`MAX_GAP`] old and, over the last second, no two consecutive ones
//!   (nor the start of the window and the first of them, once the stream is a second old) are
//!   more than [`MAX_GAP`] apart. One fresh setpoint therefore suffices for a stream that has
//!   just begun (MAVSDK's `set_*` then `start()`, which PX4 accepts too: its check is the
//!   setpoint's freshness); a 1 Hz stream or a stale setpoint is refused.
//! * Loss: in Offboard, armed, a newest setpoint older than COM_OF_LOSS_T raises the
//!   `OffboardLost` failsafe with COM_OBL_RC_ACT's action (0 Position, 1 Altitude, 2
//!   Stabilized: those need manual control, which hexpilot does not take yet: Hold; 3 Return,
//!   4 Land, 5 Hold, 6 Terminate, 7 Disarm). Leaving Offboard clears the cause.
//! * Refused setpoints are said once per reason every [`REFUSAL_REPEAT`], never per message.

use super::failsafe::{FailsafeAction, FailsafeCause};
use super::{FlightMode, Severity, Vehicle, VehicleEvent};
use crate::guidance::{AttitudeTarget, Directive, TrackTarget};
use crate::mission::store::MissionStore;
use crate::protocol::setpoint::{
    AttitudeRequest, Axes, PositionRef, PositionSetpoint, SetpointRefusal, SetpointRequest,
};
use crate::time::{SimDuration, SimTime};
use nalgebra::{Quaternion, UnitQuaternion, Vector3};
use std::collections::VecDeque;

/// The longest gap between setpoints of a stream at 2 Hz.
pub const MAX_GAP: SimDuration = SimDuration::from_millis(500);

/// How far back the entry rule looks.
pub const ENTRY_WINDOW: SimDuration = SimDuration::from_secs(1);

/// The same refusal reason is said again only after this long.
pub const REFUSAL_REPEAT: SimDuration = SimDuration::from_secs(10);

/// Most arrival times kept (a flood cannot grow the history).
const MAX_ARRIVALS: usize = 64;

/// What an offboard setpoint asks the helicopter to fly, resolved in the NED frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum OffboardTarget {
    /// Position / velocity / acceleration / heading.
    Track(TrackTarget),
    /// Attitude and thrust.
    Attitude(AttitudeTarget),
}

/// The offboard state: the newest setpoint, its arrival time, the arrival history for the
/// entry rule and when each refusal reason was last said.
#[derive(Debug, Clone, Default)]
pub struct Offboard {
    target: Option<OffboardTarget>,
    arrivals: VecDeque<SimTime>,
    said: [Option<SimTime>; 8],
}

impl Offboard {
    /// The newest setpoint, resolved.
    pub fn target(&self) -> Option<OffboardTarget> {
        self.target
    }

    /// When the newest setpoint arrived.
    pub fn last_at(&self) -> Option<SimTime> {
        self.arrivals.back().copied()
    }

    fn record(&mut self, target: OffboardTarget, now: SimTime) {
        self.target = Some(target);
        if self.arrivals.len() == MAX_ARRIVALS {
            self.arrivals.pop_front();
        }
        self.arrivals.push_back(now);
    }

    /// Whether setpoints arrive at 2 Hz or more at `now` (see the module documentation).
    pub fn streaming(&self, now: SimTime) -> bool {
        let Some(last) = self.last_at() else { return false };
        if now.saturating_since(last) > MAX_GAP {
            return false;
        }
        let start = SimTime(now.as_micros().saturating_sub(ENTRY_WINDOW.as_micros()));
        let mut prev: Option<SimTime> = None;
        for &t in self.arrivals.iter().rev() {
            if let Some(p) = prev
                && p.saturating_since(t) > MAX_GAP
            {
                return false;
            }
            if t <= start {
                return true;
            }
            prev = Some(t);
        }
        // The stream began inside the window: its oldest setpoint starts it.
        true
    }

    /// Whether `refusal` should be said at `now` (once per reason every [`REFUSAL_REPEAT`]).
    fn should_say(&mut self, refusal: &SetpointRefusal, now: SimTime) -> bool {
        let slot = &mut self.said[usize::from(refusal.kind()) % 8];
        let due = slot.is_none_or(|t| now.saturating_since(t) >= REFUSAL_REPEAT);
        if due {
            *slot = Some(now);
        }
        due
    }
}

impl Vehicle {
    /// A decoded setpoint (or its refusal) arrived at `now`: resolved and kept, or the reason
    /// said (once per reason).
    pub fn offboard_setpoint(
        &mut self,
        setpoint: Result<SetpointRequest, SetpointRefusal>,
        now: SimTime,
    ) -> Vec<VehicleEvent> {
        match setpoint {
            Ok(SetpointRequest::Position(p)) => {
                let t = self.resolve_track(&p);
                if let Some(said) = self.refuse_in_zone(&t, now) {
                    // A position in a zone (src/vehicle/airspace.rs): the previous target (or
                    // a hold here) stays, and the stream still counts as alive.
                    let s = self.sensed_yaw_hold();
                    let keep = self.offboard.target.unwrap_or(OffboardTarget::Track(s));
                    self.offboard.record(keep, now);
                    return said;
                }
                self.offboard.record(OffboardTarget::Track(t), now);
                Vec::new()
            }
            Ok(SetpointRequest::Attitude(a)) => {
                self.offboard.record(OffboardTarget::Attitude(resolve_attitude(&a)), now);
                Vec::new()
            }
            Err(refusal) if self.offboard.should_say(&refusal, now) => {
                vec![VehicleEvent::Said(Severity::Warning, refusal.to_string())]
            }
            Err(_) => Vec::new(),
        }
    }

    /// The offboard state.
    pub fn offboard(&self) -> &Offboard {
        &self.offboard
    }

    /// The target flown in Offboard now (None in other modes).
    pub fn offboard_target(&self) -> Option<OffboardTarget> {
        (self.mode == FlightMode::Offboard).then_some(self.offboard.target).flatten()
    }

    /// The entry rule for Offboard at `now`.
    pub(super) fn offboard_entry(&self, now: SimTime) -> Result<(), String> {
        if self.offboard.streaming(now) {
            return Ok(());
        }
        Err("Offboard refused: no offboard setpoints at 2 Hz or more; stream SET_POSITION_TARGET_LOCAL_NED, _GLOBAL_INT or SET_ATTITUDE_TARGET first".into())
    }

    /// The directive flown in Offboard. On the ground a target that does not climb keeps the
    /// vehicle there at idle (PX4's land detector keeps it landed until a setpoint asks for
    /// more than hover); the ground rules then disarm it after COM_DISARM_PRFLT.
    pub(super) fn offboard_directive(&self) -> Option<Directive<'static>> {
        let alt_m = -self.true_pos_ned_m().z;
        if self.heli.on_ground() && !self.offboard_climbing(alt_m) {
            return Some(Directive::Idle);
        }
        match self.offboard.target? {
            OffboardTarget::Track(t) => Some(Directive::Track(t)),
            OffboardTarget::Attitude(a) => Some(Directive::Attitude(a)),
        }
    }

    /// Whether the offboard target asks a vehicle at `alt_m` above home to climb (the ground
    /// rules do not disarm it then).
    pub(super) fn offboard_climbing(&self, alt_m: f64) -> bool {
        match self.offboard_target() {
            Some(OffboardTarget::Track(t)) => {
                t.pos_ned_m.is_some_and(|p| -p.z > alt_m + 0.2)
                    || (t.pos_ned_m.is_none() && t.vel_ned_mps.is_some_and(|v| v.z < -0.1))
                    || (t.pos_ned_m.is_none()
                        && t.vel_ned_mps.is_none()
                        && t.acc_ned_mps2.is_some_and(|a| a.z < -0.1))
            }
            Some(OffboardTarget::Attitude(a)) => a.thrust() > AttitudeTarget::HOVER_THRUST,
            None => false,
        }
    }

    /// The loss detector, every tick: in Offboard, armed, setpoints older than COM_OF_LOSS_T
    /// raise `OffboardLost`; out of Offboard the cause is cleared.
    pub(super) fn offboard_watch(
        &mut self,
        missions: &MissionStore,
        now: SimTime,
        events: &mut Vec<VehicleEvent>,
    ) {
        let cause = FailsafeCause::OffboardLost;
        if self.mode != FlightMode::Offboard {
            if self.failsafe_active(cause) {
                self.clear_failsafe(cause);
            }
            return;
        }
        if !self.armed {
            return;
        }
        let cfg = self.cfg.failsafe;
        let age_s = self
            .offboard
            .last_at()
            .map_or(f64::INFINITY, |t| now.saturating_since(t).as_secs_f64());
        if age_s <= cfg.offboard_loss_s {
            return;
        }
        if let Some(mode) = stick_fallback(cfg.com_obl_rc_act)
            && self.manual_input_present(now)
        {
            // PX4 hands a vehicle with sticks to the pilot in the mode COM_OBL_RC_ACT names.
            let text = format!("Failsafe enabled: no offboard; {} (COM_OBL_RC_ACT)", mode.name());
            self.raise_failsafe(cause, FailsafeAction::Warn, &text, missions, now, events);
            match self.set_mode(mode, missions, now) {
                Ok(ev) => events.extend(ev),
                Err(_) => self.take_over_as_hold(),
            }
            return;
        }
        let action = offboard_loss_action(cfg.com_obl_rc_act);
        let text = format!("Failsafe enabled: no offboard; {} (COM_OBL_RC_ACT)", action.name());
        self.raise_failsafe(cause, action, &text, missions, now, events);
    }

    /// A hand-over to the sticks that could not be made: hold where the vehicle is.
    fn take_over_as_hold(&mut self) {
        self.hold_here();
        self.mode = FlightMode::Hold;
    }

    /// A position setpoint in the NED frame around home, with the vehicle's state now.
    fn resolve_track(&self, p: &PositionSetpoint) -> TrackTarget {
        let here = self.pos_ned_m();
        let yaw = self.heli.sensed_state().yaw_rad();
        let turn = |v: Vector3<f64>, axes: Axes| match axes {
            Axes::Ned => v,
            Axes::Heading => heading_to_ned(v, yaw),
        };
        let pos_ned_m = p.position.map(|r| match r {
            PositionRef::Ned(v) => v,
            PositionRef::Offset(v, axes) => here + turn(v, axes),
            PositionRef::Global { lat_deg, lon_deg, alt_m, above_home } => {
                let (n, e) = self.frame.to_ne_m(lat_deg, lon_deg);
                let alt_rel = if above_home { alt_m } else { alt_m - self.home().alt_amsl_m };
                Vector3::new(n, e, -alt_rel)
            }
        });
        let max = self.cfg.max_xy_mps;
        let vel_ned_mps = p.velocity.map(|(v, axes)| {
            let mut v = turn(v, axes);
            let h = v.xy().norm();
            if h > max {
                v.x *= max / h;
                v.y *= max / h;
            }
            v
        });
        TrackTarget {
            pos_ned_m,
            vel_ned_mps,
            acc_ned_mps2: p.acceleration.map(|(a, axes)| turn(a, axes)),
            yaw_rad: p.yaw_rad,
            yaw_rate_radps: p.yaw_rate_radps,
        }
    }
}

/// The stick mode COM_OBL_RC_ACT hands over to when manual control is present: 0 Position,
/// 1 Altitude, 2 Stabilized.
pub fn stick_fallback(value: i32) -> Option<FlightMode> {
    match value {
        0 => Some(FlightMode::Position),
        1 => Some(FlightMode::Altitude),
        2 => Some(FlightMode::Stabilized),
        _ => None,
    }
}

/// COM_OBL_RC_ACT as an action (PX4's numbers) when no hand-over to the sticks is made: 3
/// Return, 4 Land, 6 Terminate, 7 Disarm; 5 Hold, and Hold too for 0–2 (the stick modes)
/// without manual control and any other number.
pub fn offboard_loss_action(value: i32) -> FailsafeAction {
    match value {
        3 => FailsafeAction::Return,
        4 => FailsafeAction::Land,
        6 => FailsafeAction::Terminate,
        7 => FailsafeAction::Disarm,
        _ => FailsafeAction::Hold,
    }
}

/// A vector in the heading's axes (forward, right, down) in NED.
fn heading_to_ned(v: Vector3<f64>, yaw_rad: f64) -> Vector3<f64> {
    let (s, c) = yaw_rad.sin_cos();
    Vector3::new(c * v.x - s * v.y, s * v.x + c * v.y, v.z)
}

fn resolve_attitude(a: &AttitudeRequest) -> AttitudeTarget {
    AttitudeTarget {
        att_frd_to_ned: a
            .quat_wxyz
            .map(|[w, x, y, z]| UnitQuaternion::from_quaternion(Quaternion::new(w, x, y, z))),
        rate_frd_radps: a.rate_frd_radps,
        thrust_frac: a.thrust_frac,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn at_ms(ms: u64) -> SimTime {
        SimTime(ms * 1000)
    }

    fn stream(every_ms: u64, from_ms: u64, to_ms: u64) -> Offboard {
        let mut o = Offboard::default();
        let t = OffboardTarget::Track(TrackTarget::default());
        let mut ms = from_ms;
        while ms <= to_ms {
            o.record(t, at_ms(ms));
            ms += every_ms;
        }
        o
    }

    #[test]
    fn the_entry_rule_wants_2_hz() {
        assert!(!Offboard::default().streaming(at_ms(1000)), "nothing arrived");
        assert!(stream(200, 0, 3000).streaming(at_ms(3000)), "5 Hz");
        assert!(stream(450, 0, 2700).streaming(at_ms(2800)), "2.2 Hz");
        assert!(!stream(1000, 0, 3000).streaming(at_ms(3100)), "1 Hz");
        assert!(!stream(200, 0, 1000).streaming(at_ms(1600)), "stopped 0.6 s ago");
        assert!(stream(100, 5000, 5000).streaming(at_ms(5050)), "one fresh setpoint starts it");
        let mut gap = stream(100, 0, 1000);
        gap.record(OffboardTarget::Track(TrackTarget::default()), at_ms(1800));
        assert!(!gap.streaming(at_ms(1850)), "a 0.8 s gap in the last second");
    }

    #[test]
    fn loss_actions_follow_px4_numbers() {
        assert_eq!(offboard_loss_action(3), FailsafeAction::Return);
        assert_eq!(offboard_loss_action(4), FailsafeAction::Land);
        assert_eq!(offboard_loss_action(5), FailsafeAction::Hold);
        assert_eq!(offboard_loss_action(0), FailsafeAction::Hold);
        assert_eq!(offboard_loss_action(6), FailsafeAction::Terminate);
        assert_eq!(offboard_loss_action(7), FailsafeAction::Disarm);
    }

    #[test]
    fn body_axes_turn_with_the_heading() {
        let v = heading_to_ned(Vector3::new(1.0, 0.0, 0.5), std::f64::consts::FRAC_PI_2);
        assert!((v - Vector3::new(0.0, 1.0, 0.5)).norm() < 1e-12, "{v:?}");
    }
}
