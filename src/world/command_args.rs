//! Range checks on the coordinates, altitudes and speeds that commands carry, before anything
//! is acted on: a value out of range is DENIED with one STATUSTEXT line (what, the value, the
//! allowed range), never clamped to "here" or flown (mavlink 0.21 has no
//! `MAV_RESULT_INVALID_PARAM`; DENIED is MAVLink's "invalid parameters, do not retry").
//!
//! Rules (documented in docs/protocol.md):
//! * Latitude/longitude (params 5/6, COMMAND_INT x/y in degE7): both NaN (or both 0, as
//!   QGroundControl and MAVSDK send for "no position") mean "here"; otherwise both finite,
//!   |lat| ≤ 90°, |lon| ≤ 180°, and no farther from the vehicle than MIS_DIST_WPS (if > 0).
//! * Altitude (param7): NaN means the command's default; otherwise finite and, above home,
//!   within [`MIN_ALT_REL_M`]`..=` the top flight level (the mission rule). COMMAND_INT frames
//!   3 and 6 (relative) are above home, every other frame AMSL.
//! * DO_CHANGE_SPEED param2: −1 (no change), −2 (back to MPC_XY_CRUISE) or a finite speed
//!   > 0 m/s; above MPC_XY_VEL_MAX it is clipped (with a STATUSTEXT).

use crate::geo::GeoPoint;
use crate::mission::feasibility::{Limits, MIN_ALT_REL_M};
use crate::mission::geometry::distance_m;
use crate::protocol::command::CommandRequest;

/// MAV_FRAME_GLOBAL_RELATIVE_ALT and MAV_FRAME_GLOBAL_RELATIVE_ALT_INT.
const RELATIVE_FRAMES: [u8; 2] = [3, 6];

/// A checked position: `None` parts mean "here" / "the command's default".
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct Target {
    /// Latitude and longitude, degrees.
    pub lat_lon_deg: Option<(f64, f64)>,
    /// Altitude, m AMSL.
    pub alt_amsl_m: Option<f64>,
}

/// What the checks compare against.
#[derive(Debug, Clone, Copy)]
pub(super) struct Bounds {
    /// Home (AMSL reference).
    pub home: GeoPoint,
    /// Where the vehicle is now (for the distance limit).
    pub here: GeoPoint,
    /// Upload limits (top flight level, MIS_DIST_WPS).
    pub limits: Limits,
}

/// Checks params 5/6/7 of `req` for the command called `what`.
///
/// # Errors
/// One line naming the command, the value and the allowed range.
pub(super) fn target(req: &CommandRequest, what: &str, b: &Bounds) -> Result<Target, String> {
    let lat_lon_deg = lat_lon(req, what)?;
    if let Some((lat, lon)) = lat_lon_deg {
        let d = distance_m(b.here.lat_deg, b.here.lon_deg, lat, lon);
        let max = b.limits.dist_wps_m;
        if max > 0.0 && d > max {
            return Err(format!(
                "{what} refused: target {:.1} km away, over MIS_DIST_WPS {:.1} km",
                d / 1000.0,
                max / 1000.0
            ));
        }
    }
    let alt_amsl_m = altitude(req, what, b)?;
    Ok(Target { lat_lon_deg, alt_amsl_m })
}

fn lat_lon(req: &CommandRequest, what: &str) -> Result<Option<(f64, f64)>, String> {
    let (lat, lon) = if req.int_frame.is_some() {
        if req.x == 0 && req.y == 0 {
            return Ok(None);
        }
        (f64::from(req.x) * 1e-7, f64::from(req.y) * 1e-7)
    } else {
        let (a, b) = (f64::from(req.params[4]), f64::from(req.params[5]));
        if (a.is_nan() && b.is_nan()) || (a == 0.0 && b == 0.0) {
            return Ok(None);
        }
        (a, b)
    };
    if !(lat.is_finite() && lat.abs() <= 90.0) {
        return Err(format!("{what} refused: latitude {lat} outside -90..90 deg"));
    }
    if !(lon.is_finite() && lon.abs() <= 180.0) {
        return Err(format!("{what} refused: longitude {lon} outside -180..180 deg"));
    }
    Ok(Some((lat, lon)))
}

fn altitude(req: &CommandRequest, what: &str, b: &Bounds) -> Result<Option<f64>, String> {
    let raw = f64::from(req.params[6]);
    if raw.is_nan() {
        return Ok(None);
    }
    let relative = req.int_frame.is_some_and(|f| RELATIVE_FRAMES.contains(&f));
    let rel_m = if relative { raw } else { raw - b.home.alt_amsl_m };
    let top = b.limits.alt_max_rel_m;
    if !(rel_m.is_finite() && (MIN_ALT_REL_M..=top).contains(&rel_m)) {
        return Err(format!(
            "{what} refused: altitude {rel_m:.1} m above home outside {MIN_ALT_REL_M}..{top} m"
        ));
    }
    Ok(Some(b.home.alt_amsl_m + rel_m))
}

/// What a DO_CHANGE_SPEED asks for.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) enum SpeedRequest {
    /// −1: keep the current speed.
    Unchanged,
    /// −2: back to the default cruise speed.
    Default,
    /// This speed, m/s (already clipped), and whether it was clipped.
    Set(f64, bool),
}

/// Checks DO_CHANGE_SPEED param2 against MPC_XY_VEL_MAX (`max_mps`).
///
/// # Errors
/// NaN, ±inf, 0 and negative speeds other than −1 / −2.
pub(super) fn speed(req: &CommandRequest, max_mps: f64) -> Result<SpeedRequest, String> {
    let v = f64::from(req.params[1]);
    if v == -1.0 {
        return Ok(SpeedRequest::Unchanged);
    }
    if v == -2.0 {
        return Ok(SpeedRequest::Default);
    }
    if !(v.is_finite() && v > 0.0) {
        return Err(format!(
            "Speed {v} m/s refused: send more than 0 m/s, -1 (no change) or -2 (default)"
        ));
    }
    Ok(if v > max_mps { SpeedRequest::Set(max_mps, true) } else { SpeedRequest::Set(v, false) })
}
