//! The MAVLink parameter service as a sans-IO state machine: list, read, set, refusals,
//! byte-wise INT32 encoding, addressing, and a property test over random PARAM_SETs.

use hexpilot::params::{ParamStore, ParamValue};
use hexpilot::protocol::MavId;
use hexpilot::protocol::param_protocol::{
    ParamOutput, ParamService, decode_value, encode_value, param_id_str,
};
use hexpilot::time::SimTime;
use mavlink::dialects::common::{
    MavMessage, MavParamError, MavParamType, PARAM_REQUEST_LIST_DATA, PARAM_REQUEST_READ_DATA,
    PARAM_SET_DATA, PARAM_VALUE_DATA,
};
use proptest::prelude::*;

const OWN: MavId = MavId { system_id: 1, component_id: 1 };
const GCS: MavId = MavId { system_id: 255, component_id: 190 };

fn setup() -> (ParamService, ParamStore) {
    (ParamService::new(OWN), ParamStore::from_embedded().expect("embedded metadata"))
}

fn list(ts: u8, tc: u8) -> MavMessage {
    MavMessage::PARAM_REQUEST_LIST(PARAM_REQUEST_LIST_DATA {
        target_system: ts,
        target_component: tc,
    })
}

fn read(name: &str, index: i16) -> MavMessage {
    MavMessage::PARAM_REQUEST_READ(PARAM_REQUEST_READ_DATA {
        param_index: index,
        target_system: 1,
        target_component: 1,
        param_id: name.into(),
    })
}

fn set_msg(name: &str, value: f32, ty: MavParamType) -> MavMessage {
    MavMessage::PARAM_SET(PARAM_SET_DATA {
        param_value: value,
        target_system: 1,
        target_component: 1,
        param_id: name.into(),
        param_type: ty,
    })
}

fn values(out: &ParamOutput) -> Vec<PARAM_VALUE_DATA> {
    out.replies
        .iter()
        .filter_map(|(to, m)| {
            assert_eq!(*to, GCS, "replies go to the requester");
            match m {
                MavMessage::PARAM_VALUE(d) => Some(d.clone()),
                _ => None,
            }
        })
        .collect()
}

fn errors(out: &ParamOutput) -> Vec<MavParamError> {
    out.replies
        .iter()
        .filter_map(|(_, m)| match m {
            MavMessage::PARAM_ERROR(d) => {
                assert_eq!((d.target_system, d.target_component), (255, 190));
                Some(d.error)
            }
            _ => None,
        })
        .collect()
}

fn statustexts(out: &ParamOutput) -> Vec<String> {
    out.notices.iter().map(|n| n.text.clone()).collect()
}

fn name(d: &PARAM_VALUE_DATA) -> String {
    param_id_str(&d.param_id[..]).expect("utf-8").to_string()
}

#[test]
fn request_list_sends_every_index_once_with_constant_count() {
    let (mut svc, mut store) = setup();
    for (ts, tc) in [(1, 1), (1, 0), (0, 0)] {
        let out = svc.handle(SimTime(0), GCS, &list(ts, tc), &mut store);
        let vals = values(&out);
        assert_eq!(vals.len(), store.len());
        for (i, v) in vals.iter().enumerate() {
            assert_eq!(v.param_index as usize, i);
            assert_eq!(v.param_count as usize, store.len());
            assert_eq!(store.index_of(&name(v)), Some(i));
        }
    }
}

#[test]
fn messages_for_other_systems_or_components_are_ignored() {
    let (mut svc, mut store) = setup();
    assert!(svc.handle(SimTime(0), GCS, &list(2, 1), &mut store).replies.is_empty());
    assert!(svc.handle(SimTime(0), GCS, &list(1, 100), &mut store).replies.is_empty());
    let mut other = set_msg("MIS_TAKEOFF_ALT", 7.0, MavParamType::MAV_PARAM_TYPE_REAL32);
    if let MavMessage::PARAM_SET(d) = &mut other {
        d.target_system = 3;
    }
    assert!(svc.handle(SimTime(0), GCS, &other, &mut store).replies.is_empty());
    assert_eq!(store.get_f64("MIS_TAKEOFF_ALT"), Some(10.0));
}

