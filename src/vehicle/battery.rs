//! The simulated battery, drained by the rotor shaft power the dynamics model computes
//! (src/dynamics/power.rs: hover and climb cost more than cruise). Each tick takes the energy
//! the rotor drew, turns it into current at the pack voltage and into charge consumed.
//!
//! The pack has BAT1_N_CELLS cells of BAT1_CAPACITY; its open-circuit voltage runs linearly
//! from BAT1_V_EMPTY (empty) to BAT1_V_CHARGED (full) per cell, as PX4 estimates it. The
//! warning levels (BAT_LOW_THR, BAT_CRIT_THR, BAT_EMERGEN_THR) compare the charge remaining.
//! SIM_BAT_MIN_PCT (PX4's simulated battery) is a floor the pack stops draining at.

/// Battery parameters (params/battery.toml), in SI units.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BatteryConfig {
    /// BAT1_CAPACITY, mAh.
    pub capacity_mah: f64,
    /// BAT1_N_CELLS.
    pub n_cells: f64,
    /// BAT1_V_EMPTY, V per cell.
    pub v_empty: f64,
    /// BAT1_V_CHARGED, V per cell.
    pub v_charged: f64,
    /// BAT_LOW_THR, fraction.
    pub low_frac: f64,
    /// BAT_CRIT_THR, fraction.
    pub critical_frac: f64,
    /// BAT_EMERGEN_THR, fraction.
    pub emergency_frac: f64,
    /// SIM_BAT_MIN_PCT as a fraction: the pack stops draining here.
    pub floor_frac: f64,
}

impl BatteryConfig {
    /// Reads the battery parameters through `get` (defaults where a name is missing).
    pub fn from_lookup(get: &dyn Fn(&str) -> Option<f64>) -> Self {
        let or = |n: &str, d: f64| get(n).unwrap_or(d);
        Self {
            capacity_mah: or("BAT1_CAPACITY", 160_000.0).max(1.0),
            n_cells: or("BAT1_N_CELLS", 14.0).max(1.0),
            v_empty: or("BAT1_V_EMPTY", 3.6),
            v_charged: or("BAT1_V_CHARGED", 4.05),
            low_frac: or("BAT_LOW_THR", 0.15),
            critical_frac: or("BAT_CRIT_THR", 0.07),
            emergency_frac: or("BAT_EMERGEN_THR", 0.05),
            floor_frac: or("SIM_BAT_MIN_PCT", 0.0) / 100.0,
        }
    }
}

/// PX4's battery warning levels, in order of urgency.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Default)]
pub enum BatteryLevel {
    /// Above BAT_LOW_THR.
    #[default]
    Ok,
    /// At or under BAT_LOW_THR.
    Low,
    /// At or under BAT_CRIT_THR.
    Critical,
    /// At or under BAT_EMERGEN_THR.
    Emergency,
}

/// The charge consumed and the current of the last tick; everything else is derived.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Battery {
    consumed_mah: f64,
    current_a: f64,
}

impl Battery {
    /// A full pack.
    pub fn full() -> Self {
        Self::default()
    }

    /// Pays `energy_j` drawn over `dt_s` seconds: the current at the pack voltage, and the
    /// charge (never under the SIM_BAT_MIN_PCT floor).
    pub fn drain(&mut self, energy_j: f64, dt_s: f64, cfg: &BatteryConfig) {
        if dt_s <= 0.0 {
            return;
        }
        let volts = self.voltage_v(cfg).max(0.1);
        self.current_a = (energy_j / dt_s / volts).max(0.0);
        let floor_mah = (1.0 - cfg.floor_frac.clamp(0.0, 1.0)) * cfg.capacity_mah;
        let consumed = self.consumed_mah + self.current_a * dt_s / 3.6;
        self.consumed_mah = consumed.min(floor_mah.max(self.consumed_mah));
    }

    /// Charge remaining, 0..1.
    pub fn remaining_frac(&self, cfg: &BatteryConfig) -> f64 {
        (1.0 - self.consumed_mah / cfg.capacity_mah).clamp(0.0, 1.0)
    }

    /// Pack voltage, V (open circuit, linear in the charge).
    pub fn voltage_v(&self, cfg: &BatteryConfig) -> f64 {
        let cell = cfg.v_empty + (cfg.v_charged - cfg.v_empty) * self.remaining_frac(cfg);
        cfg.n_cells * cell
    }

    /// Current drawn in the last tick, A.
    pub fn current_a(&self) -> f64 {
        self.current_a
    }

    /// Charge consumed, mAh.
    pub fn consumed_mah(&self) -> f64 {
        self.consumed_mah
    }

    /// Time left at the current draw, s (None when nearly nothing is drawn).
    pub fn time_remaining_s(&self, cfg: &BatteryConfig) -> Option<f64> {
        let left_mah = cfg.capacity_mah - self.consumed_mah;
        (self.current_a > 0.1).then(|| left_mah.max(0.0) * 3.6 / self.current_a)
    }

    /// The warning level of the charge remaining.
    pub fn level(&self, cfg: &BatteryConfig) -> BatteryLevel {
        level_of(self.remaining_frac(cfg), cfg)
    }
}

/// The warning level of a remaining charge `r` (0..1) under `cfg`'s thresholds.
pub fn level_of(r: f64, cfg: &BatteryConfig) -> BatteryLevel {
    if r <= cfg.emergency_frac {
        BatteryLevel::Emergency
    } else if r <= cfg.critical_frac {
        BatteryLevel::Critical
    } else if r <= cfg.low_frac {
        BatteryLevel::Low
    } else {
        BatteryLevel::Ok
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cfg() -> BatteryConfig {
        BatteryConfig::from_lookup(&|n| match n {
            "BAT1_CAPACITY" => Some(1000.0),
            "BAT1_N_CELLS" => Some(4.0),
            _ => None,
        })
    }

    #[test]
    fn charge_follows_energy_and_levels_follow_charge() {
        let c = cfg();
        let mut b = Battery::full();
        assert_eq!(b.voltage_v(&c), 4.0 * 4.05);
        // 100 W for 36 s at about 16 V: about 62 mAh.
        for _ in 0..36 {
            b.drain(100.0, 1.0, &c);
        }
        assert!((b.consumed_mah() - 62.4).abs() < 2.0, "{}", b.consumed_mah());
        assert!((b.current_a() - 100.0 / b.voltage_v(&c)).abs() < 0.1);
        assert_eq!(b.level(&c), BatteryLevel::Ok);
        while b.level(&c) == BatteryLevel::Ok {
            b.drain(1000.0, 1.0, &c);
        }
        assert!((b.remaining_frac(&c) - 0.15).abs() < 0.01);
        while b.level(&c) != BatteryLevel::Emergency {
            b.drain(1000.0, 1.0, &c);
        }
        assert!(b.voltage_v(&c) < 4.0 * 3.65);
    }

    #[test]
    fn the_floor_stops_the_drain() {
        let mut c = cfg();
        c.floor_frac = 0.5;
        let mut b = Battery::full();
        for _ in 0..1000 {
            b.drain(1000.0, 1.0, &c);
        }
        assert!((b.remaining_frac(&c) - 0.5).abs() < 1e-9);
    }
}
