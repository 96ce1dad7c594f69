//! Injected failures (MAV_CMD_INJECT_FAILURE): which are active and what each does.
//!
//! The effects go where the real fault would act, so telemetry and reactions follow from the
//! vehicle's own state:
//! * GPS off / stuck / wrong: the receiver (GPS_RAW_INT) loses its fix, freezes, or jumps
//!   [`GPS_WRONG_OFFSET_NED_M`]; the position estimate is lost (the sensing step in
//!   `dynamics/disturbance.rs` holds the last position); the SYS_STATUS GPS bit goes
//!   unhealthy, and in the air the PositionLost failsafe lands without position control.
//! * barometer off / stuck / wrong: the SYS_STATUS barometer bit goes unhealthy; the height
//!   comes from GPS (as PX4's EKF2 falls back), the flight goes on.
//! * battery off: the monitor reads nothing (voltage and remaining unknown, bit unhealthy);
//!   wrong: it reads [`BATTERY_WRONG_VOLTAGE_FACTOR`] of the voltage and
//!   [`BATTERY_WRONG_REMAINING_FACTOR`] of the charge, undetected (the bit stays healthy).
//! * motor off: instance 1 the main rotor (it spools down: no autorotation is modelled, the
//!   vehicle falls), 2 the tail rotor (the main rotor's torque spins the airframe), 0 both.
//! * MAVLink signal off: the vehicle stops sending on a link (instance n: link n−1, 0: every
//!   link) and keeps receiving, so FAILURE_TYPE_OK restores it.
//!
//! FAILURE_TYPE_OK restores a unit (for motors and links: the instance, 0 all of them).

use super::failsafe::{FailsafeAction, FailsafeCause};
use super::helicopter::RotorFaults;
use super::{Severity, Vehicle, VehicleEvent};
use crate::dynamics::GpsFault;
use crate::mission::store::MissionStore;
use crate::time::SimTime;

pub use crate::dynamics::disturbance::GPS_WRONG_OFFSET_NED_M;

/// A wrong battery monitor reads this fraction of the true voltage.
pub const BATTERY_WRONG_VOLTAGE_FACTOR: f64 = 0.8;
/// A wrong battery monitor reads this fraction of the true remaining charge.
pub const BATTERY_WRONG_REMAINING_FACTOR: f64 = 0.5;

/// MAVLink FAILURE_UNIT numbers simulated here.
mod unit {
    pub const BARO: u32 = 3;
    pub const GPS: u32 = 4;
    pub const BATTERY: u32 = 100;
    pub const MOTOR: u32 = 101;
    pub const MAVLINK_SIGNAL: u32 = 105;
}

/// MAVLink FAILURE_TYPE: what went wrong.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FailureType {
    /// FAILURE_TYPE_OK (0): restore.
    Ok,
    /// FAILURE_TYPE_OFF (1).
    Off,
    /// FAILURE_TYPE_STUCK (2).
    Stuck,
    /// FAILURE_TYPE_WRONG (4).
    Wrong,
}

impl FailureType {
    fn from_mav(n: u32) -> Option<Self> {
        match n {
            0 => Some(Self::Ok),
            1 => Some(Self::Off),
            2 => Some(Self::Stuck),
            4 => Some(Self::Wrong),
            _ => None,
        }
    }

    fn word(self) -> &'static str {
        match self {
            Self::Ok => "ok",
            Self::Off => "off",
            Self::Stuck => "stuck",
            Self::Wrong => "wrong",
        }
    }
}

/// A sensor that can be off, stuck or wrong.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SensorFault {
    /// No readings.
    Off,
    /// The last reading repeated.
    Stuck,
    /// Readings that are wrong.
    Wrong,
}

/// What the battery monitor does wrong.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum BatteryFault {
    /// Reads nothing.
    Off,
    /// Reads low values.
    Wrong,
}

