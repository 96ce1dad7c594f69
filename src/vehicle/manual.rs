//! Manual flight: the stick input (MANUAL_CONTROL), its scaling, the manual-control-loss
//! detector and the target Position mode flies (PX4's POSCTL).
//!
//! Sticks: `x` forward, `y` right, `r` yaw right (−1..1), `z` throttle 0..1 with 0.5 centred.
//! In Position mode the horizontal sticks command a velocity in the heading frame up to
//! MPC_VEL_MANUAL, the throttle a climb rate up to MPC_Z_VEL_MAX_UP / MPC_Z_VEL_MAX_DN, the yaw
//! stick a heading rate up to MPC_MAN_Y_MAX, each after the MPC_HOLD_DZ deadzone and its expo.
//! An axis let go brakes and then holds where the vehicle stopped. The target is a position
//! that moves at the commanded velocity (kept within a leash of the vehicle) with that velocity
//! as feed-forward, flown as [`Directive::Track`]: holding against wind is the controllers'
//! work. On the ground the vehicle idles until the throttle asks to climb.

use super::failsafe::{FailsafeAction, FailsafeCause};
use super::{FlightMode, Severity, Vehicle, VehicleEvent};
use crate::control::cascade::wrap_angle_rad;
use crate::guidance::{Directive, TrackTarget};
use crate::mission::store::MissionStore;
use crate::time::SimTime;
use nalgebra::{Vector2, Vector3};

/// How far the moving target may run ahead of the vehicle horizontally, m.
const LEASH_XY_M: f64 = 3.0;
/// How far the moving target may run ahead of the vehicle vertically, m.
const LEASH_Z_M: f64 = 2.0;
/// How far below the ground (NED down 0) a descent target may go: a descent presses the
/// vehicle onto the ground so that it touches down, m.
const GROUND_PRESS_M: f64 = 1.0;
/// Horizontal speed under which braking ends and the position is held, m/s.
const BRAKED_XY_MPS: f64 = 0.3;
/// Vertical speed under which braking ends and the altitude is held, m/s.
const BRAKED_Z_MPS: f64 = 0.2;

/// Stick positions (PX4's manual_control_setpoint from MANUAL_CONTROL).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sticks {
    /// Pitch stick: forward positive, −1..1.
    pub x: f64,
    /// Roll stick: right positive, −1..1.
    pub y: f64,
    /// Throttle: 0..1, 0.5 centred (hold altitude).
    pub z: f64,
    /// Yaw stick: clockwise positive, −1..1.
    pub r: f64,
}

impl Sticks {
    /// Every stick centred.
    pub const CENTRED: Sticks = Sticks { x: 0.0, y: 0.0, z: 0.5, r: 0.0 };

    /// Sticks clamped to their ranges; a non-finite axis counts as centred.
    pub fn new(x: f64, y: f64, z: f64, r: f64) -> Self {
        let axis =
            |v: f64, lo: f64, centre: f64| if v.is_finite() { v.clamp(lo, 1.0) } else { centre };
        Self {
            x: axis(x, -1.0, 0.0),
            y: axis(y, -1.0, 0.0),
            z: axis(z, 0.0, 0.5),
            r: axis(r, -1.0, 0.0),
        }
    }
}

/// The manual flight parameters (params/manual.toml), SI units.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ManualConfig {
    /// COM_RC_IN_MODE.
    pub input_mode: i32,
    /// MPC_VEL_MANUAL, m/s.
    pub vel_xy_mps: f64,
    /// MPC_Z_VEL_MAX_UP, m/s.
    pub vel_up_mps: f64,
    /// MPC_Z_VEL_MAX_DN, m/s.
    pub vel_down_mps: f64,
    /// MPC_MAN_Y_MAX, rad/s.
    pub yaw_rate_radps: f64,
    /// MPC_HOLD_DZ, fraction.
    pub deadzone: f64,
    /// MPC_XY_MAN_EXPO.
    pub expo_xy: f64,
    /// MPC_Z_MAN_EXPO.
    pub expo_z: f64,
    /// MPC_YAW_EXPO.
    pub expo_yaw: f64,
    /// MC_ORBIT_RAD_MAX, m.
    pub orbit_radius_max_m: f64,
    /// MC_ORBIT_YAW_MOD.
    pub orbit_yaw_mode: i32,
}

