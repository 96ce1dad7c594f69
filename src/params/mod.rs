//! Parameters: metadata from `params/*.toml` (embedded in the binary), the value store,
//! QGroundControl `.params` files, the generated `params/default.params` and `docs/params.md`,
//! and persistence of changed values in the state directory.
//!
//! The MAVLink side (PARAM_REQUEST_LIST / READ / SET → PARAM_VALUE) is
//! [`crate::protocol::param_protocol`].
//!
//! Startup order for the runtime: [`ParamStore::from_embedded`] (defaults) →
//! [`ParamStore::load_params_file`] (`--params`, strict) → [`ParamStore::commit_baseline`] →
//! [`ParamStore::load_overrides`] (state dir, lenient). After every accepted PARAM_SET:
//! [`ParamStore::save_overrides`].

mod file;
mod meta;
mod overrides;
mod render;
mod store;

pub use file::{ParamFileError, ParamLoadError, render_params_file};
pub use meta::{Apply, MAX_NAME_LEN, MetaError, ParamMeta, ParamType, parse_groups};
pub use overrides::{OVERRIDES_FILE, overrides_path};
pub use render::{BLESS_COMMAND, format_number};
pub use store::{ParamError, ParamStore, ParamValue, check, default_value};

/// Every parameter group embedded in the binary: `(group, TOML text)`. One line per
/// `params/<group>.toml`; a test fails if a file on disk is missing here.
pub const GROUPS: &[(&str, &str)] = &[
    ("vehicle", include_str!("../../params/vehicle.toml")),
    ("planner", include_str!("../../params/planner.toml")),
    ("airframe", include_str!("../../params/airframe.toml")),
    ("control", include_str!("../../params/control.toml")),
    ("sim", include_str!("../../params/sim.toml")),
    ("failsafe", include_str!("../../params/failsafe.toml")),
    ("failure", include_str!("../../params/failure.toml")),
    ("traffic", include_str!("../../params/traffic.toml")),
    ("manual", include_str!("../../params/manual.toml")),
    ("battery", include_str!("../../params/battery.toml")),
];

/// All embedded parameter metadata, validated, sorted by name (the `param_index` order).
///
/// # Errors
/// A group file that does not parse or validate.
pub fn metadata() -> Result<Vec<ParamMeta>, MetaError> {
    parse_groups(GROUPS)
}

const EMBEDDED_VALID: &str = "embedded params/*.toml validate (tests/it/params_meta.rs checks it)";

/// `params/default.params` as generated from the embedded metadata.
pub fn render_default_params() -> String {
    render::render_default_params(&metadata().expect(EMBEDDED_VALID))
}

/// `docs/params.md` as generated from the embedded metadata.
pub fn render_markdown() -> String {
    render::render_markdown(&metadata().expect(EMBEDDED_VALID))
}
