//! A vehicle [`Snapshot`] → MAVLink messages. Every field is set explicitly (the generated
//! `Default` is not zero for flag fields). All unit conversions go through `mav::units`.

use super::scheduler::Stream;
use crate::mav::MavId;
use crate::mav::units::{
    a_to_ca, deg_to_e7, m_to_mm, mps_to_cmps_i16, mps_to_cmps_u16, rad_to_cdeg_heading,
    rad_to_deg_heading_i16, v_to_mv,
};
use crate::time::SimTime;
use crate::vehicle::{FlightMode, LandedState, MissionState as VehMissionState, Snapshot};
use mavlink::dialects::common::*;

pub use crate::mav::statustext::{statustext, statustext_chunks};

/// Sensors reported present, enabled and healthy: gyro, accel, mag, baro, GPS, pre-arm check
/// (what MAVSDK's `health_all_ok` and `is_armable` need), plus battery.
pub const SENSORS_OK: u32 = 0x1000_002F | 0x0200_0000;

/// Firmware version reported in AUTOPILOT_VERSION: 1.15.0, type official (0xFF).
pub const FLIGHT_SW_VERSION: u32 = 0x010F_00FF;

/// The encoder for one stream.
pub fn encode(stream: Stream, v: &Snapshot<'_>, now: SimTime) -> MavMessage {
    match stream {
        Stream::Heartbeat => heartbeat(v),
        Stream::SysStatus => sys_status(v),
        Stream::ExtendedSysState => extended_sys_state(v),
        Stream::GpsRawInt => gps_raw_int(v, now),
        Stream::HomePosition => home_position(v, now),
        Stream::GlobalPositionInt => global_position_int(v, now),
        Stream::LocalPositionNed => local_position_ned(v, now),
        Stream::Attitude => attitude(v, now),
        Stream::AttitudeQuaternion => attitude_quaternion(v, now),
        Stream::VfrHud => vfr_hud(v),
        Stream::BatteryStatus => battery_status(v),
        Stream::MissionCurrent => mission_current(v),
        Stream::PositionTargetLocalNed => position_target_local_ned(v, now),
        Stream::PositionTargetGlobalInt => position_target_global_int(v, now),
    }
}

/// Whether `stream` has something to say now: POSITION_TARGET_* only while a position or
/// velocity target is flown in Offboard (as PX4); every other stream always.
pub fn active(stream: Stream, v: &Snapshot<'_>) -> bool {
    match stream {
        Stream::PositionTargetLocalNed | Stream::PositionTargetGlobalInt => {
            v.offboard_track().is_some()
        }
        _ => true,
    }
}

/// The offboard target's parts as f32 triples and the POSITION_TARGET_TYPEMASK of what it
/// does not give (everything ignored when no target is flown).
struct TargetParts {
    pos: [f32; 3],
    vel: [f32; 3],
    acc: [f32; 3],
    yaw: f32,
    yaw_rate: f32,
    mask: PositionTargetTypemask,
}

fn target_parts(v: &Snapshot<'_>) -> TargetParts {
    let t = v.offboard_track().unwrap_or_default();
    let f = |x: Option<nalgebra::Vector3<f64>>| x.map_or([0.0; 3], |x| x.map(|c| c as f32).into());
    let mut mask = PositionTargetTypemask::empty();
    let mut ignore = |given: bool, bits: u16| {
        if !given {
            mask |= PositionTargetTypemask::from_bits_truncate(bits);
        }
    };
    ignore(t.pos_ned_m.is_some(), 0x0007);
    ignore(t.vel_ned_mps.is_some(), 0x0038);
    ignore(t.acc_ned_mps2.is_some(), 0x01C0);
    ignore(t.yaw_rad.is_some(), 0x0400);
    ignore(t.yaw_rate_radps.is_some(), 0x0800);
    TargetParts {
        pos: f(t.pos_ned_m),
        vel: f(t.vel_ned_mps),
        acc: f(t.acc_ned_mps2),
        yaw: t.yaw_rad.unwrap_or(0.0) as f32,
        yaw_rate: t.yaw_rate_radps.unwrap_or(0.0) as f32,
        mask,
    }
}

/// POSITION_TARGET_LOCAL_NED: the offboard target in LOCAL_NED (home origin).
fn position_target_local_ned(v: &Snapshot<'_>, now: SimTime) -> MavMessage {
    let p = target_parts(v);
    MavMessage::POSITION_TARGET_LOCAL_NED(POSITION_TARGET_LOCAL_NED_DATA {
        time_boot_ms: now.time_boot_ms(),
        x: p.pos[0],
        y: p.pos[1],
        z: p.pos[2],
        vx: p.vel[0],
        vy: p.vel[1],
        vz: p.vel[2],
        afx: p.acc[0],
        afy: p.acc[1],
        afz: p.acc[2],
        yaw: p.yaw,
        yaw_rate: p.yaw_rate,
        type_mask: p.mask,
        coordinate_frame: MavFrame::MAV_FRAME_LOCAL_NED,
    })
}

