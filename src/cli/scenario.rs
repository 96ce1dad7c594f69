//! Scripted events for a headless run (`hexpilot fly --events FILE`): timed PARAM_SETs, fence
//! uploads and ADS-B tracks, fed to the world as decoded MAVLink through `World::handle` (the
//! runtime's path), never by a shortcut into the vehicle. The file is TOML:
//!
//! ```toml
//! [[param]]              # PARAM_SET name = value at at_s (0: before arming)
//! at_s = 0.0
//! name = "SIM_WIND_SPD"
//! value = 6.0
//!
//! [[fence]]              # a whole fence uploaded (MISSION_COUNT / ITEM_INT handshake)
//! at_s = 35.0
//! circles = [{ north_m = 300.0, east_m = 0.0, radius_m = 40.0 }]
//! polygons = [[[100.0, 50.0], [150.0, 50.0], [150.0, 90.0]]]   # (north_m, east_m) vertices
//!
//! [[adsb]]               # a target flying a straight line, reported every every_s
//! icao = 11259375
//! callsign = "INTRUDER"
//! from_s = 20.0
//! until_s = 90.0
//! every_s = 1.0
//! north_m = 250.0        # where it is at from_s, m from home
//! east_m = 60.0
//! alt_rel_m = 30.0       # above home
//! heading_deg = 270.0
//! speed_mps = 4.0
//! climb_mps = 0.0
//! ```
//!
//! Times are simulated seconds since the run started. Positions are metres north/east of the
//! mission's home; the driver converts them to WGS84 for the messages.

use anyhow::{Context, Result, bail};
use hexpilot::geo::{GeoPoint, LocalFrame};
use hexpilot::mav::units::{
    deg_to_e7, m_to_mm, mps_to_cmps_i16, mps_to_cmps_u16, rad_to_cdeg_heading,
};
use hexpilot::mission::item::{MissionItem, MissionKind, cmd, frame};
use hexpilot::params::{ParamType, ParamValue};
use hexpilot::protocol::MavId;
use hexpilot::protocol::codec::Decoded;
use hexpilot::protocol::mission_wire;
use hexpilot::protocol::param_protocol::encode_value;
use hexpilot::time::SimTime;
use hexpilot::world::World;
use hexpilot::world::outbound::{LinkId, Outbound, Payload};
use mavlink::dialects::common::{
    ADSB_VEHICLE_DATA, AdsbAltitudeType, AdsbEmitterType, AdsbFlags, MavMessage, MavMissionResult,
    PARAM_SET_DATA,
};
use nalgebra::Vector3;
use std::path::Path;

/// Most events of each kind a file may hold.
const MAX_EVENTS: usize = 1000;
/// Where the ADS-B receiver's reports come from (a PX4 ADS-B component).
const ADSB_SOURCE: MavId = MavId { system_id: 1, component_id: 156 };
/// The vehicle addressed.
const VEHICLE: MavId = MavId { system_id: 1, component_id: 1 };

/// A timed PARAM_SET.
#[derive(Debug, Clone, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ParamEvent {
    /// When, s.
    pub at_s: f64,
    /// Parameter name.
    pub name: String,
    /// Value.
    pub value: f64,
}

/// A circle of a fence upload.
#[derive(Debug, Clone, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Circle {
    /// Centre, m north of home.
    pub north_m: f64,
    /// Centre, m east of home.
    pub east_m: f64,
    /// Radius, m.
    pub radius_m: f64,
}

/// A timed fence upload (exclusion zones; the whole fence is replaced).
#[derive(Debug, Clone, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FenceEvent {
    /// When, s.
    pub at_s: f64,
    /// Exclusion circles.
    #[serde(default)]
    pub circles: Vec<Circle>,
    /// Exclusion polygons, vertices (north_m, east_m).
    #[serde(default)]
    pub polygons: Vec<Vec<(f64, f64)>>,
}

/// An ADS-B target on a straight line.
#[derive(Debug, Clone, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AdsbTrack {
    /// ICAO address.
    pub icao: u32,
    /// Callsign (up to 8 characters).
    #[serde(default)]
    pub callsign: String,
    /// First report, s.
    pub from_s: f64,
    /// Last report, s.
    pub until_s: f64,
    /// Report interval, s.
    #[serde(default = "one_second")]
    pub every_s: f64,
    /// Position at `from_s`, m north of home.
    pub north_m: f64,
    /// Position at `from_s`, m east of home.
    pub east_m: f64,
    /// Altitude above home at `from_s`, m.
    pub alt_rel_m: f64,
    /// Course, degrees clockwise from north.
    pub heading_deg: f64,
    /// Ground speed, m/s.
    pub speed_mps: f64,
    /// Climb rate, m/s (up).
    #[serde(default)]
    pub climb_mps: f64,
}

