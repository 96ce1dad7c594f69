//! Where the vehicle may be: the no-flight zone (or the outside of every inclusion zone) a
//! point lies in, for pre-arm checks, upload checks and flight reports.

use crate::geo::LocalFrame;
use crate::mission::fence::Fence;
use crate::planner::zones::ZoneNe;

/// The label of the first no-flight zone containing `p` (NED, m), or of the inclusion zones if
/// `p` is outside all of them.
pub fn zone_containing(
    frame: &LocalFrame,
    fence: &Fence,
    p: nalgebra::Vector3<f64>,
) -> Option<String> {
    zone_containing_in(&ZoneNe::from_fence(fence, frame), p)
}

/// [`zone_containing`] over zones already in the local frame (a check every tick keeps them).
pub fn zone_containing_in(zones: &[ZoneNe], p: nalgebra::Vector3<f64>) -> Option<String> {
    let ne = (p.x, p.y);
    let alt = -p.z;
    let in_band = |z: &ZoneNe| z.alt_band_rel_m.is_none_or(|(lo, hi)| alt >= lo && alt <= hi);
    if let Some(z) =
        zones.iter().find(|z| !z.inclusion && in_band(z) && z.signed_distance_m(ne) < 0.0)
    {
        return Some(z.label.clone());
    }
    let mut inclusions = zones.iter().filter(|z| z.inclusion).peekable();
    if inclusions.peek().is_some() && !inclusions.any(|z| z.signed_distance_m(ne) <= 0.0) {
        return Some("no inclusion zone (outside the allowed area)".into());
    }
    None
}

/// The stored fence's zones in the local frame, rebuilt only when the fence changes (checks
/// that run every tick would otherwise rebuild them, labels and all, each time).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct FenceZones {
    /// The fence version and zone count the zones are for.
    key: Option<(u32, usize)>,
    zones: Vec<ZoneNe>,
}

impl FenceZones {
    /// The zones of `missions`' fence in `frame`.
    pub fn get(
        &mut self,
        missions: &crate::mission::store::MissionStore,
        frame: &LocalFrame,
    ) -> &[ZoneNe] {
        let fence = missions.fence();
        let key = (missions.version(crate::mission::item::MissionKind::Fence), fence.zones.len());
        if self.key != Some(key) {
            self.zones = ZoneNe::from_fence(fence, frame);
            self.key = Some(key);
        }
        &self.zones
    }
}