#[test]
fn read_by_name_and_by_index_reply_with_the_real_index() {
    let (mut svc, mut store) = setup();
    let idx = store.index_of("RTL_RETURN_ALT").expect("defined");
    let by_name = values(&svc.handle(SimTime(0), GCS, &read("RTL_RETURN_ALT", -1), &mut store));
    assert_eq!(by_name.len(), 1);
    assert_eq!((by_name[0].param_index as usize, by_name[0].param_value), (idx, 30.0));
    assert_eq!(by_name[0].param_type, MavParamType::MAV_PARAM_TYPE_REAL32);
    // By index the name is ignored, even when it names another parameter.
    let by_index =
        values(&svc.handle(SimTime(0), GCS, &read("MIS_TAKEOFF_ALT", idx as i16), &mut store));
    assert_eq!(name(&by_index[0]), "RTL_RETURN_ALT");
    assert_eq!(by_index[0].param_index as usize, idx);
}

#[test]
fn unknown_reads_get_param_error() {
    let (mut svc, mut store) = setup();
    let out = svc.handle(SimTime(0), GCS, &read("NOPE", -1), &mut store);
    assert!(values(&out).is_empty());
    assert_eq!(errors(&out), [MavParamError::MAV_PARAM_ERROR_DOES_NOT_EXIST]);
    let out = svc.handle(SimTime(0), GCS, &read("", 30000), &mut store);
    assert_eq!(errors(&out), [MavParamError::MAV_PARAM_ERROR_DOES_NOT_EXIST]);
    assert!(svc.handle(SimTime(0), GCS, &read("_HASH_CHECK", -1), &mut store).replies.is_empty());
}

#[test]
fn set_applies_and_echoes_the_stored_value_type_and_index() {
    let (mut svc, mut store) = setup();
    let msg = set_msg("MIS_TAKEOFF_ALT", 7.0, MavParamType::MAV_PARAM_TYPE_REAL32);
    let out = svc.handle(SimTime(0), GCS, &msg, &mut store);
    let vals = values(&out);
    assert_eq!(vals.len(), 1);
    assert_eq!(name(&vals[0]), "MIS_TAKEOFF_ALT");
    assert_eq!(vals[0].param_value, 7.0);
    assert_eq!(vals[0].param_type, MavParamType::MAV_PARAM_TYPE_REAL32);
    assert_eq!(Some(vals[0].param_index as usize), store.index_of("MIS_TAKEOFF_ALT"));
    assert_eq!(out.changed, ["MIS_TAKEOFF_ALT"]);
    assert_eq!(store.get_f64("MIS_TAKEOFF_ALT"), Some(7.0));
    // The same set again echoes but changes nothing.
    let again = svc.handle(SimTime(1), GCS, &msg, &mut store);
    assert_eq!(values(&again).len(), 1);
    assert!(again.changed.is_empty());
}

#[test]
fn int32_values_are_byte_wise_both_ways() {
    let (mut svc, mut store) = setup();
    let wire = f32::from_bits(1234u32);
    let out = svc.handle(
        SimTime(0),
        GCS,
        &set_msg("MIS_ITEMS_MAX", wire, MavParamType::MAV_PARAM_TYPE_INT32),
        &mut store,
    );
    assert_eq!(store.get_i32("MIS_ITEMS_MAX"), Some(1234));
    let echo = &values(&out)[0];
    assert_eq!(echo.param_type, MavParamType::MAV_PARAM_TYPE_INT32);
    assert_eq!(echo.param_value.to_bits(), 1234);
    let listed = values(&svc.handle(SimTime(0), GCS, &read("COM_ARM_CHK", -1), &mut store));
    assert_eq!(listed[0].param_value.to_bits(), 1, "default 1 is sent as bits, not 1.0");
    // Negative integers keep their two's-complement bits.
    let (raw, ty) = encode_value(ParamValue::Int32(-1));
    assert_eq!((raw.to_bits(), ty), (u32::MAX, MavParamType::MAV_PARAM_TYPE_INT32));
    assert_eq!(decode_value(raw, ty), Some(ParamValue::Int32(-1)));
}

