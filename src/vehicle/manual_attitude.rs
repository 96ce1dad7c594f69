//! The stick modes flown through the attitude path ([`Directive::Attitude`]): Altitude
//! (PX4's ALTCTL), Stabilized (STAB) and Manual (MANUAL; for a rotary-wing vehicle PX4 flies
//! it as Stabilized, and so does hexpilot).
//!
//! In all three the pitch and roll sticks command a tilt (forward stick nose down, right stick
//! right side down) up to HCTL_TILT_MAX, the yaw stick a heading rate up to MPC_MAN_Y_MAX (a
//! centred yaw stick holds the heading). Nothing holds the position: wind drifts the vehicle.
//! * Altitude: the throttle commands a climb rate as in Position mode (centred holds the
//!   altitude); the thrust comes from a height loop with the HCTL_HGT_* gains. On the ground
//!   the vehicle idles until the throttle asks to climb.
//! * Stabilized / Manual: the throttle is the thrust itself (0..1, centred 0.5 hovers, as
//!   PX4's MPC_THR_HOVER rescaling does).

use super::manual::{Sticks, expo_deadzone};
use super::{FlightMode, Vehicle};
use crate::control::{Pid, wrap_angle_rad};
use crate::dynamics::GRAVITY_MPS2;
use crate::guidance::{AttitudeTarget, Directive};
use crate::time::SimTime;
use nalgebra::UnitQuaternion;

/// How far the altitude reference may run ahead of the vehicle, m.
const ALT_LEAD_M: f64 = 2.0;

/// What the attitude stick modes remember between ticks.
#[derive(Debug, Clone, Default)]
pub struct AttitudeModeState {
    /// Heading reference, rad.
    yaw_rad: Option<f64>,
    /// Altitude mode: the altitude reference, m above home, and the height loop.
    alt_ref_m: Option<f64>,
    height: Option<Pid>,
    directive: Option<Directive<'static>>,
}

/// Whether `mode` is flown through the attitude path from sticks.
pub fn is_attitude_stick_mode(mode: FlightMode) -> bool {
    matches!(mode, FlightMode::Altitude | FlightMode::Stabilized | FlightMode::Manual)
}

impl Vehicle {
    /// Updates the attitude stick modes' directive for the tick ending at `now`.
    pub(super) fn attitude_modes_step(&mut self, now: SimTime, dt_s: f64) {
        if !is_attitude_stick_mode(self.mode) || !self.armed {
            self.attitude_modes = AttitudeModeState::default();
            return;
        }
        let sticks = self.sticks(now);
        let cfg = self.cfg.manual;
        let s = *self.heli.sensed_state();
        let (_, rate) = cfg.stick_command(&sticks);
        let yaw_now = s.yaw_rad();
        let st = &mut self.attitude_modes;
        let yaw = st.yaw_rad.get_or_insert(yaw_now);
        if rate != 0.0 {
            let ahead = wrap_angle_rad(*yaw + rate * dt_s - yaw_now).clamp(-0.5, 0.5);
            *yaw = wrap_angle_rad(yaw_now + ahead);
        }
        let yaw = *yaw;
        let tilt = self.cfg.gains.tilt_max_rad;
        let roll = expo_deadzone(sticks.y, 0.0, cfg.deadzone) * tilt;
        let pitch = -expo_deadzone(sticks.x, 0.0, cfg.deadzone) * tilt;
        let thrust = match self.mode {
            FlightMode::Altitude => {
                let Some(t) = self.altitude_thrust(&sticks, roll, pitch, dt_s) else {
                    self.attitude_modes.directive = Some(Directive::Idle);
                    return;
                };
                t
            }
            _ => sticks.z,
        };
        self.attitude_modes.directive = Some(Directive::Attitude(AttitudeTarget {
            att_frd_to_ned: Some(UnitQuaternion::from_euler_angles(roll, pitch, yaw)),
            rate_frd_radps: [None, None, Some(rate)],
            thrust_frac: Some(thrust),
        }));
    }

    /// Altitude mode's thrust for the throttle: a climb rate (centred: hold) flown by a height
    /// loop. None on the ground while the throttle does not ask to climb (idle).
    fn altitude_thrust(
        &mut self,
        sticks: &Sticks,
        roll: f64,
        pitch: f64,
        dt_s: f64,
    ) -> Option<f64> {
        let climb = self.cfg.manual.stick_command(sticks).0.z;
        let s = *self.heli.sensed_state();
        let alt = -s.pos_ned_m.z;
        let st = &mut self.attitude_modes;
        if self.heli.on_ground() && climb <= 0.0 {
            st.alt_ref_m = None;
            st.height = None;
            return None;
        }
        let r = st.alt_ref_m.unwrap_or(alt) + climb * dt_s;
        let r = r.clamp(alt - ALT_LEAD_M, alt + ALT_LEAD_M);
        st.alt_ref_m = Some(r);
        let pid = st.height.get_or_insert_with(|| Pid::new(self.cfg.gains.height));
        let out =
            pid.update_with_rate(r - alt, -s.vel_ned_mps.z, climb, dt_s, self.heli.on_ground());
        let tilt_cos = (roll.cos() * pitch.cos()).max(0.5);
        Some(((GRAVITY_MPS2 + out.output) / (2.0 * GRAVITY_MPS2 * tilt_cos)).clamp(0.0, 1.0))
    }

    /// The directive of the attitude stick modes (None outside them).
    pub(super) fn attitude_modes_directive(&self) -> Option<Directive<'static>> {
        self.attitude_modes.directive
    }
}
