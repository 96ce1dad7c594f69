//! Airframe parameters (mass, inertia, rotors, drag) and the quantities derived from them.
//!
//! Defaults are a Skeldar 200-class single-rotor helicopter of about 200 kg, as in the paper;
//! [`Airframe::small_5kg`] is a ~5 kg (T-Rex 700 class) model helicopter. Each value's source or
//! assumption is in `params/airframe.toml` and docs/dynamics.md. Angles are stored in radians
//! here and in degrees in the parameter files.

use super::aero::{LiftCurve, dynamic_force_n};
use super::param_lookup::{deg_or, value_or};

/// Mean-square blade-section speed factor: ∫₀ᴿ(Ωr)²dr / R = (ΩR)²/3, so v_eff = ΩR/√3.
const MEAN_SPEED_FROM_TIP: f64 = 0.577_350_269_189_625_8;

/// Per-airframe constants of the hot loop, derived once from an [`Airframe`] (so stepping does
/// no square roots or π products for them). Values equal the `Airframe` methods of the same
/// name.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RotorCoefficients {
    /// ½ρv²S of the main rotor at nominal rpm, N per unit C_L.
    pub main_lift_per_cl_n: f64,
    /// r.m.s. blade speed at nominal rpm, m/s.
    pub main_blade_speed_mps: f64,
    /// Cyclic moment per unit C_L at nominal rpm, N·m.
    pub cyclic_moment_per_cl_nm: f64,
    /// Tail moment per unit C_L at nominal rpm, N·m.
    pub tail_moment_per_cl_nm: f64,
    /// 1/√(2ρA): induced velocity per √N of thrust, m/s/√N.
    pub induced_per_root_n: f64,
    /// κ·(1/√(2ρA))/Ω: induced torque per N^1.5 at nominal rpm.
    pub induced_torque_k: f64,
    /// Profile torque at nominal rpm, N·m (scales with the speed fraction squared).
    pub profile_torque_nm: f64,
    /// 1/τ_d of the rotor rate damping, 1/s.
    pub rate_damping_per_s: f64,
    /// 1/I per body axis, 1/(kg·m²).
    pub inv_inertia: [f64; 3],
    /// 1/m, 1/kg.
    pub inv_mass_per_kg: f64,
}

impl RotorCoefficients {
    /// Main-rotor torque (see [`Airframe::main_torque_nm`]), N·m.
    #[inline]
    pub fn main_torque_nm(&self, thrust_n: f64, speed_frac: f64) -> f64 {
        if speed_frac <= 1e-3 {
            return 0.0;
        }
        let t = thrust_n.max(0.0);
        self.induced_torque_k * t * t.sqrt() / speed_frac
            + self.profile_torque_nm * speed_frac * speed_frac
    }
}

/// Physical description of one helicopter.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Airframe {
    /// Take-off mass, kg.
    pub mass_kg: f64,
    /// Principal moments of inertia about body x, y, z (FRD), kg·m².
    pub inertia_kgm2: [f64; 3],
    /// Main-rotor radius r, m.
    pub main_radius_m: f64,
    /// Main-rotor solidity σ (blade area / disk area).
    pub main_solidity: f64,
    /// Main-rotor tip speed ΩR at nominal rpm, m/s.
    pub main_tip_speed_mps: f64,
    /// Blade lift curve (shared by main and tail rotor blades).
    pub lift_curve: LiftCurve,
    /// Collective blade attack angle at collective 0, rad.
    pub collective_min_rad: f64,
    /// Collective blade attack angle at collective 1, rad.
    pub collective_max_rad: f64,
    /// Maximal cyclic attack-angle change σ, rad.
    pub cyclic_max_rad: f64,
    /// Blade profile drag coefficient C_d0 (main-rotor torque).
    pub profile_drag_cd0: f64,
    /// Induced-power factor κ (≥ 1; 1 is ideal momentum theory).
    pub induced_factor: f64,
    /// Tail-rotor radius, m.
    pub tail_radius_m: f64,
    /// Tail-rotor solidity.
    pub tail_solidity: f64,
    /// Tail-rotor tip speed at nominal rpm, m/s.
    pub tail_tip_speed_mps: f64,
    /// Distance l of the tail rotor from the main-rotor axis, m.
    pub tail_arm_m: f64,
    /// Maximal tail-rotor attack angle τ, rad.
    pub tail_max_rad: f64,
    /// Equivalent flat-plate drag areas along body x, y, z (C_d·A), m².
    pub drag_area_m2: [f64; 3],
    /// Linear (rotor H-force) translational damping, per second (force = −m·k·v_air).
    pub linear_drag_per_s: f64,
    /// Time constant of rotational (rotor) damping, s (moment = −I·ω/τ).
    pub rate_damping_s: f64,
    /// Rotor spool-up/down time constant, s.
    pub spool_s: f64,
    /// Air density ρ, kg/m³.
    pub air_density_kgpm3: f64,
}