impl ManualConfig {
    /// Reads the parameters through `get` (PX4's defaults where a name is missing).
    pub fn from_lookup(get: &dyn Fn(&str) -> Option<f64>) -> Self {
        let or = |n: &str, d: f64| get(n).filter(|v| v.is_finite()).unwrap_or(d);
        Self {
            input_mode: or("COM_RC_IN_MODE", 3.0) as i32,
            vel_xy_mps: or("MPC_VEL_MANUAL", 10.0),
            vel_up_mps: or("MPC_Z_VEL_MAX_UP", 3.0),
            vel_down_mps: or("MPC_Z_VEL_MAX_DN", 1.5),
            yaw_rate_radps: or("MPC_MAN_Y_MAX", 150.0).to_radians(),
            deadzone: or("MPC_HOLD_DZ", 0.1).clamp(0.0, 0.99),
            expo_xy: or("MPC_XY_MAN_EXPO", 0.6),
            expo_z: or("MPC_Z_MAN_EXPO", 0.6),
            expo_yaw: or("MPC_YAW_EXPO", 0.6),
            orbit_radius_max_m: or("MC_ORBIT_RAD_MAX", 1000.0),
            orbit_yaw_mode: or("MC_ORBIT_YAW_MOD", 0.0) as i32,
        }
    }

    /// Whether MANUAL_CONTROL is a stick input (COM_RC_IN_MODE 1, 2 or 3: hexpilot has no RC).
    pub fn takes_mavlink(&self) -> bool {
        matches!(self.input_mode, 1..=3)
    }

    /// The velocity the sticks command: (forward, right, up) m/s, and the heading rate, rad/s.
    pub fn stick_command(&self, s: &Sticks) -> (Vector3<f64>, f64) {
        let dz = self.deadzone;
        let fwd = expo_deadzone(s.x, self.expo_xy, dz) * self.vel_xy_mps;
        let right = expo_deadzone(s.y, self.expo_xy, dz) * self.vel_xy_mps;
        let throttle = expo_deadzone(2.0 * s.z - 1.0, self.expo_z, dz);
        let up = throttle * if throttle > 0.0 { self.vel_up_mps } else { self.vel_down_mps };
        let rate = expo_deadzone(s.r, self.expo_yaw, dz) * self.yaw_rate_radps;
        (Vector3::new(fwd, right, up), rate)
    }
}

/// PX4's `expo_deadzone`: zero inside ±`dz`, rescaled to ±1 outside it, then
/// `(1 − e)·v + e·v³`.
pub fn expo_deadzone(v: f64, expo: f64, dz: f64) -> f64 {
    let v = v.clamp(-1.0, 1.0);
    let e = expo.clamp(0.0, 1.0);
    let d = if v.abs() <= dz { 0.0 } else { (v - dz * v.signum()) / (1.0 - dz) };
    (1.0 - e) * d + e * d * d * d
}

/// Whether `mode` is flown with sticks (it needs manual control input).
pub fn needs_sticks(mode: FlightMode) -> bool {
    matches!(
        mode,
        FlightMode::Position | FlightMode::Altitude | FlightMode::Stabilized | FlightMode::Manual
    )
}

/// What one axis of the Position target does.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Axis {
    /// The stick is out: the target moves.
    Moving,
    /// The stick was let go: the vehicle brakes (the target follows it) until it is slow.
    Braking,
    /// Held where the vehicle stopped.
    Held,
}

/// The Position mode target between ticks.
#[derive(Debug, Clone, Copy, PartialEq)]
struct PositionTarget {
    pos_ned_m: Vector3<f64>,
    yaw_rad: f64,
    xy: Axis,
    z: Axis,
}

/// What the stick modes remember: the last sticks and when they came, and the target.
#[derive(Debug, Clone, Default)]
pub struct ManualState {
    last: Option<(Sticks, SimTime)>,
    target: Option<PositionTarget>,
    directive: Option<Directive<'static>>,
}