fn one_second() -> f64 {
    1.0
}

impl AdsbTrack {
    fn vel_ned_mps(&self) -> Vector3<f64> {
        let h = self.heading_deg.to_radians();
        Vector3::new(self.speed_mps * h.cos(), self.speed_mps * h.sin(), -self.climb_mps)
    }

    /// The true position at `t_s` (on the line, also outside the reporting window), NED m.
    pub fn pos_ned_m(&self, t_s: f64) -> Vector3<f64> {
        Vector3::new(self.north_m, self.east_m, -self.alt_rel_m)
            + self.vel_ned_mps() * (t_s - self.from_s)
    }

    /// Whether the target exists at `t_s` (between its first and last report).
    pub fn active(&self, t_s: f64) -> bool {
        t_s >= self.from_s && t_s <= self.until_s
    }
}

/// The events of one run.
#[derive(Debug, Clone, Default, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scenario {
    /// PARAM_SETs.
    #[serde(default)]
    pub param: Vec<ParamEvent>,
    /// Fence uploads.
    #[serde(default)]
    pub fence: Vec<FenceEvent>,
    /// ADS-B targets.
    #[serde(default)]
    pub adsb: Vec<AdsbTrack>,
}

impl Scenario {
    /// Reads and checks `path`.
    ///
    /// # Errors
    /// A file that cannot be read or parsed, or an event with a bad time or value.
    pub fn load(path: &Path) -> Result<Self> {
        let text = std::fs::read_to_string(path)
            .with_context(|| format!("reading --events {}", path.display()))?;
        let s: Scenario = toml::from_str(&text)
            .with_context(|| format!("--events {}: not a scenario file", path.display()))?;
        s.check().with_context(|| format!("--events {}", path.display()))?;
        Ok(s)
    }

    fn check(&self) -> Result<()> {
        let bad_t = |t: f64| !(t.is_finite() && t >= 0.0);
        if self.param.len().max(self.fence.len()).max(self.adsb.len()) > MAX_EVENTS {
            bail!("more than {MAX_EVENTS} events of one kind; split the run");
        }
        for p in &self.param {
            if bad_t(p.at_s) || !p.value.is_finite() {
                bail!(
                    "param {}: at_s {} / value {} must be finite, at_s >= 0",
                    p.name,
                    p.at_s,
                    p.value
                );
            }
        }
        for f in &self.fence {
            if bad_t(f.at_s) {
                bail!("fence at_s {} must be finite and >= 0", f.at_s);
            }
            if f.circles.iter().any(|c| !(c.radius_m.is_finite() && c.radius_m > 0.0)) {
                bail!("fence at {} s: a circle radius is not positive", f.at_s);
            }
            if f.polygons.iter().any(|p| p.len() < 3) {
                bail!("fence at {} s: a polygon has fewer than 3 vertices", f.at_s);
            }
        }
        for a in &self.adsb {
            let finite =
                [a.north_m, a.east_m, a.alt_rel_m, a.heading_deg, a.speed_mps, a.climb_mps]
                    .iter()
                    .all(|v| v.is_finite());
            if bad_t(a.from_s)
                || a.until_s < a.from_s
                || a.every_s.partial_cmp(&0.05) != Some(std::cmp::Ordering::Greater)
                || !finite
            {
                bail!(
                    "adsb {}: needs 0 <= from_s <= until_s, every_s > 0.05 and finite numbers",
                    a.icao
                );
            }
        }
        Ok(())
    }
}

/// Feeds a scenario to a world as time passes.
pub struct Driver {
    scenario: Scenario,
    frame: LocalFrame,
    params_done: Vec<bool>,
    fences_done: Vec<bool>,
    next_report_s: Vec<f64>,
}

impl Driver {
    /// A driver for `scenario` around `home`.
    pub fn new(scenario: Scenario, home: GeoPoint) -> Self {
        let next_report_s = scenario.adsb.iter().map(|a| a.from_s).collect();
        Self {
            params_done: vec![false; scenario.param.len()],
            fences_done: vec![false; scenario.fence.len()],
            next_report_s,
            frame: LocalFrame::new(home),
            scenario,
        }
    }

