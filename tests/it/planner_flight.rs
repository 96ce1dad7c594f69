//! Missions flown at the altitudes they give: `examples/cruise_15m.plan` (four waypoints at
//! 15 m above home, 10 m/s) planned by the vehicle and flown through the closed-loop helicopter
//! in simulated time (the World, no sockets). Between its first and last waypoint the vehicle
//! stays at 15 ± 2 m and, away from the corners, never slows below 8 m/s; a mission whose
//! waypoints climb from 10 to 20 m changes level while moving forward.

use hexpilot::mission::item::MissionKind;
use hexpilot::mission::store::MissionStore;
use hexpilot::mission_file::MissionFile;
use hexpilot::params::ParamStore;
use hexpilot::protocol::MavId;
use hexpilot::protocol::codec::Decoded;
use hexpilot::protocol::command::command_long;
use hexpilot::telemetry::scheduler::LinkProfile;
use hexpilot::time::{SimDuration, SimTime};
use hexpilot::vehicle::MissionState;
use hexpilot::world::outbound::{LinkId, Outbound, Payload};
use hexpilot::world::{World, WorldConfig};
use mavlink::dialects::common::*;
use nalgebra::Vector3;
use std::path::Path;

const GCS: MavId = MavId { system_id: 245, component_id: 190 };
const ME: MavId = MavId { system_id: 1, component_id: 1 };

/// One sample every 100 ms of simulated time.
struct Sample {
    pos_ned_m: Vector3<f64>,
    ground_speed_mps: f64,
    /// Mission items reached so far.
    reached: usize,
}

struct Flight {
    samples: Vec<Sample>,
    reached: Vec<u16>,
    /// The waypoints (NED m, altitude positive up in z) and their item numbers.
    waypoints: Vec<(u16, Vector3<f64>)>,
}

fn send(w: &mut World, msg: MavMessage) {
    let mut out = Vec::new();
    let now = w.now();
    w.handle(LinkId(0), Decoded::Message { from: GCS, msg: Box::new(msg) }, now, &mut out);
}

fn fly_file(name: &str) -> Flight {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("examples").join(name);
    let file = MissionFile::load(&path).expect("example loads");
    let frame = hexpilot::geo::LocalFrame::new(file.home);
    let waypoints = file
        .items
        .iter()
        .filter(|it| it.command == 16)
        .map(|it| {
            let (n, e) = frame.to_ne_m(it.lat_deg(), it.lon_deg());
            (it.seq, Vector3::new(n, e, it.alt_rel_m(file.home.alt_amsl_m)))
        })
        .collect();
    let mut missions = MissionStore::new();
    missions.replace(MissionKind::Mission, file.items.clone()).expect("mission stored");
    let mut w = World::new(WorldConfig {
        own: ME,
        home: file.home,
        links: vec![LinkProfile::Normal],
        params: ParamStore::from_embedded().expect("params"),
        missions,
    });
    let arm = [1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0];
    send(&mut w, command_long(MavCmd::MAV_CMD_COMPONENT_ARM_DISARM, ME, arm));
    let nan = f32::NAN;
    let mode = [1.0, 4.0, 4.0, nan, nan, nan, nan];
    send(&mut w, command_long(MavCmd::MAV_CMD_DO_SET_MODE, ME, mode));
    let mut f = Flight { samples: Vec::new(), reached: Vec::new(), waypoints };
    let mut out: Vec<Outbound> = Vec::new();
    while w.now() < SimTime(1_200 * 1_000_000) {
        let next = w.now() + SimDuration::from_millis(100);
        w.advance(next, &mut out);
        for o in out.drain(..) {
            if let Payload::Msg(MavMessage::MISSION_ITEM_REACHED(r)) = o.payload {
                f.reached.push(r.seq);
            }
        }
        let v = w.snapshot().vel_ned_mps();
        f.samples.push(Sample {
            pos_ned_m: w.vehicle().true_pos_ned_m(),
            ground_speed_mps: v.x.hypot(v.y),
            reached: f.reached.len(),
        });
        if w.snapshot().mission_state() == MissionState::Complete && !w.snapshot().armed() {
            break;
        }
    }
    f
}

