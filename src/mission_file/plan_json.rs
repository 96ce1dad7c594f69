//! QGroundControl `.plan` JSON: `mission.items` (SimpleItem: command, frame, `params[7]`,
//! autoContinue), `mission.plannedHomePosition` `[lat, lon, alt AMSL]`, and `geoFence`
//! (`polygons[].polygon` `[[lat, lon], ...]` with `inclusion`, `circles[].circle` `{center,
//! radius}` with `inclusion`). `null` params (QGroundControl's NaN) become NaN.

use super::{MissionFile, MissionFileError, MissionFormat, check_home, deg_e7};
use crate::geo::GeoPoint;
use crate::mission::fence::Fence;
use crate::mission::item::{MissionItem, MissionKind, cmd, frame};
use serde_json::Value;

fn field_err(field: &str, why: &str) -> MissionFileError {
    MissionFileError::Field { field: field.to_string(), why: why.to_string() }
}

fn num(v: &Value) -> f64 {
    v.as_f64().unwrap_or(f64::NAN)
}

/// Parses `.plan` JSON text.
pub(super) fn parse(text: &str) -> Result<MissionFile, MissionFileError> {
    let root: Value =
        serde_json::from_str(text).map_err(|e| MissionFileError::Json(e.to_string()))?;
    if root.get("fileType").and_then(Value::as_str).is_some_and(|t| t != "Plan") {
        return Err(field_err("fileType", "must be \"Plan\""));
    }
    let mission = root.get("mission").ok_or_else(|| field_err("mission", "missing"))?;
    let home = parse_home(mission)?;
    let items = parse_items(mission)?;
    let fence_items = match root.get("geoFence") {
        Some(g) => parse_fence(g)?,
        None => Vec::new(),
    };
    let fence = Fence::from_items(&fence_items)?;
    Ok(MissionFile { items, fence_items, fence, home, format: MissionFormat::QgcPlan })
}

fn parse_home(mission: &Value) -> Result<GeoPoint, MissionFileError> {
    let h = mission
        .get("plannedHomePosition")
        .and_then(Value::as_array)
        .filter(|a| a.len() >= 3)
        .ok_or_else(|| field_err("mission.plannedHomePosition", "expected [lat, lon, alt]"))?;
    check_home(GeoPoint { lat_deg: num(&h[0]), lon_deg: num(&h[1]), alt_amsl_m: num(&h[2]) })
}

fn parse_items(mission: &Value) -> Result<Vec<MissionItem>, MissionFileError> {
    let list = mission
        .get("items")
        .and_then(Value::as_array)
        .ok_or_else(|| field_err("mission.items", "expected an array"))?;
    let mut out = Vec::with_capacity(list.len());
    for (index, it) in list.iter().enumerate() {
        let kind = it.get("type").and_then(Value::as_str).unwrap_or("SimpleItem");
        if kind == "ComplexItem" {
            let kind = it.get("complexItemType").and_then(Value::as_str).unwrap_or("unknown");
            return Err(MissionFileError::ComplexItem { index, kind: kind.to_string() });
        }
        let seq = u16::try_from(out.len())
            .map_err(|_| field_err("mission.items", "more than 65535 items"))?;
        out.push(simple_item(it, index, seq)?);
    }
    Ok(out)
}

fn simple_item(it: &Value, index: usize, seq: u16) -> Result<MissionItem, MissionFileError> {
    let name = |f: &str| format!("mission.items[{index}].{f}");
    let command = it
        .get("command")
        .and_then(Value::as_u64)
        .and_then(|c| u16::try_from(c).ok())
        .ok_or_else(|| field_err(&name("command"), "expected a MAV_CMD number"))?;
    let frame_no = it
        .get("frame")
        .and_then(Value::as_u64)
        .and_then(|c| u8::try_from(c).ok())
        .ok_or_else(|| field_err(&name("frame"), "expected a MAV_FRAME number"))?;
    let params = it
        .get("params")
        .and_then(Value::as_array)
        .filter(|p| p.len() == 7)
        .ok_or_else(|| field_err(&name("params"), "expected 7 numbers or nulls"))?;
    let p: Vec<f64> = params.iter().map(num).collect();
    let autocontinue = it.get("autoContinue").and_then(Value::as_bool).unwrap_or(true);
    Ok(make_item(seq, frame_no, command, autocontinue, &p, MissionKind::Mission))
}

