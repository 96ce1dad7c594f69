//! Shared fixtures of the CLI's unit tests.

use hexpilot::geo::{GeoPoint, LocalFrame};
use hexpilot::guidance::{ProfileSpec, RefPath, trapezoid_path};
use nalgebra::Vector3;

/// A home frame.
pub fn home() -> LocalFrame {
    LocalFrame::new(GeoPoint { lat_deg: 58.4, lon_deg: 15.6, alt_amsl_m: 100.0 })
}

/// A short climbing, turning reference path.
pub fn small_path() -> RefPath {
    let c = [
        Vector3::zeros(),
        Vector3::new(0.0, 0.0, -20.0),
        Vector3::new(120.0, 0.0, -20.0),
        Vector3::new(120.0, 60.0, -25.0),
    ];
    let spec = ProfileSpec {
        cruise_mps: 10.0,
        vertical_mps: 2.0,
        accel_mps2: 1.0,
        spacing_m: 20.0,
        acceptance_m: 3.0,
    };
    trapezoid_path(&c, &[0.0, 0.0, 3.0, 0.0], &spec).expect("path")
}
