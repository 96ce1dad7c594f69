//! `traj.json`: the smoothed trajectory in the contract format
//! `{"samples":[{"t_s","lat","lon","alt_m","vn_mps","ve_mps","vd_mps","roll_deg","pitch_deg",
//! "yaw_deg"}], "stats":{"smooth_ms","max_cross_track_m","duration_s"}}`.
//! `alt_m` is relative to home (−NED down); `yaw_deg` is in [0, 360).

use hexpilot::geo::LocalFrame;
use hexpilot::smoothing::{SmoothResult, TrajSample};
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::cli::test_paths::{home, small_path};
    use hexpilot::control::Gains;
    use hexpilot::dynamics::Airframe;
    use hexpilot::geo::GeoPoint;
    use hexpilot::smoothing::smooth;

    #[test]
    fn traj_json_has_exactly_the_contract_keys_and_consistent_values() {
        let path = small_path();
        let r = smooth(&path, &Airframe::default(), &Gains::default(), 0.02).expect("smooth");
        let frame = home();
        let text = traj_json(&r, &frame, 1.5, 0.1);
        let v: serde_json::Value = serde_json::from_str(&text).expect("valid JSON");
        let top: Vec<&str> = v.as_object().expect("object").keys().map(|k| k.as_str()).collect();
        assert_eq!(top, ["samples", "stats"]);
        let stats = v["stats"].as_object().expect("stats");
        let mut keys: Vec<&str> = stats.keys().map(|k| k.as_str()).collect();
        keys.sort_unstable();
        assert_eq!(keys, ["duration_s", "max_cross_track_m", "smooth_ms"]);
        assert_eq!(v["stats"]["smooth_ms"], 1.5);
        let samples = v["samples"].as_array().expect("samples");
        let mut want = [
            "t_s",
            "lat",
            "lon",
            "alt_m",
            "vn_mps",
            "ve_mps",
            "vd_mps",
            "roll_deg",
            "pitch_deg",
            "yaw_deg",
        ];
        want.sort_unstable();
        for s in samples {
            let mut k: Vec<&str> =
                s.as_object().expect("sample").keys().map(|k| k.as_str()).collect();
            k.sort_unstable();
            assert_eq!(k, want);
        }
        // Spacing at least 0.1 s, first and last kept; values match the samples.
        assert!(samples.len() > 10 && samples.len() < r.samples.len());
        let last = r.samples.last().expect("samples");
        let j = &samples[samples.len() - 1];
        assert_eq!(j["t_s"].as_f64(), Some(last.t_s));
        assert!((j["alt_m"].as_f64().expect("alt") + last.pos_ned_m.z).abs() < 1e-9);
        let geo = GeoPoint {
            lat_deg: j["lat"].as_f64().expect("lat"),
            lon_deg: j["lon"].as_f64().expect("lon"),
            alt_amsl_m: 100.0 + j["alt_m"].as_f64().expect("alt"),
        };
        assert!((frame.to_ned_m(geo) - last.pos_ned_m).norm() < 1e-3);
        let yaw = j["yaw_deg"].as_f64().expect("yaw");
        assert!((0.0..360.0).contains(&yaw));
    }
}
