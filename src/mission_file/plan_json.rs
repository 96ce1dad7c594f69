//! QGroundControl `.plan` JSON: `mission.items` (SimpleItem: command, frame, `params[7]`,
//! autoContinue; ComplexItem: the SimpleItems QGroundControl stores in
//! `TransectStyleComplexItem.Items`, as it uploads them), `mission.plannedHomePosition`
//! `[lat, lon, alt AMSL]`, `geoFence` (`polygons[].polygon` `[[lat, lon], ...]` with
//! `inclusion`, `circles[].circle` `{center, radius}` with `inclusion`) and `rallyPoints`
//! (`points[]` `[lat, lon, alt above home]`).
//!
//! `null` (QGroundControl's NaN) stays NaN in params 1–4 and the altitude, so the file gets the
//! answer an upload of the same item gets (a NaN altitude is refused); a null latitude or
//! longitude becomes 0 (MISSION_ITEM_INT cannot carry NaN; 0,0 means "here" or is refused). A
//! null home altitude is reported as [`MissionFile::home_alt_given`] `false` and read as 0 m
//! AMSL.

use super::{MissionFile, MissionFileError, MissionFormat, Origin, check_home, deg_e7};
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
    let (home, home_alt_given) = parse_home(mission)?;
    let (items, origins) = parse_items(mission)?;
    let fence_items = match root.get("geoFence") {
        Some(g) => parse_fence(g)?,
        None => Vec::new(),
    };
    let fence = Fence::from_items(&fence_items)?;
    let rally_items = match root.get("rallyPoints") {
        Some(r) => parse_rally(r)?,
        None => Vec::new(),
    };
    Ok(MissionFile {
        items,
        fence_items,
        fence,
        rally_items,
        home,
        home_alt_given,
        origins,
        format: MissionFormat::QgcPlan,
    })
}

fn parse_home(mission: &Value) -> Result<(GeoPoint, bool), MissionFileError> {
    let h = mission
        .get("plannedHomePosition")
        .and_then(Value::as_array)
        .filter(|a| a.len() >= 3)
        .ok_or_else(|| field_err("mission.plannedHomePosition", "expected [lat, lon, alt]"))?;
    let given = !h[2].is_null();
    let alt_amsl_m = if given { num(&h[2]) } else { 0.0 };
    let home = check_home(GeoPoint { lat_deg: num(&h[0]), lon_deg: num(&h[1]), alt_amsl_m })?;
    Ok((home, given))
}

/// The mission items and, for each, the index of the file item it came from.
fn parse_items(mission: &Value) -> Result<(Vec<MissionItem>, Vec<Origin>), MissionFileError> {
    let list = mission
        .get("items")
        .and_then(Value::as_array)
        .ok_or_else(|| field_err("mission.items", "expected an array"))?;
    let mut out = Vec::with_capacity(list.len());
    let mut origins = Vec::with_capacity(list.len());
    for (index, it) in list.iter().enumerate() {
        let kind = it.get("type").and_then(Value::as_str).unwrap_or("SimpleItem");
        let (simple, complex): (Vec<&Value>, Option<String>) = if kind == "ComplexItem" {
            let (stored, kind) = complex_items(it, index)?;
            (stored, Some(kind))
        } else {
            (vec![it], None)
        };
        for (k, s) in simple.into_iter().enumerate() {
            let seq = u16::try_from(out.len())
                .map_err(|_| field_err("mission.items", "more than 65535 items"))?;
            let field = match &complex {
                Some(_) => format!("mission.items[{index}].TransectStyleComplexItem.Items[{k}]"),
                None => format!("mission.items[{index}]"),
            };
            out.push(simple_item(s, &field, seq)?);
            origins.push(Origin { file_index: index, complex: complex.clone() });
        }
    }
    Ok((out, origins))
}

/// The SimpleItems QGroundControl stored for a Survey or CorridorScan (what it uploads).
fn complex_items(it: &Value, index: usize) -> Result<(Vec<&Value>, String), MissionFileError> {
    let kind = it.get("complexItemType").and_then(Value::as_str).unwrap_or("unknown");
    let transect = it.get("TransectStyleComplexItem");
    let stored = transect.and_then(|t| t.get("Items").or_else(|| t.get("items")));
    match stored.and_then(Value::as_array) {
        Some(list) if !list.is_empty() => Ok((list.iter().collect(), kind.to_string())),
        _ => Err(MissionFileError::ComplexItem { index, kind: kind.to_string() }),
    }
}

fn simple_item(it: &Value, field: &str, seq: u16) -> Result<MissionItem, MissionFileError> {
    let name = |f: &str| format!("{field}.{f}");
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
        z: p[6] as f32,
        kind,
    }
}

/// x/y: MISSION_ITEM_INT has no NaN; an unset coordinate is 0.
fn nan0(v: f64) -> f64 {
    if v.is_finite() { v } else { 0.0 }
}

fn parse_rally(r: &Value) -> Result<Vec<MissionItem>, MissionFileError> {
    let points = r.get("points").and_then(Value::as_array).map_or(&[][..], Vec::as_slice);
    let mut out = Vec::with_capacity(points.len());
    for (i, p) in points.iter().enumerate() {
        let field = format!("rallyPoints.points[{i}]");
        let a = p
            .as_array()
            .filter(|a| a.len() >= 3)
            .ok_or_else(|| field_err(&field, "expected [lat, lon, alt above home]"))?;
        let seq = u16::try_from(i).map_err(|_| field_err(&field, "more than 65535 points"))?;
        let params = [0.0, 0.0, 0.0, 0.0, num(&a[0]), num(&a[1]), num(&a[2])];
        let kind = MissionKind::Rally;
        out.push(make_item(seq, frame::GLOBAL_RELATIVE_ALT, cmd::RALLY_POINT, true, &params, kind));
    }
    Ok(out)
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