impl Vehicle {
    /// MANUAL_CONTROL arrived at `now` with `sticks` (ignored unless COM_RC_IN_MODE takes it).
    /// Sticks back after a loss clear the failsafe; the mode it chose stays.
    pub fn manual_input(&mut self, sticks: Sticks, now: SimTime) -> Vec<VehicleEvent> {
        let mut events = Vec::new();
        if !self.cfg.manual.takes_mavlink() {
            return events;
        }
        self.manual.last = Some((sticks, now));
        if self.failsafe_active(FailsafeCause::ManualControlLost) {
            self.clear_failsafe(FailsafeCause::ManualControlLost);
            events.push(VehicleEvent::Said(Severity::Info, "Manual control regained".into()));
        }
        events
    }

    /// Whether stick input is present at `now` (a MANUAL_CONTROL within COM_RC_LOSS_T).
    pub fn manual_input_present(&self, now: SimTime) -> bool {
        let limit_s = self.cfg.failsafe.rc_loss_s;
        self.cfg.manual.takes_mavlink()
            && self
                .manual
                .last
                .is_some_and(|(_, t)| now.saturating_since(t).as_secs_f64() <= limit_s)
    }

    /// The sticks in force at `now`: the last ones while present, else centred.
    pub fn sticks(&self, now: SimTime) -> Sticks {
        match self.manual.last {
            Some((s, _)) if self.manual_input_present(now) => s,
            _ => Sticks::CENTRED,
        }
    }

    /// Why `mode` cannot be entered or armed in without stick input, if so.
    pub(super) fn sticks_missing(&self, mode: FlightMode, now: SimTime) -> Option<String> {
        if !needs_sticks(mode) || self.manual_input_present(now) {
            return None;
        }
        let m = self.cfg.manual.input_mode;
        Some(if self.cfg.manual.takes_mavlink() {
            format!(
                "no manual control input; send MANUAL_CONTROL before using {} mode",
                mode.name()
            )
        } else {
            format!("manual control disabled (COM_RC_IN_MODE {m}); set it to 1, 2 or 3")
        })
    }

    /// Whether the sticks ask to climb in a stick mode (a takeoff from the ground).
    pub(super) fn sticks_climbing(&self, now: SimTime) -> bool {
        needs_sticks(self.mode) && self.cfg.manual.stick_command(&self.sticks(now)).0.z > 0.0
    }

    /// The manual control loss detector: armed in a stick mode without input for
    /// COM_RC_LOSS_T, NAV_RCL_ACT is taken once (disabled: a warning; the sticks count as
    /// centred).
    pub(super) fn watch_manual_input(
        &mut self,
        now: SimTime,
        missions: &MissionStore,
        events: &mut Vec<VehicleEvent>,
    ) {
        if !self.armed || !needs_sticks(self.mode) || self.manual_input_present(now) {
            return;
        }
        let action = self.cfg.failsafe.manual_control_action();
        let text = match action {
            Some(a) => format!("Manual control lost; failsafe: {}", a.name()),
            None => "Manual control lost (NAV_RCL_ACT disabled: sticks centred)".to_string(),
        };
        let action = action.unwrap_or(FailsafeAction::Warn);
        self.raise_failsafe(FailsafeCause::ManualControlLost, action, &text, missions, now, events);
    }

    /// Updates the Position mode target for the tick ending at `now` (`dt_s` long).
    pub(super) fn position_step(&mut self, now: SimTime, dt_s: f64) {
        if self.mode != FlightMode::Position || !self.armed {
            self.manual.target = None;
            self.manual.directive = None;
            return;
        }
        let (cmd, rate) = self.cfg.manual.stick_command(&self.sticks(now));
        let s = *self.heli.sensed_state();
        if self.heli.on_ground() && cmd.z <= 0.0 {
            self.manual.target = None;
            self.manual.directive = Some(Directive::Idle);
            return;
        }
        let yaw_now = s.yaw_rad();
        let t = self.manual.target.get_or_insert(PositionTarget {
            pos_ned_m: s.pos_ned_m,
            yaw_rad: yaw_now,
            xy: Axis::Held,
            z: Axis::Held,
        });
        let (c, sn) = (yaw_now.cos(), yaw_now.sin());
        let vel_ne = Vector2::new(c * cmd.x - sn * cmd.y, sn * cmd.x + c * cmd.y);
        let vel_down = -cmd.z;
        step_xy(t, &s.pos_ned_m, &s.vel_ned_mps, vel_ne, dt_s);
        step_z(t, &s.pos_ned_m, &s.vel_ned_mps, vel_down, dt_s);
        if rate != 0.0 {
            let ahead = wrap_angle_rad(t.yaw_rad + rate * dt_s - yaw_now).clamp(-0.5, 0.5);
            t.yaw_rad = wrap_angle_rad(yaw_now + ahead);
        }
        let ff_xy = if t.xy == Axis::Moving { vel_ne } else { Vector2::zeros() };
        let ff_z = if t.z == Axis::Moving { vel_down } else { 0.0 };
        self.manual.directive = Some(Directive::Track(TrackTarget {
            pos_ned_m: Some(t.pos_ned_m),
            vel_ned_mps: Some(Vector3::new(ff_xy.x, ff_xy.y, ff_z)),
            acc_ned_mps2: None,
            yaw_rad: Some(t.yaw_rad),
            yaw_rate_radps: Some(rate),
        }));
    }

