//! `traj.json`: the smoothed trajectory in the contract format
//! `{"samples":[{"t_s","lat","lon","alt_m","vn_mps","ve_mps","vd_mps","roll_deg","pitch_deg",
//! "yaw_deg"}], "stats":{"smooth_ms","max_cross_track_m","duration_s"}}`.
//! `alt_m` is relative to home (−NED down); `yaw_deg` is in [0, 360).

use super::{SmoothResult, TrajSample};
use crate::geo::LocalFrame;
use serde::Serialize;

#[derive(Serialize)]
struct JsonSample {
    t_s: f64,
    lat: f64,
    lon: f64,
    alt_m: f64,
    vn_mps: f64,
    ve_mps: f64,
    vd_mps: f64,
    roll_deg: f64,
    pitch_deg: f64,
    yaw_deg: f64,
}

#[derive(Serialize)]
struct JsonStats {
    smooth_ms: f64,
    max_cross_track_m: f64,
    duration_s: f64,
}

#[derive(Serialize)]
struct JsonDoc {
    samples: Vec<JsonSample>,
    stats: JsonStats,
}

fn to_json_sample(s: &TrajSample, frame: &LocalFrame) -> JsonSample {
    let geo = frame.to_geo(s.pos_ned_m);
    let (roll, pitch, yaw) = s.euler_rad();
    JsonSample {
        t_s: s.t_s,
        lat: geo.lat_deg,
        lon: geo.lon_deg,
        alt_m: -s.pos_ned_m.z,
        vn_mps: s.vel_ned_mps.x,
        ve_mps: s.vel_ned_mps.y,
        vd_mps: s.vel_ned_mps.z,
        roll_deg: roll.to_degrees(),
        pitch_deg: pitch.to_degrees(),
        yaw_deg: yaw.to_degrees().rem_euclid(360.0),
    }
}

/// The samples to write: every sample at least `min_dt_s` after the previous one written, and
/// always the first and the last.
pub fn decimate(samples: &[TrajSample], min_dt_s: f64) -> Vec<&TrajSample> {
    let mut out: Vec<&TrajSample> = Vec::new();
    for s in samples {
        match out.last() {
            Some(prev) if s.t_s - prev.t_s < min_dt_s - 1e-9 => {}
            _ => out.push(s),
        }
    }
    if let (Some(last), Some(written)) = (samples.last(), out.last())
        && written.t_s != last.t_s
    {
        out.push(last);
    }
    out
}

/// The `traj.json` text for `result` (lat/lon through `frame`), writing samples at most every
/// `min_dt_s` seconds (0: all), with the measured smoothing time `smooth_ms`.
pub fn traj_json(
    result: &SmoothResult,
    frame: &LocalFrame,
    smooth_ms: f64,
    min_dt_s: f64,
) -> String {
    let doc = JsonDoc {
        samples: decimate(&result.samples, min_dt_s)
            .into_iter()
            .map(|s| to_json_sample(s, frame))
            .collect(),
        stats: JsonStats {
            smooth_ms,
            max_cross_track_m: result.max_cross_track_m,
            duration_s: result.duration_s,
        },
    };
    serde_json::to_string(&doc).unwrap_or_else(|e| format!("{{\"error\":\"{e}\"}}"))
}
