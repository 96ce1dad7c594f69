//! Offboard's rules on a whole vehicle in simulated time: the 2 Hz entry rule, setpoint loss →
//! COM_OBL_RC_ACT with PX4's words, MAVSDK's start on the ground (a climb setpoint takes off;
//! a zero one is disarmed after COM_DISARM_PRFLT), POSITION_TARGET_* only in Offboard,
//! setpoints for another system ignored, refusals said once.

use super::offboard_support::*;
use super::support::centred_sticks;
use hexpilot::vehicle::FlightMode;
use hexpilot::vehicle::failsafe::FailsafeCause;
use mavlink::dialects::common::*;

fn hold_here(sim: &Sim) -> MavMessage {
    let p = sim.w.vehicle().true_pos_ned_m();
    pos_yaw(p.x as f32, p.y as f32, p.z as f32, 0.0)
}

#[test]
fn offboard_is_denied_without_a_2_hz_stream() {
    let mut sim = Sim::airborne(&[]);
    let here = hold_here(&sim);
    assert_eq!(sim.offboard_mode(), Some(MavResult::MAV_RESULT_DENIED), "no setpoint yet");
    assert!(sim.texts().iter().any(|t| t.contains("Offboard refused")), "{:?}", sim.texts());
    let m = here.clone();
    sim.stream(3.2, 1.0, move |_| Some(m.clone()));
    assert_eq!(sim.offboard_mode(), Some(MavResult::MAV_RESULT_DENIED), "1 Hz");
    sim.wait(0.6);
    assert_eq!(sim.offboard_mode(), Some(MavResult::MAV_RESULT_DENIED), "stale");
    assert_eq!(sim.w.vehicle().mode(), FlightMode::Hold);
    let m = here.clone();
    sim.stream(1.5, 4.0, move |_| Some(m.clone()));
    assert_eq!(sim.offboard_mode(), Some(MavResult::MAV_RESULT_ACCEPTED), "4 Hz");
    assert_eq!(sim.w.vehicle().mode(), FlightMode::Offboard);
}

#[test]
fn setpoint_loss_holds_by_default_with_px4_words() {
    let mut sim = Sim::airborne(&[]);
    let here = hold_here(&sim);
    sim.enter_offboard(move |_| Some(here.clone()));
    sim.wait(0.9);
    assert_eq!(sim.w.vehicle().mode(), FlightMode::Offboard, "within COM_OF_LOSS_T");
    sim.wait(0.3);
    assert_eq!(sim.w.vehicle().mode(), FlightMode::Hold, "COM_OBL_RC_ACT 0: Hold");
    let said = sim.texts();
    assert!(said.iter().any(|t| t.starts_with("Failsafe enabled: no offboard")), "{said:?}");
    assert!(!sim.w.vehicle().failsafe_active(FailsafeCause::OffboardLost), "left Offboard");
    assert!(sim.w.vehicle().armed());
}

#[test]
fn setpoint_loss_with_sticks_hands_over_to_the_stick_mode_com_obl_rc_act_names() {
    for (act, mode) in [(0.0, FlightMode::Position), (1.0, FlightMode::Altitude)] {
        // Sticks heard once and trusted for COM_RC_LOSS_T 35 s: manual control is present.
        let mut sim = Sim::airborne(&[("COM_OBL_RC_ACT", act), ("COM_RC_LOSS_T", 35.0)]);
        sim.send(centred_sticks(1));
        let here = hold_here(&sim);
        sim.enter_offboard(move |_| Some(here.clone()));
        sim.wait(1.5);
        assert_eq!(sim.w.vehicle().mode(), mode, "COM_OBL_RC_ACT {act} with sticks");
        assert!(sim.w.vehicle().armed());
        let said = sim.texts();
        let words = format!("Failsafe enabled: no offboard; {}", mode.name());
        assert!(said.iter().any(|t| t.starts_with(&words)), "{said:?}");
    }
}

#[test]
fn setpoint_loss_lands_or_returns_as_com_obl_rc_act_says() {
    for (act, mode) in [(4.0, FlightMode::Land), (3.0, FlightMode::Return)] {
        let mut sim = Sim::airborne(&[("COM_OBL_RC_ACT", act), ("COM_OF_LOSS_T", 2.0)]);
        let here = hold_here(&sim);
        sim.enter_offboard(move |_| Some(here.clone()));
        sim.wait(1.5);
        assert_eq!(sim.w.vehicle().mode(), FlightMode::Offboard, "COM_OF_LOSS_T 2 s");
        sim.wait(1.0);
        assert_eq!(sim.w.vehicle().mode(), mode, "COM_OBL_RC_ACT {act}");
    }
}

#[test]
fn mavsdk_start_on_the_ground_then_a_climb_takes_off() {
    let mut sim = Sim::new(&[]);
    assert_eq!(sim.arm(), Some(MavResult::MAV_RESULT_ACCEPTED));
    // MAVSDK: one zero setpoint, start() at once (it streams at 20 Hz from then on).
    sim.send(vel_yaw(0.0, 0.0, 0.0, 0.0));
    assert_eq!(sim.offboard_mode(), Some(MavResult::MAV_RESULT_ACCEPTED));
    sim.stream(5.0, 20.0, |_| Some(vel_yaw(0.0, 0.0, 0.0, 0.0)));
    assert!(sim.w.vehicle().armed() && sim.w.vehicle().helicopter().on_ground());
    let s = sim.stream(12.0, 20.0, |_| Some(vel_yaw(0.0, 0.0, -2.0, 0.0)));
    assert!(sim.w.vehicle().armed(), "a climb setpoint is not disarmed by COM_DISARM_PRFLT");
    let alt = -s.last().map_or(0.0, |x| x.pos.z);
    assert!(alt > 15.0, "climbed to {alt} m");
    // Descending to the ground in Offboard: disarmed after COM_DISARM_LAND.
    sim.stream(20.0, 20.0, |_| Some(vel_yaw(0.0, 0.0, 1.5, 0.0)));
    sim.stream(5.0, 20.0, |_| Some(vel_yaw(0.0, 0.0, 0.5, 0.0)));
    assert!(!sim.w.vehicle().armed(), "landed in Offboard and disarmed");
}

