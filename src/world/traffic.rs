//! ADSB_VEHICLE → a traffic report in the vehicle's local frame (units from `mav::units`).
//! A report without valid coordinates, or with coordinates out of range, is dropped: the
//! message has no answer, and a STATUSTEXT per bad report would flood every link.

use super::World;
use crate::geo::{GeoPoint, LocalFrame};
use crate::mav::units::{cdeg_to_rad, cmps_to_mps, e7_to_deg, latlon_e7_in_range, mm_to_m};
use crate::time::SimTime;
use crate::vehicle::traffic::TrafficReport;
use mavlink::dialects::common::{ADSB_VEHICLE_DATA, AdsbFlags};
use nalgebra::Vector3;

/// The report `d` describes, in `frame`; `None` without usable coordinates.
pub fn traffic_report(d: &ADSB_VEHICLE_DATA, frame: &LocalFrame) -> Option<TrafficReport> {
    if !d.flags.contains(AdsbFlags::ADSB_FLAGS_VALID_COORDS) || !latlon_e7_in_range(d.lat, d.lon) {
        return None;
    }
    let alt_known = d.flags.contains(AdsbFlags::ADSB_FLAGS_VALID_ALTITUDE);
    let home = frame.origin();
    let alt_amsl_m = if alt_known { mm_to_m(d.altitude) } else { home.alt_amsl_m };
    let p = GeoPoint { lat_deg: e7_to_deg(d.lat), lon_deg: e7_to_deg(d.lon), alt_amsl_m };
    let moving = d.flags.contains(AdsbFlags::ADSB_FLAGS_VALID_HEADING)
        && d.flags.contains(AdsbFlags::ADSB_FLAGS_VALID_VELOCITY);
    let vel_ned_mps = if moving {
        let (h, v) = (cdeg_to_rad(d.heading), cmps_to_mps(f64::from(d.hor_velocity)));
        // ver_velocity is positive up; a climb rate is only trusted with a known altitude.
        let vz = if alt_known { -cmps_to_mps(f64::from(d.ver_velocity)) } else { 0.0 };
        Vector3::new(v * h.cos(), v * h.sin(), vz)
    } else {
        Vector3::zeros()
    };
    let callsign = d.callsign.to_str().unwrap_or("").trim_end_matches(['\0', ' ']).to_string();
    Some(TrafficReport {
        icao: d.ICAO_address,
        callsign,
        pos_ned_m: frame.to_ned_m(p),
        alt_known,
        vel_ned_mps,
    })
}

impl World {
    /// An ADSB_VEHICLE from any link: the vehicle tracks the target.
    pub(super) fn handle_adsb(&mut self, d: &ADSB_VEHICLE_DATA, now: SimTime) {
        let frame = LocalFrame::new(self.vehicle.home());
        match traffic_report(d, &frame) {
            Some(r) => self.vehicle.traffic_report(r, now),
            None => {
                tracing::debug!("ADSB_VEHICLE {} dropped: no valid coordinates", d.ICAO_address)
            }
        }
    }
}
