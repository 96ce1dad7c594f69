//! `QGC WPL 110` text files (`.waypoints`): a header line, then one item per line with 12
//! tab- or space-separated fields `INDEX CURRENT FRAME COMMAND P1 P2 P3 P4 LAT LON ALT
//! AUTOCONTINUE`. Following ArduPilot, the first item (index 0) is **home**, its altitude read as
//! AMSL whatever its frame says; the remaining items are the mission, renumbered from seq 0.
//! `nan` fields stay NaN (a NaN altitude is refused as it is over MAVLink).

use super::plan_json::make_item;
use super::{MissionFile, MissionFileError, MissionFormat, Origin, check_home};
use crate::geo::GeoPoint;
use crate::mission::fence::Fence;
use crate::mission::item::{MissionItem, MissionKind};

struct Line {
    frame: u8,
    command: u16,
    params: [f64; 7],
    autocontinue: bool,
}

fn parse_line(text: &str, line_no: usize) -> Result<Line, MissionFileError> {
    let bad = |why: String| MissionFileError::WplLine { line: line_no, why };
    let fields: Vec<&str> = text.split_whitespace().collect();
    if fields.len() != 12 {
        return Err(bad(format!("expected 12 fields, found {}", fields.len())));
    }
    let int = |i: usize| -> Result<u64, MissionFileError> {
        fields[i]
            .parse::<f64>()
            .ok()
            .filter(|v| v.is_finite() && *v >= 0.0 && v.fract() == 0.0)
            .map(|v| v as u64)
            .ok_or_else(|| bad(format!("field {} ({:?}) is not a whole number", i + 1, fields[i])))
    };
    let frame = u8::try_from(int(2)?).map_err(|_| bad("frame out of range".into()))?;
    let command = u16::try_from(int(3)?).map_err(|_| bad("command out of range".into()))?;
    let mut params = [0.0; 7];
    for (k, p) in params.iter_mut().enumerate() {
        *p = fields[4 + k]
            .parse::<f64>()
            .map_err(|_| bad(format!("param {} ({:?}) is not a number", k + 1, fields[4 + k])))?;
    }
    Ok(Line { frame, command, params, autocontinue: int(11)? != 0 })
}

/// Parses `.waypoints` text.
pub(super) fn parse(text: &str) -> Result<MissionFile, MissionFileError> {
    let mut home = None;
    let mut items: Vec<MissionItem> = Vec::new();
    let mut origins = Vec::new();
    for (i, raw) in text.lines().enumerate().skip(1) {
        if raw.trim().is_empty() {
            continue;
        }
        let line = parse_line(raw, i + 1)?;
        if home.is_none() {
            let p = line.params;
            home = Some(check_home(GeoPoint { lat_deg: p[4], lon_deg: p[5], alt_amsl_m: p[6] })?);
            continue;
        }
        let seq = u16::try_from(items.len())
            .map_err(|_| MissionFileError::WplLine { line: i + 1, why: "too many items".into() })?;
        let kind = MissionKind::Mission;
        items.push(make_item(seq, line.frame, line.command, line.autocontinue, &line.params, kind));
        origins.push(Origin { file_index: i + 1, complex: None });
    }
    let home = home.ok_or(MissionFileError::NoHome)?;
    Ok(MissionFile {
        items,
        fence_items: Vec::new(),
        fence: Fence::default(),
        rally_items: Vec::new(),
        home,
        home_alt_given: true,
        origins,
        format: MissionFormat::Wpl110,
    })
}