/// POSITION_TARGET_GLOBAL_INT: the offboard target with its position as latitude, longitude
/// (degE7) and altitude above mean sea level (frame GLOBAL_INT).
#[expect(deprecated, reason = "PX4 reports POSITION_TARGET_GLOBAL_INT in MAV_FRAME_GLOBAL_INT")]
fn position_target_global_int(v: &Snapshot<'_>, now: SimTime) -> MavMessage {
    let p = target_parts(v);
    let pos = v.offboard_track().and_then(|t| t.pos_ned_m);
    let g = pos.map(|n| crate::geo::LocalFrame::new(v.home()).to_geo(n));
    MavMessage::POSITION_TARGET_GLOBAL_INT(POSITION_TARGET_GLOBAL_INT_DATA {
        time_boot_ms: now.time_boot_ms(),
        lat_int: g.map_or(0, |g| deg_to_e7(g.lat_deg)),
        lon_int: g.map_or(0, |g| deg_to_e7(g.lon_deg)),
        alt: g.map_or(0.0, |g| g.alt_amsl_m as f32),
        vx: p.vel[0],
        vy: p.vel[1],
        vz: p.vel[2],
        afx: p.acc[0],
        afy: p.acc[1],
        afz: p.acc[2],
        yaw: p.yaw,
        yaw_rate: p.yaw_rate,
        type_mask: p.mask,
        coordinate_frame: MavFrame::MAV_FRAME_GLOBAL_INT,
    })
}

/// HEARTBEAT with PX4 base/custom mode (checklist §9).
pub fn heartbeat(v: &Snapshot<'_>) -> MavMessage {
    let mut base = MavModeFlag::MAV_MODE_FLAG_CUSTOM_MODE_ENABLED
        | MavModeFlag::MAV_MODE_FLAG_AUTO_ENABLED
        | MavModeFlag::MAV_MODE_FLAG_GUIDED_ENABLED
        | MavModeFlag::MAV_MODE_FLAG_STABILIZE_ENABLED;
    if v.armed() {
        base |= MavModeFlag::MAV_MODE_FLAG_SAFETY_ARMED;
    }
    MavMessage::HEARTBEAT(HEARTBEAT_DATA {
        custom_mode: v.mode().px4_custom_mode(),
        mavtype: MavType::MAV_TYPE_HELICOPTER,
        autopilot: MavAutopilot::MAV_AUTOPILOT_PX4,
        base_mode: base,
        system_status: if v.armed() {
            MavState::MAV_STATE_ACTIVE
        } else {
            MavState::MAV_STATE_STANDBY
        },
        mavlink_version: 3,
    })
}

/// SYS_STATUS geofence bit (MAV_SYS_STATUS_GEOFENCE in common.xml): present and enabled while
/// a fence is stored; healthy always (the vehicle plans around its zones, nothing is breached),
/// so MAVProxy's fence module does not report a breach at connect.
pub const SENSOR_GEOFENCE: u32 = 0x0010_0000;

fn sys_status(v: &Snapshot<'_>) -> MavMessage {
    let sensors = MavSysStatusSensor::from_bits_truncate(SENSORS_OK);
    let fence = MavSysStatusSensor::from_bits_truncate(SENSOR_GEOFENCE);
    let used = if v.fence_stored() { sensors | fence } else { sensors };
    MavMessage::SYS_STATUS(SYS_STATUS_DATA {
        onboard_control_sensors_present: used,
        onboard_control_sensors_enabled: used,
        onboard_control_sensors_health: sensors | fence,
        load: 0,
        voltage_battery: v_to_mv(v.battery_voltage_v()),
        current_battery: a_to_ca(v.battery_current_a()),
        drop_rate_comm: 0,
        errors_comm: 0,
        errors_count1: 0,
        errors_count2: 0,
        errors_count3: 0,
        errors_count4: 0,
        battery_remaining: battery_pct(v),
        onboard_control_sensors_present_extended: MavSysStatusSensorExtended::empty(),
        onboard_control_sensors_enabled_extended: MavSysStatusSensorExtended::empty(),
        onboard_control_sensors_health_extended: MavSysStatusSensorExtended::empty(),
    })
}