#[test]
fn a_zero_setpoint_on_the_ground_is_disarmed_after_com_disarm_prflt() {
    let mut sim = Sim::new(&[]);
    assert_eq!(sim.arm(), Some(MavResult::MAV_RESULT_ACCEPTED));
    sim.enter_offboard(|_| Some(vel_yaw(0.0, 0.0, 0.0, 0.0)));
    sim.stream(8.0, 20.0, |_| Some(vel_yaw(0.0, 0.0, 0.0, 0.0)));
    assert!(sim.w.vehicle().armed());
    sim.stream(2.5, 20.0, |_| Some(vel_yaw(0.0, 0.0, 0.0, 0.0)));
    assert!(!sim.w.vehicle().armed(), "COM_DISARM_PRFLT 10 s");
    assert!(sim.texts().iter().any(|t| t.contains("COM_DISARM_PRFLT")), "{:?}", sim.texts());
}

#[test]
fn position_targets_stream_only_in_offboard() {
    let mut sim = Sim::airborne(&[]);
    let is_target = |m: &MavMessage| {
        matches!(
            m,
            MavMessage::POSITION_TARGET_LOCAL_NED(_) | MavMessage::POSITION_TARGET_GLOBAL_INT(_)
        )
    };
    assert_eq!(sim.count(is_target), 0, "not before Offboard");
    let yaw = 0.5f32;
    sim.enter_offboard(move |_| Some(pos_yaw(3.0, 4.0, -20.0, yaw)));
    sim.out.clear();
    sim.stream(2.0, 20.0, move |_| Some(pos_yaw(3.0, 4.0, -20.0, yaw)));
    let local: Vec<_> = sim
        .out
        .iter()
        .filter_map(|o| match &o.payload {
            hexpilot::world::outbound::Payload::Msg(MavMessage::POSITION_TARGET_LOCAL_NED(d)) => {
                Some(d.clone())
            }
            _ => None,
        })
        .collect();
    // Onboard link: 10 Hz each.
    assert!((19..=21).contains(&local.len()), "{} POSITION_TARGET_LOCAL_NED in 2 s", local.len());
    let d = &local[local.len() - 1];
    assert_eq!((d.x, d.y, d.z, d.yaw), (3.0, 4.0, -20.0, yaw));
    assert_eq!(d.type_mask.bits(), 0x09F8, "velocity, acceleration and yaw rate not given");
    let global = sim.count(|m| matches!(m, MavMessage::POSITION_TARGET_GLOBAL_INT(_)));
    assert!((19..=21).contains(&global), "{global} POSITION_TARGET_GLOBAL_INT in 2 s");
    // SET_MESSAGE_INTERVAL works for them as for other streams.
    let r = sim
        .command(MavCmd::MAV_CMD_SET_MESSAGE_INTERVAL, [85.0, 50_000.0, 0.0, 0.0, 0.0, 0.0, 0.0]);
    assert_eq!(r, Some(MavResult::MAV_RESULT_ACCEPTED));
    sim.out.clear();
    sim.stream(2.0, 20.0, move |_| Some(pos_yaw(3.0, 4.0, -20.0, yaw)));
    let n = sim.count(|m| matches!(m, MavMessage::POSITION_TARGET_LOCAL_NED(_)));
    assert!((39..=41).contains(&n), "{n} at 20 Hz in 2 s");
    // Out of Offboard they stop.
    let nan = f32::NAN;
    let hold = sim.command(MavCmd::MAV_CMD_DO_SET_MODE, [1.0, 4.0, 3.0, nan, nan, nan, nan]);
    assert_eq!(hold, Some(MavResult::MAV_RESULT_ACCEPTED));
    sim.out.clear();
    sim.wait(2.0);
    assert_eq!(sim.count(is_target), 0, "not after Offboard");
}

#[test]
fn setpoints_for_another_system_are_ignored_and_refusals_said_once() {
    let mut sim = Sim::airborne(&[]);
    let other = |_t: f64| {
        let mut m = pos_yaw(0.0, 0.0, -20.0, 0.0);
        if let MavMessage::SET_POSITION_TARGET_LOCAL_NED(d) = &mut m {
            d.target_system = 7;
        }
        Some(m)
    };
    sim.stream(2.0, 20.0, other);
    assert_eq!(sim.offboard_mode(), Some(MavResult::MAV_RESULT_DENIED), "not for us");
    // A force setpoint at 50 Hz for 3 s: refused, said once.
    let force =
        local(MavFrame::MAV_FRAME_LOCAL_NED, 0x0E3F, [0.0; 3], [0.0; 3], [1.0, 0.0, 0.0], 0.0, 0.0);
    sim.out.clear();
    sim.stream(3.0, 50.0, move |_| Some(force.clone()));
    let said: Vec<_> = sim.texts().into_iter().filter(|t| t.contains("force")).collect();
    assert_eq!(said.len(), 1, "{said:?}");
    assert_eq!(
        sim.offboard_mode(),
        Some(MavResult::MAV_RESULT_DENIED),
        "refused ones do not count"
    );
}