    /// The directive of Position mode (None outside it).
    pub(super) fn position_directive(&self) -> Option<Directive<'static>> {
        self.manual.directive
    }
}

/// Moves the horizontal part of the target: along the stick velocity, braking, or held.
fn step_xy(
    t: &mut PositionTarget,
    pos: &Vector3<f64>,
    vel: &Vector3<f64>,
    vel_ne: Vector2<f64>,
    dt_s: f64,
) {
    if vel_ne.norm() > 0.0 {
        t.xy = Axis::Moving;
        let ahead = t.pos_ned_m.xy() + vel_ne * dt_s - pos.xy();
        let ahead =
            if ahead.norm() > LEASH_XY_M { ahead * (LEASH_XY_M / ahead.norm()) } else { ahead };
        t.pos_ned_m.x = pos.x + ahead.x;
        t.pos_ned_m.y = pos.y + ahead.y;
        return;
    }
    if t.xy == Axis::Moving {
        t.xy = Axis::Braking;
    }
    if t.xy == Axis::Braking {
        t.pos_ned_m.x = pos.x;
        t.pos_ned_m.y = pos.y;
        if vel.xy().norm() < BRAKED_XY_MPS {
            t.xy = Axis::Held;
        }
    }
}

/// Moves the vertical part of the target: at the stick climb rate, braking, or held.
fn step_z(
    t: &mut PositionTarget,
    pos: &Vector3<f64>,
    vel: &Vector3<f64>,
    vel_down: f64,
    dt_s: f64,
) {
    if vel_down != 0.0 {
        t.z = Axis::Moving;
        let ahead = (t.pos_ned_m.z + vel_down * dt_s - pos.z).clamp(-LEASH_Z_M, LEASH_Z_M);
        t.pos_ned_m.z = (pos.z + ahead).min(GROUND_PRESS_M);
        return;
    }
    if t.z == Axis::Moving {
        t.z = Axis::Braking;
    }
    if t.z == Axis::Braking {
        t.pos_ned_m.z = pos.z;
        if vel.z.abs() < BRAKED_Z_MPS {
            t.z = Axis::Held;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn expo_deadzone_follows_px4() {
        assert_eq!(expo_deadzone(0.05, 0.6, 0.1), 0.0);
        assert!((expo_deadzone(1.0, 0.6, 0.1) - 1.0).abs() < 1e-12);
        assert!((expo_deadzone(-1.0, 0.0, 0.1) + 1.0).abs() < 1e-12);
        // Linear without expo: half-way between the deadzone and full deflection is 0.5.
        assert!((expo_deadzone(0.55, 0.0, 0.1) - 0.5).abs() < 1e-12);
        assert!((expo_deadzone(0.55, 1.0, 0.1) - 0.125).abs() < 1e-12);
    }

    #[test]
    fn throttle_scales_to_the_climb_limits() {
        let cfg = ManualConfig::from_lookup(&|_| None);
        let up = cfg.stick_command(&Sticks::new(0.0, 0.0, 1.0, 0.0)).0.z;
        let down = cfg.stick_command(&Sticks::new(0.0, 0.0, 0.0, 0.0)).0.z;
        let centred = cfg.stick_command(&Sticks::CENTRED).0.z;
        assert!((up - 3.0).abs() < 1e-9 && (down + 1.5).abs() < 1e-9 && centred == 0.0);
        assert_eq!(
            Sticks::new(f64::NAN, 2.0, -1.0, 0.0),
            Sticks { x: 0.0, y: 1.0, z: 0.0, r: 0.0 }
        );
    }
}