fn assert_refused(msg: MavMessage, code: MavParamError, text_has: &str) {
    let (mut svc, mut store) = setup();
    let before: Vec<_> = (0..store.len()).map(|i| store.at(i).map(|(_, v)| v)).collect();
    let out = svc.handle(SimTime(0), GCS, &msg, &mut store);
    assert_eq!(errors(&out), [code]);
    assert!(out.changed.is_empty());
    let after: Vec<_> = (0..store.len()).map(|i| store.at(i).map(|(_, v)| v)).collect();
    assert_eq!(before, after, "a refused set stores nothing");
    let texts = statustexts(&out);
    assert_eq!(texts.len(), 1);
    assert!(texts[0].contains(text_has), "{:?} should contain {text_has:?}", texts[0]);
    assert!(texts[0].len() <= 50);
}

#[test]
fn refused_sets_echo_the_unchanged_value_and_explain() {
    let real = MavParamType::MAV_PARAM_TYPE_REAL32;
    let out_of_range = MavParamError::MAV_PARAM_ERROR_VALUE_OUT_OF_RANGE;
    assert_refused(set_msg("MPC_XY_CRUISE", 99.0, real), out_of_range, "MPC_XY_CRUISE=99");
    assert_refused(set_msg("MPC_XY_CRUISE", 99.0, real), out_of_range, "0.5..30");
    assert_refused(set_msg("MPC_XY_CRUISE", f32::NAN, real), out_of_range, "not finite");
    let huge = set_msg("MPC_Z_VEL_MAX_UP", 3.0e38, real);
    assert_refused(huge, out_of_range, "MPC_Z_VEL_MAX_UP=3.00e38 refused: 0.5..8");
    assert_refused(set_msg("MPC_XY_CRUISE", f32::NEG_INFINITY, real), out_of_range, "finite");
    let mismatch = MavParamError::MAV_PARAM_ERROR_TYPE_MISMATCH;
    assert_refused(set_msg("MIS_ITEMS_MAX", 5.0, real), mismatch, "send as INT32");
    let int = MavParamType::MAV_PARAM_TYPE_INT32;
    assert_refused(set_msg("MPC_XY_CRUISE", 5.0, int), mismatch, "send as REAL32");
    let uint8 = MavParamType::MAV_PARAM_TYPE_UINT8;
    assert_refused(set_msg("MIS_ITEMS_MAX", 5.0, uint8), mismatch, "INT32");
    let missing = MavParamError::MAV_PARAM_ERROR_DOES_NOT_EXIST;
    assert_refused(set_msg("NO_SUCH", 1.0, real), missing, "NO_SUCH");

    // The echo for a known name carries the unchanged value.
    let (mut svc, mut store) = setup();
    let out = svc.handle(SimTime(0), GCS, &set_msg("RTL_RETURN_ALT", -5.0, real), &mut store);
    let vals = values(&out);
    assert_eq!(vals.len(), 1);
    assert_eq!((name(&vals[0]).as_str(), vals[0].param_value), ("RTL_RETURN_ALT", 30.0));
    // An unknown name has nothing to echo.
    let out = svc.handle(SimTime(0), GCS, &set_msg("NO_SUCH", 1.0, real), &mut store);
    assert!(values(&out).is_empty());
}