/// The failures injected now.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Failures {
    /// The GPS receiver's fault.
    pub gps: Option<GpsFault>,
    /// The barometer's fault.
    pub baro: Option<SensorFault>,
    /// The battery monitor's fault.
    pub battery: Option<BatteryFault>,
    /// Main and tail rotor.
    pub rotors: RotorFaults,
    /// Links that do not send, bit n = link n.
    pub links_off: u32,
}

impl Failures {
    /// Whether the vehicle sends on link `index`.
    pub fn sends_on(&self, index: u8) -> bool {
        index >= 32 || self.links_off & (1 << index) == 0
    }

    /// Whether any failure is injected.
    pub fn any(&self) -> bool {
        *self != Self::default()
    }
}

/// Why an injection was refused: one line naming the unit and the type.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{0}")]
pub struct Unsupported(pub String);

fn unit_name(unit: u32) -> String {
    match unit {
        0 => "gyro".into(),
        1 => "accel".into(),
        2 => "mag".into(),
        unit::BARO => "baro".into(),
        unit::GPS => "GPS".into(),
        5 => "optical flow".into(),
        6 => "vio".into(),
        7 => "distance sensor".into(),
        8 => "airspeed".into(),
        unit::BATTERY => "battery".into(),
        unit::MOTOR => "motor".into(),
        102 => "servo".into(),
        103 => "avoidance".into(),
        104 => "RC signal".into(),
        unit::MAVLINK_SIGNAL => "MAVLink signal".into(),
        106 => "ESC".into(),
        107 => "traffic avoidance".into(),
        n => format!("unit {n}"),
    }
}

fn type_name(kind: u32) -> String {
    match kind {
        3 => "garbage".into(),
        5 => "slow".into(),
        6 => "delayed".into(),
        7 => "intermittent".into(),
        8 => "drift".into(),
        n => FailureType::from_mav(n).map_or_else(|| format!("type {n}"), |t| t.word().into()),
    }
}

fn unsupported(unit: u32, kind: u32) -> Unsupported {
    Unsupported(format!(
        "Failure injection: {} {} is not simulated; see docs/protocol.md for what is",
        unit_name(unit),
        type_name(kind)
    ))
}

impl Vehicle {
    /// The failures injected now.
    pub fn failures(&self) -> &Failures {
        &self.failures
    }

    /// The battery's remaining charge as its monitor reads it (0..1; None while the monitor
    /// is off): what the battery failsafe, the pre-arm check and telemetry act on, as on a
    /// real vehicle, so a wrong reading fools them as a real one would.
    pub fn monitored_remaining_frac(&self) -> Option<f64> {
        let r = self.battery.remaining_frac(&self.cfg.battery);
        match self.failures.battery {
            None => Some(r),
            Some(BatteryFault::Off) => None,
            Some(BatteryFault::Wrong) => Some(r * BATTERY_WRONG_REMAINING_FACTOR),
        }
    }

    /// The battery warning level the monitor's reading gives (Ok while the monitor is off).
    pub fn monitored_battery_level(&self) -> super::battery::BatteryLevel {
        self.monitored_remaining_frac().map_or(super::battery::BatteryLevel::Ok, |r| {
            super::battery::level_of(r, &self.cfg.battery)
        })
    }