fn battery_pct(v: &Snapshot<'_>) -> i8 {
    (v.battery_remaining_frac() * 100.0).round().clamp(0.0, 100.0) as i8
}

fn extended_sys_state(v: &Snapshot<'_>) -> MavMessage {
    MavMessage::EXTENDED_SYS_STATE(EXTENDED_SYS_STATE_DATA {
        vtol_state: MavVtolState::MAV_VTOL_STATE_UNDEFINED,
        landed_state: match v.landed() {
            LandedState::OnGround => MavLandedState::MAV_LANDED_STATE_ON_GROUND,
            LandedState::TakingOff => MavLandedState::MAV_LANDED_STATE_TAKEOFF,
            LandedState::InAir => MavLandedState::MAV_LANDED_STATE_IN_AIR,
            LandedState::Landing => MavLandedState::MAV_LANDED_STATE_LANDING,
        },
    })
}

fn geo_now(v: &Snapshot<'_>) -> crate::geo::GeoPoint {
    crate::geo::LocalFrame::new(v.home()).to_geo(v.pos_ned_m())
}

fn ground_speed_mps(v: &Snapshot<'_>) -> f64 {
    v.vel_ned_mps().x.hypot(v.vel_ned_mps().y)
}

fn gps_raw_int(v: &Snapshot<'_>, now: SimTime) -> MavMessage {
    let p = geo_now(v);
    let cog = v.vel_ned_mps().y.atan2(v.vel_ned_mps().x);
    MavMessage::GPS_RAW_INT(GPS_RAW_INT_DATA {
        time_usec: now.as_micros(),
        lat: deg_to_e7(p.lat_deg),
        lon: deg_to_e7(p.lon_deg),
        alt: m_to_mm(p.alt_amsl_m),
        eph: 80,
        epv: 120,
        vel: mps_to_cmps_u16(ground_speed_mps(v)),
        cog: if ground_speed_mps(v) > 0.2 { rad_to_cdeg_heading(cog) } else { u16::MAX },
        fix_type: GpsFixType::GPS_FIX_TYPE_3D_FIX,
        satellites_visible: 12,
        alt_ellipsoid: m_to_mm(p.alt_amsl_m),
        h_acc: 500,
        v_acc: 800,
        vel_acc: 200,
        hdg_acc: 0,
        yaw: 0,
    })
}

fn home_position(v: &Snapshot<'_>, now: SimTime) -> MavMessage {
    MavMessage::HOME_POSITION(HOME_POSITION_DATA {
        latitude: deg_to_e7(v.home().lat_deg),
        longitude: deg_to_e7(v.home().lon_deg),
        altitude: m_to_mm(v.home().alt_amsl_m),
        x: 0.0,
        y: 0.0,
        z: 0.0,
        q: [1.0, 0.0, 0.0, 0.0],
        approach_x: 0.0,
        approach_y: 0.0,
        approach_z: 0.0,
        time_usec: now.as_micros(),
    })
}

fn global_position_int(v: &Snapshot<'_>, now: SimTime) -> MavMessage {
    let p = geo_now(v);
    MavMessage::GLOBAL_POSITION_INT(GLOBAL_POSITION_INT_DATA {
        time_boot_ms: now.time_boot_ms(),
        lat: deg_to_e7(p.lat_deg),
        lon: deg_to_e7(p.lon_deg),
        alt: m_to_mm(p.alt_amsl_m),
        relative_alt: m_to_mm(v.alt_rel_m()),
        vx: mps_to_cmps_i16(v.vel_ned_mps().x),
        vy: mps_to_cmps_i16(v.vel_ned_mps().y),
        vz: mps_to_cmps_i16(v.vel_ned_mps().z),
        hdg: rad_to_cdeg_heading(v.yaw_rad()),
    })
}

fn local_position_ned(v: &Snapshot<'_>, now: SimTime) -> MavMessage {
    MavMessage::LOCAL_POSITION_NED(LOCAL_POSITION_NED_DATA {
        time_boot_ms: now.time_boot_ms(),
        x: v.pos_ned_m().x as f32,
        y: v.pos_ned_m().y as f32,
        z: v.pos_ned_m().z as f32,
        vx: v.vel_ned_mps().x as f32,
        vy: v.vel_ned_mps().y as f32,
        vz: v.vel_ned_mps().z as f32,
    })
}

fn attitude(v: &Snapshot<'_>, now: SimTime) -> MavMessage {
    let (roll, pitch, yaw) = v.att_frd_to_ned().euler_angles();
    MavMessage::ATTITUDE(ATTITUDE_DATA {
        time_boot_ms: now.time_boot_ms(),
        roll: roll as f32,
        pitch: pitch as f32,
        yaw: yaw as f32,
        rollspeed: v.rate_frd_radps().x as f32,
        pitchspeed: v.rate_frd_radps().y as f32,
        yawspeed: v.rate_frd_radps().z as f32,
    })
}