impl Default for Airframe {
    fn default() -> Self {
        Self {
            mass_kg: 200.0,
            inertia_kgm2: [25.0, 70.0, 60.0],
            main_radius_m: 2.3,
            main_solidity: 0.05,
            main_tip_speed_mps: 200.0,
            lift_curve: LiftCurve {
                slope_per_rad: 5.7,
                stall_rad: 14f64.to_radians(),
                drop_per_rad: 2.0,
            },
            collective_min_rad: (-3f64).to_radians(),
            collective_max_rad: 12f64.to_radians(),
            cyclic_max_rad: 4f64.to_radians(),
            profile_drag_cd0: 0.01,
            induced_factor: 1.15,
            tail_radius_m: 0.4,
            tail_solidity: 0.12,
            tail_tip_speed_mps: 190.0,
            tail_arm_m: 2.8,
            tail_max_rad: 12f64.to_radians(),
            drag_area_m2: [0.4, 1.5, 2.0],
            linear_drag_per_s: 0.1,
            rate_damping_s: 1.0,
            spool_s: 2.0,
            air_density_kgpm3: 1.225,
        }
    }
}

impl Airframe {
    /// A ~5 kg model helicopter (T-Rex 700 class); equals `params/airframe_small.params`.
    pub fn small_5kg() -> Self {
        Self {
            mass_kg: 5.0,
            inertia_kgm2: [0.15, 0.35, 0.3],
            main_radius_m: 0.78,
            main_tip_speed_mps: 150.0,
            tail_radius_m: 0.13,
            tail_tip_speed_mps: 130.0,
            tail_arm_m: 0.95,
            drag_area_m2: [0.03, 0.08, 0.12],
            spool_s: 1.0,
            ..Self::default()
        }
    }

    /// Reads every `HELI_*` parameter through `get`, falling back to [`Airframe::default`].
    pub fn from_lookup(get: &dyn Fn(&str) -> Option<f64>) -> Self {
        let d = Self::default();
        let v = |n: &str, x: f64| value_or(get, n, x);
        let a = |n: &str, x: f64| deg_or(get, n, x);
        Self {
            mass_kg: v("HELI_MASS", d.mass_kg),
            inertia_kgm2: [
                v("HELI_IXX", d.inertia_kgm2[0]),
                v("HELI_IYY", d.inertia_kgm2[1]),
                v("HELI_IZZ", d.inertia_kgm2[2]),
            ],
            main_radius_m: v("HELI_MR_RADIUS", d.main_radius_m),
            main_solidity: v("HELI_MR_SOLID", d.main_solidity),
            main_tip_speed_mps: v("HELI_MR_TIP_V", d.main_tip_speed_mps),
            lift_curve: LiftCurve {
                slope_per_rad: v("HELI_CL_SLOPE", d.lift_curve.slope_per_rad),
                stall_rad: a("HELI_CL_STALL", d.lift_curve.stall_rad),
                drop_per_rad: v("HELI_CL_DROP", d.lift_curve.drop_per_rad),
            },
            collective_min_rad: a("HELI_COL_MIN", d.collective_min_rad),
            collective_max_rad: a("HELI_COL_MAX", d.collective_max_rad),
            cyclic_max_rad: a("HELI_CYC_MAX", d.cyclic_max_rad),
            profile_drag_cd0: v("HELI_MR_CD0", d.profile_drag_cd0),
            induced_factor: v("HELI_MR_KAPPA", d.induced_factor),
            tail_radius_m: v("HELI_TR_RADIUS", d.tail_radius_m),
            tail_solidity: v("HELI_TR_SOLID", d.tail_solidity),
            tail_tip_speed_mps: v("HELI_TR_TIP_V", d.tail_tip_speed_mps),
            tail_arm_m: v("HELI_TR_ARM", d.tail_arm_m),
            tail_max_rad: a("HELI_TR_MAX", d.tail_max_rad),
            drag_area_m2: [
                v("HELI_DRAG_X", d.drag_area_m2[0]),
                v("HELI_DRAG_Y", d.drag_area_m2[1]),
                v("HELI_DRAG_Z", d.drag_area_m2[2]),
            ],
            linear_drag_per_s: v("HELI_LIN_DRAG", d.linear_drag_per_s),
            rate_damping_s: v("HELI_RATE_DAMP", d.rate_damping_s),
            spool_s: v("HELI_SPOOL_S", d.spool_s),
            air_density_kgpm3: v("HELI_RHO", d.air_density_kgpm3),
        }
    }