    /// Injects (or with FAILURE_TYPE_OK restores) `kind` on `unit`, `instance` (MAVLink numbers,
    /// as MAV_CMD_INJECT_FAILURE params 1–3) at `now`: says it as PX4 logs it and logs the
    /// incident. Reactions follow in the next ticks (position lost: the PositionLost failsafe).
    ///
    /// # Errors
    /// [`Unsupported`] for a unit, type or instance that is not simulated (nothing changes).
    pub fn inject_failure(
        &mut self,
        unit: u32,
        kind: u32,
        instance: u32,
        now: SimTime,
    ) -> Result<Vec<VehicleEvent>, Unsupported> {
        let t = FailureType::from_mav(kind).ok_or_else(|| unsupported(unit, kind))?;
        let mut f = self.failures;
        let what = match (unit, t) {
            (unit::GPS, _) => {
                f.gps = match t {
                    FailureType::Ok => None,
                    FailureType::Off => Some(GpsFault::Off),
                    FailureType::Stuck => Some(GpsFault::Stuck),
                    FailureType::Wrong => Some(GpsFault::Wrong),
                };
                format!("GPS {}", t.word())
            }
            (unit::BARO, _) => {
                f.baro = match t {
                    FailureType::Ok => None,
                    FailureType::Off => Some(SensorFault::Off),
                    FailureType::Stuck => Some(SensorFault::Stuck),
                    FailureType::Wrong => Some(SensorFault::Wrong),
                };
                format!("baro {}", t.word())
            }
            (unit::BATTERY, FailureType::Ok | FailureType::Off | FailureType::Wrong) => {
                f.battery = match t {
                    FailureType::Off => Some(BatteryFault::Off),
                    FailureType::Wrong => Some(BatteryFault::Wrong),
                    _ => None,
                };
                format!("battery {}", t.word())
            }
            (unit::MOTOR, FailureType::Ok | FailureType::Off) if instance <= 2 => {
                let off = t == FailureType::Off;
                if instance != 2 {
                    f.rotors.main_off = off;
                }
                if instance != 1 {
                    f.rotors.tail_off = off;
                }
                let which = [
                    "motors (main and tail rotor)",
                    "motor 1 (main rotor)",
                    "motor 2 (tail rotor)",
                ];
                format!("{} {}", which[instance as usize], t.word())
            }
            (unit::MAVLINK_SIGNAL, FailureType::Ok | FailureType::Off) if instance <= 32 => {
                let bits = if instance == 0 { u32::MAX } else { 1 << (instance - 1) };
                if t == FailureType::Off {
                    f.links_off |= bits;
                } else {
                    f.links_off &= !bits;
                }
                let which =
                    if instance == 0 { "every link".into() } else { format!("link {instance}") };
                format!("MAVLink signal {} ({which})", t.word())
            }
            _ => return Err(unsupported(unit, kind)),
        };
        self.set_failures(f);
        let text = format!("CMD_INJECT_FAILURE, {what}");
        self.log_incident(&text, now);
        let severity = if t == FailureType::Ok { Severity::Info } else { Severity::Warning };
        Ok(vec![VehicleEvent::Said(severity, text)])
    }

    /// Applies `f` to the helicopter (sensing step, actuators) and keeps it.
    fn set_failures(&mut self, f: Failures) {
        self.heli.set_gps_fault(f.gps);
        self.heli.set_rotor_faults(f.rotors);
        self.failures = f;
    }

    /// Re-applies the injected failures to a rebuilt helicopter.
    pub(super) fn reapply_failures(&mut self) {
        self.set_failures(self.failures);
    }

    /// Why an injected failure forbids arming (PX4's pre-arm check needs a position
    /// estimate), if it does.
    pub(super) fn failure_prearm(&self) -> Option<String> {
        self.failures.gps.map(|_| {
            "no valid position estimate (GPS failure injected; FAILURE_TYPE_OK restores it)".into()
        })
    }

    /// The reactions to injected failures, each tick: without a position estimate in the air
    /// the PositionLost failsafe lands (PX4: Land, descending without position control);
    /// it clears once the GPS is restored (the mode it chose stays).
    pub(super) fn failure_reactions(
        &mut self,
        missions: &MissionStore,
        now: SimTime,
        events: &mut Vec<VehicleEvent>,
    ) {
        let cause = FailsafeCause::PositionLost;
        if self.failures.gps.is_none() {
            self.clear_failsafe(cause);
            return;
        }
        if self.armed && !self.heli.on_ground() {
            let text = "Failsafe: no valid position estimate; landing without position control";
            self.raise_failsafe(cause, FailsafeAction::Land, text, missions, now, events);
        }
    }
}