#[test]
fn sixteen_character_names_without_nul_work() {
    let (mut svc, mut store) = setup();
    // MPC_Z_VEL_MAX_DN and MPC_Z_VEL_MAX_UP are exactly 16 characters.
    let out = svc.handle(SimTime(0), GCS, &read("MPC_Z_VEL_MAX_DN", -1), &mut store);
    let v = &values(&out)[0];
    assert!(v.param_id.iter().all(|&b| b != 0), "no NUL at 16 characters");
    assert_eq!(name(v), "MPC_Z_VEL_MAX_DN");
}

#[test]
fn paced_lists_stream_through_poll() {
    let mut svc = ParamService::paced(OWN, 4);
    let mut store = ParamStore::from_embedded().expect("embedded");
    assert!(svc.handle(SimTime(0), GCS, &list(1, 1), &mut store).replies.is_empty());
    let mut seen = Vec::new();
    let mut polls = 0;
    while svc.is_streaming() {
        let out = svc.poll(SimTime(polls * 1000), &store);
        assert!(out.replies.len() <= 4);
        seen.extend(values(&out).into_iter().map(|v| v.param_index as usize));
        polls += 1;
        assert!(polls < 1000, "stream never ends");
    }
    assert_eq!(seen, (0..store.len()).collect::<Vec<_>>());
    assert!(svc.poll(SimTime(0), &store).replies.is_empty());
}

fn any_type() -> impl Strategy<Value = MavParamType> {
    prop_oneof![
        Just(MavParamType::MAV_PARAM_TYPE_REAL32),
        Just(MavParamType::MAV_PARAM_TYPE_INT32),
        Just(MavParamType::MAV_PARAM_TYPE_UINT8),
        Just(MavParamType::MAV_PARAM_TYPE_INT16),
        Just(MavParamType::MAV_PARAM_TYPE_REAL64),
    ]
}

proptest! {
    #[test]
    fn random_sets_never_panic_and_never_store_out_of_range(
        name_pick in 0usize..20,
        raw_bits in any::<u32>(),
        ty in any_type(),
        junk_id in proptest::collection::vec(any::<u8>(), 16),
        use_junk in any::<bool>(),
        near in proptest::option::of(-100i32..12_000),
    ) {
        let (mut svc, mut store) = setup();
        let id: [u8; 16] = if use_junk || name_pick >= store.len() {
            junk_id.try_into().expect("16 bytes")
        } else {
            let mut b = [0u8; 16];
            let n = &store.metas()[name_pick].name;
            b[..n.len()].copy_from_slice(n.as_bytes());
            b
        };
        let msg = MavMessage::PARAM_SET(PARAM_SET_DATA {
            param_value: match (near, ty) {
                (Some(n), MavParamType::MAV_PARAM_TYPE_INT32) => f32::from_bits(n as u32),
                (Some(n), _) => n as f32 / 7.0,
                (None, _) => f32::from_bits(raw_bits),
            },
            target_system: 1,
            target_component: 1,
            param_id: id.into(),
            param_type: ty,
        });
        let out = svc.handle(SimTime(0), GCS, &msg, &mut store);
        for i in 0..store.len() {
            let (meta, value) = store.at(i).expect("index");
            let v = value.as_f64();
            prop_assert!(v.is_finite());
            prop_assert_eq!(value.ty(), meta.ty);
            prop_assert!(v >= f64::from(meta.min as f32) && v <= f64::from(meta.max as f32),
                "{} = {} outside {}..{}", meta.name, v, meta.min, meta.max);
        }
        prop_assert!(out.changed.len() <= 1);
        let read_msg = MavMessage::PARAM_REQUEST_READ(PARAM_REQUEST_READ_DATA {
            param_index: (raw_bits & 0xffff) as i16,
            target_system: 0,
            target_component: 0,
            param_id: id.into(),
        });
        let _ = svc.handle(SimTime(0), GCS, &read_msg, &mut store);
    }
}