    /// The hot-loop constants of this airframe.
    pub fn coefficients(&self) -> RotorCoefficients {
        let area = self.main_disk_area_m2();
        let omega = self.main_omega_radps();
        let c = 1.0 / (2.0 * self.air_density_kgpm3 * area).sqrt();
        let tip = self.main_tip_speed_mps;
        let profile_w = self.air_density_kgpm3
            * area
            * tip
            * tip
            * tip
            * self.main_solidity
            * self.profile_drag_cd0
            / 8.0;
        RotorCoefficients {
            main_lift_per_cl_n: self.main_lift_per_cl_n(),
            main_blade_speed_mps: self.main_blade_speed_mps(),
            cyclic_moment_per_cl_nm: self.cyclic_moment_per_cl_nm(),
            tail_moment_per_cl_nm: self.tail_moment_per_cl_nm(),
            induced_per_root_n: c,
            induced_torque_k: self.induced_factor * c / omega,
            profile_torque_nm: profile_w / omega,
            rate_damping_per_s: 1.0 / self.rate_damping_s.max(1e-3),
            inv_inertia: self.inertia_kgm2.map(|i| 1.0 / i),
            inv_mass_per_kg: 1.0 / self.mass_kg,
        }
    }

    /// Main-rotor disk area πr², m².
    pub fn main_disk_area_m2(&self) -> f64 {
        std::f64::consts::PI * self.main_radius_m * self.main_radius_m
    }

    /// Lifting blade area S = σ·πr² of the main rotor, m².
    pub fn main_blade_area_m2(&self) -> f64 {
        self.main_solidity * self.main_disk_area_m2()
    }

    /// Effective (r.m.s.) blade-section speed v of the main rotor at nominal rpm, m/s.
    pub fn main_blade_speed_mps(&self) -> f64 {
        self.main_tip_speed_mps * MEAN_SPEED_FROM_TIP
    }

    /// Main-rotor lift per unit C_L at nominal rpm, ½ρv²S, N.
    pub fn main_lift_per_cl_n(&self) -> f64 {
        dynamic_force_n(
            self.air_density_kgpm3,
            self.main_blade_speed_mps(),
            self.main_blade_area_m2(),
        )
    }

    /// Cyclic moment per unit C_L at nominal rpm: 2·L_r·(r/2) with L_r on half the blade
    /// area, i.e. ½ρv²S·r/2, N·m.
    pub fn cyclic_moment_per_cl_nm(&self) -> f64 {
        2.0 * (0.5 * self.main_lift_per_cl_n()) * (0.5 * self.main_radius_m)
    }

    /// Tail-rotor yaw moment per unit C_L at nominal rpm, ½ρv_t²S_t·l, N·m.
    pub fn tail_moment_per_cl_nm(&self) -> f64 {
        let area = self.tail_solidity * std::f64::consts::PI * self.tail_radius_m.powi(2);
        let speed = self.tail_tip_speed_mps * MEAN_SPEED_FROM_TIP;
        dynamic_force_n(self.air_density_kgpm3, speed, area) * self.tail_arm_m
    }

    /// Nominal main-rotor angular speed Ω, rad/s.
    pub fn main_omega_radps(&self) -> f64 {
        self.main_tip_speed_mps / self.main_radius_m
    }

    /// Main-rotor shaft torque at thrust `thrust_n` and rotor speed fraction `speed_frac`, N·m:
    /// (κ·T·v_i + P₀)/Ω with v_i = √(T/2ρA) and profile power P₀ = ρA(ΩR)³σC_d0/8.
    pub fn main_torque_nm(&self, thrust_n: f64, speed_frac: f64) -> f64 {
        if speed_frac <= 1e-3 {
            return 0.0;
        }
        let area = self.main_disk_area_m2();
        let rho = self.air_density_kgpm3;
        let t = thrust_n.max(0.0);
        let induced_w = self.induced_factor * t * self.induced_velocity_mps(t);
        let tip = self.main_tip_speed_mps * speed_frac;
        let profile_w =
            rho * area * tip * tip * tip * self.main_solidity * self.profile_drag_cd0 / 8.0;
        (induced_w + profile_w) / (self.main_omega_radps() * speed_frac)
    }

    /// Blade attack angle at collective fraction `c` (0..1), rad.
    pub fn collective_angle_rad(&self, c: f64) -> f64 {
        self.collective_min_rad + c * (self.collective_max_rad - self.collective_min_rad)
    }

    /// Collective fraction giving blade attack angle `eta_rad` (unclamped).
    pub fn collective_for_angle(&self, eta_rad: f64) -> f64 {
        (eta_rad - self.collective_min_rad) / (self.collective_max_rad - self.collective_min_rad)
    }

    /// Momentum-theory induced velocity through the disk at thrust `thrust_n`, √(T/2ρA), m/s.
    pub fn induced_velocity_mps(&self, thrust_n: f64) -> f64 {
        (thrust_n.max(0.0) / (2.0 * self.air_density_kgpm3 * self.main_disk_area_m2())).sqrt()
    }

    /// Weight m·g, N.
    pub fn weight_n(&self) -> f64 {
        self.mass_kg * super::GRAVITY_MPS2
    }
}