    /// The ADS-B tracks (for checks and drawings).
    pub fn tracks(&self) -> &[AdsbTrack] {
        &self.scenario.adsb
    }

    /// Sends every event due by the world's time. Returns what the scenario did, one line each
    /// (for the run's log).
    ///
    /// # Errors
    /// A PARAM_SET or fence upload the vehicle refused (with its STATUSTEXT).
    pub fn poll(&mut self, w: &mut World, out: &mut Vec<Outbound>) -> Result<Vec<String>> {
        let now = w.now();
        let t_s = now.as_secs_f64();
        let mut done = Vec::new();
        for i in 0..self.scenario.param.len() {
            let p = self.scenario.param[i].clone();
            if !self.params_done[i] && p.at_s <= t_s {
                self.params_done[i] = true;
                set_param(w, &p, now, out)?;
                done.push(format!("{t_s:.1} s: PARAM_SET {} = {}", p.name, p.value));
            }
        }
        for i in 0..self.scenario.fence.len() {
            let f = self.scenario.fence[i].clone();
            if !self.fences_done[i] && f.at_s <= t_s {
                self.fences_done[i] = true;
                let items = fence_items(&f, &self.frame);
                upload_fence(w, &items, now, out)?;
                done.push(format!("{t_s:.1} s: fence uploaded ({} items)", items.len()));
            }
        }
        for i in 0..self.scenario.adsb.len() {
            let a = &self.scenario.adsb[i];
            while a.active(t_s) && self.next_report_s[i] <= t_s {
                let msg = adsb_message(a, t_s, &self.frame);
                let d = Decoded::Message { from: ADSB_SOURCE, msg: Box::new(msg) };
                w.handle(LinkId(0), d, now, out);
                self.next_report_s[i] += a.every_s;
            }
        }
        Ok(done)
    }
}

fn statustexts(out: &[Outbound], from: usize) -> String {
    let texts: Vec<String> = out[from..]
        .iter()
        .filter_map(|o| match &o.payload {
            Payload::Msg(MavMessage::STATUSTEXT(t)) => {
                Some(t.text.to_str().unwrap_or("").to_string())
            }
            _ => None,
        })
        .collect();
    texts.join("")
}

fn set_param(w: &mut World, p: &ParamEvent, now: SimTime, out: &mut Vec<Outbound>) -> Result<()> {
    let Some(meta) = w.params().meta(&p.name) else {
        bail!(
            "param {}: no such parameter; check the name (hexpilot's list: docs/params.md)",
            p.name
        );
    };
    let value = match meta.ty {
        ParamType::Real32 => ParamValue::Real32(p.value as f32),
        ParamType::Int32 => ParamValue::Int32(p.value.round() as i32),
    };
    let (param_value, param_type) = encode_value(value);
    let msg = MavMessage::PARAM_SET(PARAM_SET_DATA {
        param_value,
        target_system: VEHICLE.system_id,
        target_component: VEHICLE.component_id,
        param_id: p.name.as_str().into(),
        param_type,
    });
    let start = out.len();
    w.handle(LinkId(0), Decoded::Message { from: super::fly::GCS, msg: Box::new(msg) }, now, out);
    let stored = w.params().get(&p.name) == Some(value);
    if !stored {
        bail!("PARAM_SET {} = {} refused: {}", p.name, p.value, statustexts(out, start));
    }
    Ok(())
}

/// The fence list of `f`: circles, then polygons (exclusion).
fn fence_items(f: &FenceEvent, frame: &LocalFrame) -> Vec<MissionItem> {
    let mut items = Vec::new();
    let mut push = |command: u16, ne: (f64, f64), param1: f32| {
        let g = frame.to_geo(Vector3::new(ne.0, ne.1, 0.0));
        let seq = items.len() as u16;
        items.push(MissionItem {
            seq,
            frame: frame::GLOBAL,
            command,
            current: false,
            autocontinue: true,
            param1,
            param2: 0.0,
            param3: 0.0,
            param4: 0.0,
            x: deg_to_e7(g.lat_deg),
            y: deg_to_e7(g.lon_deg),
            z: 0.0,
            kind: MissionKind::Fence,
        });
    };
    for c in &f.circles {
        push(cmd::FENCE_CIRCLE_EXCLUSION, (c.north_m, c.east_m), c.radius_m as f32);
    }
    for poly in &f.polygons {
        for &v in poly {
            push(cmd::FENCE_POLYGON_EXCLUSION, v, poly.len() as f32);
        }
    }
    items
}