impl Flight {
    /// The samples after the item `first` was reached and before `last` was.
    fn between(&self, first: u16, last: u16) -> impl Iterator<Item = &Sample> {
        let idx = |seq: u16| self.reached.iter().position(|&s| s == seq).expect("item reached");
        let (a, b) = (idx(first) + 1, idx(last) + 1);
        self.samples.iter().filter(move |s| s.reached >= a && s.reached < b)
    }

    /// Horizontal distance to the nearest waypoint, m.
    fn to_nearest_waypoint_m(&self, p: Vector3<f64>) -> f64 {
        self.waypoints
            .iter()
            .map(|(_, w)| (w.x - p.x).hypot(w.y - p.y))
            .fold(f64::INFINITY, f64::min)
    }
}

#[test]
fn a_15_m_mission_is_cruised_at_15_m_without_slowing_between_waypoints() {
    let f = fly_file("cruise_15m.plan");
    let (first, last) = (f.waypoints[0].0, f.waypoints[f.waypoints.len() - 1].0);
    assert!(f.reached.contains(&last), "the mission is flown: reached {:?}", f.reached);
    let between: Vec<&Sample> = f.between(first, last).collect();
    assert!(between.len() > 300, "{} samples between the waypoints", between.len());
    let (lo, hi) = between
        .iter()
        .map(|s| -s.pos_ned_m.z)
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), a| (l.min(a), h.max(a)));
    eprintln!("cruise altitude {lo:.2}..{hi:.2} m");
    assert!(lo >= 13.0 && hi <= 17.0, "cruise altitude {lo:.1}..{hi:.1} m, not 15 ± 2 m");
    // Away from the corners (a 90° turn inside one cell is flown at 5 m/s), at cruise speed.
    let slowest = between
        .iter()
        .filter(|s| f.to_nearest_waypoint_m(s.pos_ned_m) > 40.0)
        .map(|s| s.ground_speed_mps)
        .fold(f64::INFINITY, f64::min);
    eprintln!("slowest ground speed away from the corners {slowest:.2} m/s");
    assert!(slowest >= 8.0, "slowest ground speed between waypoints {slowest:.2} m/s");
}

#[test]
fn a_climb_between_waypoints_is_flown_moving_forward() {
    // simple_10_20m.plan: takeoff to 10 m, waypoints at 20, 20, 15 and 10 m, 8 m/s.
    let f = fly_file("simple_10_20m.plan");
    let seqs: Vec<u16> = f.waypoints.iter().map(|w| w.0).collect();
    for (seq, wp) in &f.waypoints {
        assert!(f.reached.contains(seq), "waypoint {seq} reached: {:?}", f.reached);
        let (_, closest) = f
            .samples
            .iter()
            .map(|s| (s, (s.pos_ned_m - Vector3::new(wp.x, wp.y, -wp.z)).norm()))
            .fold(
                (None, f64::INFINITY),
                |(b, d), (s, e)| if e < d { (Some(s), e) } else { (b, d) },
            );
        assert!(closest < 4.0, "waypoint {seq} at {:.0} m passed within {closest:.1} m", wp.z);
    }
    // Every level change happens while moving: the vehicle never climbs or descends more
    // than 2 m while slower than 3 m/s over ground between the first and last waypoint.
    let samples: Vec<&Sample> = f.between(seqs[0], seqs[seqs.len() - 1]).collect();
    let mut slow_alt_change = 0.0_f64;
    for w in samples.windows(2) {
        if w[0].ground_speed_mps < 3.0 && w[1].ground_speed_mps < 3.0 {
            slow_alt_change += (w[1].pos_ned_m.z - w[0].pos_ned_m.z).abs();
        }
    }
    let changing: Vec<f64> = samples
        .windows(2)
        .filter(|w| (w[1].pos_ned_m.z - w[0].pos_ned_m.z).abs() > 0.05)
        .map(|w| w[1].ground_speed_mps)
        .collect();
    let min_changing = changing.iter().copied().fold(f64::INFINITY, f64::min);
    eprintln!(
        "level change at a near stop {slow_alt_change:.1} m; ground speed while changing level >= {min_changing:.2} m/s"
    );
    assert!(slow_alt_change < 2.0, "{slow_alt_change:.1} m of level change flown at a near stop");
}
