//! The simulated battery: it drains linearly while armed (SIM_BAT_DRAIN seconds from full to
//! empty); voltage, current and charge consumed are computed from the charge left.

use super::config::VehicleConfig;
use crate::time::SimDuration;

/// Voltage of an empty pack, V.
const EMPTY_V: f64 = 21.0;
/// Voltage gained from empty to full, V.
const SPAN_V: f64 = 4.2;

/// Charge left; everything else is derived.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Battery {
    remaining_frac: f64,
}

impl Battery {
    /// A full pack.
    pub fn full() -> Self {
        Self { remaining_frac: 1.0 }
    }

    /// Drains for `dt` if `armed`.
    pub fn drain(&mut self, dt: SimDuration, armed: bool, cfg: &VehicleConfig) {
        if armed {
            let drain = dt.as_secs_f64() / cfg.battery_drain_s.max(1.0);
            self.remaining_frac = (self.remaining_frac - drain).max(0.0);
        }
    }

    /// Charge remaining, 0..1.
    pub fn remaining_frac(&self) -> f64 {
        self.remaining_frac
    }

    /// Pack voltage, V.
    pub fn voltage_v(&self) -> f64 {
        EMPTY_V + SPAN_V * self.remaining_frac
    }

    /// Current drawn, A (constant while armed, 0 disarmed).
    pub fn current_a(&self, armed: bool, cfg: &VehicleConfig) -> f64 {
        if armed { cfg.battery_capacity_mah * 3.6 / cfg.battery_drain_s.max(1.0) } else { 0.0 }
    }

    /// Charge consumed, mAh.
    pub fn consumed_mah(&self, cfg: &VehicleConfig) -> f64 {
        (1.0 - self.remaining_frac) * cfg.battery_capacity_mah
    }
}
