//! The vehicle's own checks on a complete mission or fence upload, run by the world on the
//! mission service's `Commit` before it replaces the stored list (the protocol's checks on
//! frames and coordinates come first). A refusal leaves the stored list untouched and tells
//! the client why with MAV_MISSION_RESULT and a STATUSTEXT.

use crate::geo::GeoPoint;
use crate::geo::LocalFrame;
use crate::mission::item::{MissionItem, MissionKind};
use crate::mission::nav::NavPoint;
use crate::mission::store::MissionStore;
use crate::protocol::mission_protocol::Refusal;
use crate::vehicle::zones::zone_containing;
use mavlink::dialects::common::MavMissionResult;

/// Checks a complete upload of `kind` against the rest of the stored state: a mission
/// waypoint inside a no-flight zone of the stored fence (or outside its inclusion zones) is
/// refused. A fence upload is accepted; a mission it invalidates is refused at start.
///
/// # Errors
/// The refusal to send.
pub fn check(
    home: GeoPoint,
    store: &MissionStore,
    kind: MissionKind,
    items: &[MissionItem],
) -> Result<(), Refusal> {
    let fence = store.fence();
    if kind != MissionKind::Mission || fence.zones.is_empty() {
        return Ok(());
    }
    let frame = LocalFrame::new(home);
    for it in items.iter().filter(|i| i.has_position() && !(i.x == 0 && i.y == 0)) {
        let p = NavPoint {
            lat_deg: it.lat_deg(),
            lon_deg: it.lon_deg(),
            alt_rel_m: it.alt_rel_m(home.alt_amsl_m),
        };
        let (n, e) = frame.to_ne_m(p.lat_deg, p.lon_deg);
        if let Some(zone) =
            zone_containing(&frame, fence, nalgebra::Vector3::new(n, e, -p.alt_rel_m))
        {
            return Err(Refusal {
                result: MavMissionResult::MAV_MISSION_INVALID_PARAM5_X,
                text: format!("Item {} inside {zone}", it.seq),
            });
        }
    }
    Ok(())
}