fn attitude_quaternion(v: &Snapshot<'_>, now: SimTime) -> MavMessage {
    let att = v.att_frd_to_ned();
    let q = att.quaternion();
    MavMessage::ATTITUDE_QUATERNION(ATTITUDE_QUATERNION_DATA {
        time_boot_ms: now.time_boot_ms(),
        q1: q.w as f32,
        q2: q.i as f32,
        q3: q.j as f32,
        q4: q.k as f32,
        rollspeed: v.rate_frd_radps().x as f32,
        pitchspeed: v.rate_frd_radps().y as f32,
        yawspeed: v.rate_frd_radps().z as f32,
        repr_offset_q: [0.0; 4],
    })
}

fn vfr_hud(v: &Snapshot<'_>) -> MavMessage {
    let p = geo_now(v);
    MavMessage::VFR_HUD(VFR_HUD_DATA {
        airspeed: ground_speed_mps(v) as f32,
        groundspeed: ground_speed_mps(v) as f32,
        alt: p.alt_amsl_m as f32,
        climb: (-v.vel_ned_mps().z) as f32,
        heading: rad_to_deg_heading_i16(v.yaw_rad()),
        throttle: (v.throttle_frac() * 100.0).round().clamp(0.0, 100.0) as u16,
    })
}

fn battery_status(v: &Snapshot<'_>) -> MavMessage {
    let mut voltages = [u16::MAX; 10];
    voltages[0] = v_to_mv(v.battery_voltage_v());
    MavMessage::BATTERY_STATUS(BATTERY_STATUS_DATA {
        current_consumed: v.battery_consumed_mah().round() as i32,
        energy_consumed: -1,
        temperature: i16::MAX,
        voltages,
        current_battery: a_to_ca(v.battery_current_a()),
        id: 0,
        battery_function: MavBatteryFunction::MAV_BATTERY_FUNCTION_ALL,
        mavtype: MavBatteryType::MAV_BATTERY_TYPE_LIPO,
        battery_remaining: battery_pct(v),
        time_remaining: 0,
        charge_state: MavBatteryChargeState::MAV_BATTERY_CHARGE_STATE_OK,
        voltages_ext: [0; 4],
        mode: MavBatteryMode::MAV_BATTERY_MODE_UNKNOWN,
        fault_bitmask: MavBatteryFault::empty(),
    })
}

/// MISSION_CURRENT with `mission_state` (MAVSDK's `is_mission_finished` reads it).
pub fn mission_current(v: &Snapshot<'_>) -> MavMessage {
    MavMessage::MISSION_CURRENT(MISSION_CURRENT_DATA {
        seq: v.mission_seq(),
        total: if v.mission_total() == 0 { u16::MAX } else { v.mission_total() },
        mission_state: match v.mission_state() {
            VehMissionState::NoMission => MissionState::MISSION_STATE_NO_MISSION,
            VehMissionState::NotStarted => MissionState::MISSION_STATE_NOT_STARTED,
            VehMissionState::Active => MissionState::MISSION_STATE_ACTIVE,
            VehMissionState::Paused => MissionState::MISSION_STATE_PAUSED,
            VehMissionState::Complete => MissionState::MISSION_STATE_COMPLETE,
        },
        mission_mode: u8::from(v.mode() == FlightMode::Mission),
        mission_id: 0,
        fence_id: 0,
        rally_points_id: 0,
    })
}

/// MISSION_ITEM_REACHED for `seq`.
pub fn mission_item_reached(seq: u16) -> MavMessage {
    MavMessage::MISSION_ITEM_REACHED(MISSION_ITEM_REACHED_DATA { seq })
}

/// AUTOPILOT_VERSION with the capabilities MAVSDK and QGroundControl need (§6, trap 1).
pub fn autopilot_version(own: MavId) -> MavMessage {
    let caps = MavProtocolCapability::MAV_PROTOCOL_CAPABILITY_MAVLINK2
        | MavProtocolCapability::MAV_PROTOCOL_CAPABILITY_MISSION_INT
        | MavProtocolCapability::MAV_PROTOCOL_CAPABILITY_COMMAND_INT
        | MavProtocolCapability::MAV_PROTOCOL_CAPABILITY_MISSION_FENCE
        | MavProtocolCapability::MAV_PROTOCOL_CAPABILITY_PARAM_ENCODE_BYTEWISE
        | MavProtocolCapability::MAV_PROTOCOL_CAPABILITY_MISSION_FLOAT;
    let mut custom = [0u8; 8];
    custom[..7].copy_from_slice(b"hexplt0");
    MavMessage::AUTOPILOT_VERSION(AUTOPILOT_VERSION_DATA {
        capabilities: caps,
        uid: 0x4845_5850_0000_0000 | u64::from(own.system_id),
        flight_sw_version: FLIGHT_SW_VERSION,
        middleware_sw_version: 0,
        os_sw_version: 0,
        board_version: 0,
        vendor_id: 0,
        product_id: 0,
        flight_custom_version: custom,
        middleware_custom_version: [0; 8],
        os_custom_version: [0; 8],
        uid2: [0; 18],
    })
}