/// Uploads `items` as the fence, the way a ground station does (count, then each requested
/// item); the final MISSION_ACK must be ACCEPTED.
fn upload_fence(
    w: &mut World,
    items: &[MissionItem],
    now: SimTime,
    out: &mut Vec<Outbound>,
) -> Result<()> {
    let start = out.len();
    let gcs = super::fly::GCS;
    let count = mission_wire::count(VEHICLE, items.len() as u16, MissionKind::Fence);
    w.handle(LinkId(0), Decoded::Message { from: gcs, msg: Box::new(count) }, now, out);
    let mut seen = start;
    for _ in 0..=items.len() {
        let mut next = None;
        for o in &out[seen..] {
            match &o.payload {
                Payload::Msg(MavMessage::MISSION_REQUEST_INT(r)) => next = Some(r.seq),
                Payload::Msg(MavMessage::MISSION_ACK(a)) => {
                    if a.mavtype == MavMissionResult::MAV_MISSION_ACCEPTED {
                        return Ok(());
                    }
                    bail!("fence upload refused ({:?}): {}", a.mavtype, statustexts(out, start));
                }
                _ => {}
            }
        }
        seen = out.len();
        let Some(seq) = next else { break };
        let Some(item) = items.get(usize::from(seq)) else { break };
        let Some(msg) = mission_wire::item_reply(VEHICLE, item, false, true) else { break };
        w.handle(LinkId(0), Decoded::Message { from: gcs, msg: Box::new(msg) }, now, out);
    }
    bail!("fence upload did not finish: {}", statustexts(out, start))
}

/// The ADSB_VEHICLE report of `a` at `t_s`, every field set.
fn adsb_message(a: &AdsbTrack, t_s: f64, frame: &LocalFrame) -> MavMessage {
    let g = frame.to_geo(a.pos_ned_m(t_s));
    let callsign: String = a.callsign.chars().take(8).collect();
    MavMessage::ADSB_VEHICLE(ADSB_VEHICLE_DATA {
        ICAO_address: a.icao,
        lat: deg_to_e7(g.lat_deg),
        lon: deg_to_e7(g.lon_deg),
        altitude: m_to_mm(g.alt_amsl_m),
        heading: rad_to_cdeg_heading(a.heading_deg.to_radians()),
        hor_velocity: mps_to_cmps_u16(a.speed_mps),
        ver_velocity: mps_to_cmps_i16(a.climb_mps),
        flags: AdsbFlags::ADSB_FLAGS_VALID_COORDS
            | AdsbFlags::ADSB_FLAGS_VALID_ALTITUDE
            | AdsbFlags::ADSB_FLAGS_VALID_HEADING
            | AdsbFlags::ADSB_FLAGS_VALID_VELOCITY
            | AdsbFlags::ADSB_FLAGS_VALID_CALLSIGN
            | AdsbFlags::ADSB_FLAGS_VERTICAL_VELOCITY_VALID
            | AdsbFlags::ADSB_FLAGS_SIMULATED,
        squawk: 1200,
        altitude_type: AdsbAltitudeType::ADSB_ALTITUDE_TYPE_GEOMETRIC,
        callsign: callsign.as_str().into(),
        emitter_type: AdsbEmitterType::ADSB_EMITTER_TYPE_LIGHT,
        tslc: 1,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_scenario_parses_and_bad_ones_are_refused() {
        let ok: Scenario = toml::from_str(
            "[[param]]\nat_s = 0\nname = \"X\"\nvalue = 1\n[[adsb]]\nicao = 1\nfrom_s = 1\nuntil_s = 2\nnorth_m = 0\neast_m = 0\nalt_rel_m = 10\nheading_deg = 90\nspeed_mps = 5\n",
        )
        .expect("parses");
        assert!(ok.check().is_ok());
        assert!((ok.adsb[0].pos_ned_m(3.0) - Vector3::new(0.0, 10.0, -10.0)).norm() < 1e-9);
        let bad: Scenario = toml::from_str("[[fence]]\nat_s = -1\n").expect("parses");
        assert!(bad.check().is_err());
        assert!(toml::from_str::<Scenario>("[[wind]]\nat_s = 1\n").is_err(), "unknown table");
    }
}