/// Builds an item from `params[7]`; x/y are degE7 for global frames, else integer params.
pub(super) fn make_item(
    seq: u16,
    frame_no: u8,
    command: u16,
    autocontinue: bool,
    p: &[f64],
    kind: MissionKind,
) -> MissionItem {
    let (x, y) = if frame::is_global(frame_no) {
        (deg_e7(nan0(p[4])), deg_e7(nan0(p[5])))
    } else {
        (nan0(p[4]) as i32, nan0(p[5]) as i32)
    };
    MissionItem {
        seq,
        frame: frame_no,
        command,
        current: seq == 0,
        autocontinue,
        param1: p[0] as f32,
        param2: p[1] as f32,
        param3: p[2] as f32,
        param4: p[3] as f32,
        x,
        y,
        z: nan0(p[6]) as f32,
        kind,
    }
}

fn nan0(v: f64) -> f64 {
    if v.is_finite() { v } else { 0.0 }
}

fn fence_item(
    field: &str,
    seq: usize,
    (command, p1): (u16, f64),
    lat: f64,
    lon: f64,
) -> Result<MissionItem, MissionFileError> {
    if !(lat.is_finite() && lon.is_finite() && lat.abs() <= 90.0 && lon.abs() <= 180.0) {
        return Err(field_err(field, &format!("coordinate ({lat}, {lon}) is not a WGS84 lat/lon")));
    }
    let p = [p1, 0.0, 0.0, 0.0, lat, lon, 0.0];
    let seq = u16::try_from(seq).unwrap_or(u16::MAX);
    Ok(make_item(seq, frame::GLOBAL, command, true, &p, MissionKind::Fence))
}

fn parse_fence(g: &Value) -> Result<Vec<MissionItem>, MissionFileError> {
    let mut out = Vec::new();
    let polygons = g.get("polygons").and_then(Value::as_array).map_or(&[][..], Vec::as_slice);
    for (i, poly) in polygons.iter().enumerate() {
        let field = format!("geoFence.polygons[{i}]");
        let pts = poly
            .get("polygon")
            .and_then(Value::as_array)
            .ok_or_else(|| field_err(&field, "expected polygon: [[lat, lon], ...]"))?;
        let inclusion = poly.get("inclusion").and_then(Value::as_bool).unwrap_or(true);
        let command =
            if inclusion { cmd::FENCE_POLYGON_INCLUSION } else { cmd::FENCE_POLYGON_EXCLUSION };
        for v in pts {
            let ll = v
                .as_array()
                .filter(|a| a.len() >= 2)
                .ok_or_else(|| field_err(&field, "vertex must be [lat, lon]"))?;
            let n = pts.len() as f64;
            out.push(fence_item(&field, out.len(), (command, n), num(&ll[0]), num(&ll[1]))?);
        }
    }
    let circles = g.get("circles").and_then(Value::as_array).map_or(&[][..], Vec::as_slice);
    for (i, c) in circles.iter().enumerate() {
        let field = format!("geoFence.circles[{i}]");
        let circle = c.get("circle").ok_or_else(|| field_err(&field, "missing circle"))?;
        let centre = circle
            .get("center")
            .and_then(Value::as_array)
            .filter(|a| a.len() >= 2)
            .ok_or_else(|| field_err(&field, "circle.center must be [lat, lon]"))?;
        let radius = circle.get("radius").map_or(f64::NAN, num);
        let inclusion = c.get("inclusion").and_then(Value::as_bool).unwrap_or(true);
        let command =
            if inclusion { cmd::FENCE_CIRCLE_INCLUSION } else { cmd::FENCE_CIRCLE_EXCLUSION };
        let (lat, lon) = (num(&centre[0]), num(&centre[1]));
        out.push(fence_item(&field, out.len(), (command, radius), lat, lon)?);
    }
    Ok(out)
}