/// PROTOCOL_VERSION: MAVLink 2 (QGroundControl 4.x needs max_version ≥ 200 for fences, so we
/// keep answering it although common.xml deprecated the message in 2025-11).
#[expect(deprecated, reason = "QGroundControl 4.x still requests PROTOCOL_VERSION")]
pub fn protocol_version() -> MavMessage {
    MavMessage::PROTOCOL_VERSION(PROTOCOL_VERSION_DATA {
        version: 200,
        min_version: 100,
        max_version: 200,
        spec_version_hash: [0; 8],
        library_version_hash: [0; 8],
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geo::GeoPoint;
    use crate::mission::store::MissionStore;
    use crate::params::ParamStore;
    use crate::time::SimDuration;
    use crate::vehicle::config::VehicleConfig;
    use crate::vehicle::{LOGIC_TICK, Vehicle};

    const HOME: GeoPoint = GeoPoint { lat_deg: 58.39, lon_deg: 15.57, alt_amsl_m: 90.0 };

    fn vehicle() -> Vehicle {
        let params = ParamStore::from_embedded().expect("embedded parameters");
        Vehicle::new(VehicleConfig::from_params(&params), HOME)
    }

    #[test]
    fn heartbeat_is_px4_helicopter_and_tracks_arming() {
        let missions = MissionStore::new();
        let mut v = vehicle();
        v.set_mode(FlightMode::Mission, &missions, SimTime::ZERO).expect("mode");
        let MavMessage::HEARTBEAT(h) = heartbeat(&v.snapshot(&missions)) else {
            panic!("not a heartbeat")
        };
        assert_eq!(h.autopilot, MavAutopilot::MAV_AUTOPILOT_PX4);
        assert_eq!(h.mavtype, MavType::MAV_TYPE_HELICOPTER);
        assert_eq!(h.custom_mode, 67_371_008);
        assert!(!h.base_mode.contains(MavModeFlag::MAV_MODE_FLAG_SAFETY_ARMED));
        assert_eq!(h.system_status, MavState::MAV_STATE_STANDBY);
        v.set_mode(FlightMode::Hold, &missions, SimTime::ZERO).expect("hold");
        v.arm(false, &missions, SimTime::ZERO).expect("arm");
        let MavMessage::HEARTBEAT(h) = heartbeat(&v.snapshot(&missions)) else {
            panic!("not a heartbeat")
        };
        assert!(h.base_mode.contains(MavModeFlag::MAV_MODE_FLAG_SAFETY_ARMED));
        assert_eq!(h.system_status, MavState::MAV_STATE_ACTIVE);
    }

    #[test]
    fn global_position_follows_the_vehicle() {
        let missions = MissionStore::new();
        let mut v = vehicle();
        v.takeoff(Some(HOME.alt_amsl_m + 50.0), &missions, SimTime::ZERO).expect("takeoff");
        v.arm(false, &missions, SimTime::ZERO).expect("arm");
        let mut t = SimTime::ZERO;
        while t < SimTime::ZERO + SimDuration::from_secs(20) {
            t += LOGIC_TICK;
            v.tick(t, &missions);
        }
        let snap = v.snapshot(&missions);
        let MavMessage::GLOBAL_POSITION_INT(g) = encode(Stream::GlobalPositionInt, &snap, t) else {
            panic!("wrong message")
        };
        assert!(snap.alt_rel_m() > 10.0, "climbing: {} m", snap.alt_rel_m());
        assert_eq!(g.relative_alt, m_to_mm(snap.alt_rel_m()));
        assert!((g.alt - m_to_mm(HOME.alt_amsl_m + snap.alt_rel_m())).abs() <= 1, "{}", g.alt);
        assert!((g.lat - 583_900_000).abs() < 2_000, "{}", g.lat);
        assert_eq!(g.vz, mps_to_cmps_i16(snap.vel_ned_mps().z));
        assert_eq!(g.time_boot_ms, 20_000);
    }
}
