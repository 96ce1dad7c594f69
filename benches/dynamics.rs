//! Benchmarks: model + controllers steps per second on one core, and smoothing a 20 km plan.
//!
//! Run: `cargo bench --bench dynamics` (results recorded in docs/benchmarks.md).

use criterion::{BatchSize, Criterion, Throughput, criterion_group, criterion_main};
use hexpilot::control::{CascadeController, Gains, Setpoint};
use hexpilot::dynamics::{Airframe, HeliModel, PhysicsConfig, RigidBodyState};
use hexpilot::guidance::{Directive, ProfileSpec, RefPath, trapezoid_path};
use hexpilot::smoothing::smooth;
use hexpilot::time::SimTime;
use hexpilot::vehicle::helicopter::Helicopter;
use nalgebra::{Vector2, Vector3};
use std::hint::black_box;

const STEPS: u64 = 100_000;
const DT_S: f64 = 1.0 / 400.0;

/// Model + six PIDs + mixer, no guidance or disturbances: a velocity/yaw manoeuvre at 400 Hz.
fn model_and_controllers(c: &mut Criterion) {
    let af = Airframe::default();
    let mut g = c.benchmark_group("model_plus_controllers");
    g.throughput(Throughput::Elements(STEPS));
    g.bench_function("400Hz_steps", |b| {
        b.iter_batched(
            || {
                let s = RigidBodyState::at_rest(Vector3::new(0.0, 0.0, -50.0), 0.0);
                let mut m = HeliModel::new(af, s, 0.0);
                m.set_rotor_speed(1.0);
                (m, CascadeController::new(af, Gains::default()))
            },
            |(mut m, mut ctl)| {
                let sp = Setpoint {
                    alt_ref_m: 60.0,
                    climb_ref_mps: 0.0,
                    vel_ref_ne_mps: Vector2::new(8.0, 3.0),
                    yaw_ref_rad: 1.0,
                };
                let wind = Vector3::zeros();
                for _ in 0..STEPS {
                    let st = *m.state();
                    let act = ctl.update(&sp, &st, m.rotor_speed_frac(), m.on_ground(), DT_S);
                    m.step(&act.unwrap_or_default(), &wind, DT_S);
                }
                black_box(m.state().pos_ned_m)
            },
            BatchSize::LargeInput,
        )
    });
    g.finish();
}

/// The full closed loop the runtime uses: Helicopter with guidance and every disturbance on.
fn heli_sim_with_disturbances(c: &mut Criterion) {
    let mut g = c.benchmark_group("heli_sim_disturbed");
    g.throughput(Throughput::Elements(STEPS));
    let target = Vector3::new(100.0, 50.0, -40.0);
    g.bench_function("400Hz_steps", |b| {
        b.iter_batched(
            || {
                let start = Vector3::new(0.0, 0.0, -30.0);
                Helicopter::new(
                    Airframe::default(),
                    Gains::default(),
                    PhysicsConfig::default(),
                    1,
                    start,
                )
            },
            |mut sim| {
                let cmd = Directive::HoldPosition { pos_ned_m: target, yaw_rad: 0.5 };
                let _ = sim.step_n(&cmd, SimTime::ZERO, STEPS);
                black_box(sim.true_state().pos_ned_m)
            },
            BatchSize::LargeInput,
        )
    });
    g.finish();
}

/// A 20 km, 10-waypoint plan with a point every 20 m (as the planner makes them), 15 m/s.
pub fn plan_20km() -> RefPath {
    let mut corners = vec![Vector3::zeros(), Vector3::new(0.0, 0.0, -60.0)];
    let legs = [(0.0, 2500.0), (60.0, 2000.0), (150.0, 2000.0), (90.0, 2000.0), (0.0, 1500.0)];
    let mut p = Vector3::new(0.0, 0.0, -60.0);
    for k in 0..2 {
        for &(heading_deg, len) in &legs {
            let h: f64 = f64::to_radians(heading_deg + 180.0 * k as f64);
            p += Vector3::new(h.cos(), h.sin(), 0.0) * len;
            corners.push(p);
        }
    }
    let speeds: Vec<f64> = (0..corners.len())
        .map(|i| if i < 2 || i + 1 == corners.len() { 0.0 } else { 3.0 })
        .collect();
    let spec = ProfileSpec {
        cruise_mps: 15.0,
        vertical_mps: 3.0,
        accel_mps2: 1.0,
        spacing_m: 20.0,
        acceptance_m: 5.0,
    };
    trapezoid_path(&corners, &speeds, &spec).expect("valid plan")
}

fn smoothing_20km(c: &mut Criterion) {
    let path = plan_20km();
    let mut g = c.benchmark_group("smoothing");
    g.sample_size(20);
    let step_s = PhysicsConfig::default().smoothing_step_s;
    let name = format!("plan_{:.0}m_{}pts_dt{:.0}ms", path.length_m(), path.len(), step_s * 1e3);
    g.bench_function(name, |b| {
        b.iter(|| {
            black_box(
                smooth(&path, &Airframe::default(), &Gains::default(), step_s)
                    .map(|r| r.duration_s),
            )
        })
    });
    g.finish();
}

criterion_group!(benches, model_and_controllers, heli_sim_with_disturbances, smoothing_20km);
criterion_main!(benches);
