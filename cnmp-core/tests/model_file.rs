//! Model files are checked as a whole: every single-bit flip, every
//! truncation and any changed byte is refused with an error, and every
//! header value is validated before use.

use std::path::Path;

use cnmp_core::{Activation, Cnmp, CnmpConfig, Container, Error, ModelInfo, Skill, Variant};
use proptest::prelude::*;

type HeaderEdit = Box<dyn Fn(&mut serde_json::Value)>;
type TensorEdit = Box<dyn Fn(&mut serde_json::Map<String, serde_json::Value>)>;

fn small() -> Cnmp {
    let c = CnmpConfig {
        variant: Variant::Both,
        d_tp: 1,
        d_y: 2,
        encoder_hidden: vec![3],
        representation: 2,
        decoder_hidden: vec![3],
        std_floor: 0.01,
        activation: Activation::Silu,
        phase_scale: Some(10.0),
    };
    let info = ModelInfo {
        value_names: vec!["x".into(), "y".into()],
        tp_names: vec!["tp".into()],
        skills: vec![Skill {
            name: "up".into(),
            tp: vec![1.0],
        }],
        ..Default::default()
    };
    Cnmp::new(c, 5).unwrap().with_info(info).unwrap()
}

fn load(bytes: &[u8]) -> cnmp_core::Result<Cnmp> {
    let p = Path::new("m.cnmp");
    let mut c = Container::from_bytes(bytes, p)?;
    Cnmp::from_container(&mut c, p)
}

/// The file with its metadata changed and a valid checksum: what a careful
/// forger (or a buggy writer) would produce.
fn with_header(edit: impl FnOnce(&mut serde_json::Value)) -> Vec<u8> {
    let mut c = small().to_container();
    let mut header: serde_json::Value = serde_json::from_str(&c.metadata["cnmp"]).unwrap();
    edit(&mut header);
    c.metadata.insert("cnmp".into(), header.to_string());
    c.to_bytes()
}

#[test]
fn the_file_loads_and_every_bit_flip_is_refused() {
    let bytes = small().to_container().to_bytes();
    assert_eq!(load(&bytes).unwrap(), small());
    let mut refused = 0;
    for i in 0..bytes.len() {
        for bit in 0..8 {
            let mut b = bytes.clone();
            b[i] ^= 1 << bit;
            let r = std::panic::catch_unwind(|| load(&b));
            match r {
                Ok(Err(_)) => refused += 1,
                Ok(Ok(_)) => panic!("flip of bit {bit} of byte {i} was accepted"),
                Err(_) => panic!("flip of bit {bit} of byte {i} panicked"),
            }
        }
    }
    assert_eq!(refused, 8 * bytes.len());
}

#[test]
fn every_truncation_and_extension_is_refused() {
    let bytes = small().to_container().to_bytes();
    for cut in 0..bytes.len() {
        assert!(load(&bytes[..cut]).is_err(), "cut at {cut} accepted");
    }
    let mut longer = bytes.clone();
    longer.extend_from_slice(&[0; 8]);
    assert!(load(&longer).is_err());
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(512))]
    #[test]
    fn any_changed_byte_is_refused(i in any::<prop::sample::Index>(), v in any::<u8>()) {
        let bytes = small().to_container().to_bytes();
        let i = i.index(bytes.len());
        prop_assume!(bytes[i] != v);
        let mut b = bytes.clone();
        b[i] = v;
        prop_assert!(load(&b).is_err());
    }
}

#[test]
fn a_missing_checksum_is_an_error() {
    let bytes = small().to_container().to_bytes();
    let text = String::from_utf8_lossy(&bytes).into_owned();
    let at = text.find("\"crc32\"").unwrap();
    // Rename the key (same length): the checksum is gone.
    let mut b = bytes.clone();
    b[at + 1..at + 6].copy_from_slice(b"crcXX");
    let e = load(&b).unwrap_err().to_string();
    assert!(e.contains("no crc32 checksum"), "{e}");
}

#[test]
fn the_checksum_is_documented_and_checkable_by_hand() {
    let bytes = small().to_container().to_bytes();
    let n = u64::from_le_bytes(bytes[..8].try_into().unwrap()) as usize;
    let header = std::str::from_utf8(&bytes[8..8 + n]).unwrap();
    let key = "\"crc32\":\"";
    let at = 8 + header.find(key).unwrap() + key.len();
    let stored = std::str::from_utf8(&bytes[at..at + 8]).unwrap().to_string();
    let mut blank = bytes.clone();
    blank[at..at + 8].copy_from_slice(b"00000000");
    assert_eq!(stored, format!("{:08x}", crc32fast_hash(&blank)));
    // Safetensors layout: header JSON, tensors tiling the data in order.
    let v: serde_json::Value = serde_json::from_str(header).unwrap();
    assert_eq!(v["__metadata__"]["format"], "cnmp");
    assert_eq!(v["encoder.0.weight"]["dtype"], "F64");
}

/// CRC-32 (IEEE), bit by bit: an independent check of the stored value.
fn crc32fast_hash(bytes: &[u8]) -> u32 {
    let mut crc = 0xffff_ffffu32;
    for &b in bytes {
        crc ^= b as u32;
        for _ in 0..8 {
            crc = if crc & 1 != 0 {
                (crc >> 1) ^ 0xedb8_8320
            } else {
                crc >> 1
            };
        }
    }
    !crc
}

#[test]
fn header_values_are_validated() {
    let cases: Vec<(&str, HeaderEdit)> = vec![
        (
            "width",
            Box::new(|h| h["config"]["encoder_hidden"] = serde_json::json!([1_000_000_000, 8])),
        ),
        (
            "weights",
            Box::new(|h| h["config"]["decoder_hidden"] = serde_json::json!([3000, 3000])),
        ),
        (
            "shape",
            Box::new(|h| h["config"]["encoder_hidden"] = serde_json::json!([1, 9])),
        ),
        (
            "std_floor",
            Box::new(|h| h["config"]["std_floor"] = serde_json::json!(-1.0)),
        ),
        (
            "d_y",
            Box::new(|h| h["config"]["d_y"] = serde_json::json!(0)),
        ),
        (
            "value names",
            Box::new(|h| h["info"]["value_names"] = serde_json::json!(["x"])),
        ),
        (
            "skill task parameters",
            Box::new(|h| h["info"]["skills"][0]["tp"] = serde_json::json!([1.0, 2.0])),
        ),
        (
            "skill speeds",
            Box::new(|h| h["info"]["speeds"] = serde_json::json!({"up": [1.0, -2.0]})),
        ),
        (
            "value ranges",
            Box::new(|h| h["info"]["ranges"] = serde_json::json!([1.0, -1.0])),
        ),
        (
            "value ranges length",
            Box::new(|h| h["info"]["ranges"] = serde_json::json!([1.0])),
        ),
        (
            "levels",
            Box::new(|h| h["info"]["levels"] = serde_json::json!({"x": []})),
        ),
        (
            "pass-through length",
            Box::new(|h| h["info"]["pass_through"] = serde_json::json!(-0.1)),
        ),
        (
            "pass-through length zero",
            Box::new(|h| h["info"]["pass_through"] = serde_json::json!(0.0)),
        ),
    ];
    for (what, edit) in cases {
        let b = with_header(edit);
        let e = load(&b).expect_err(what);
        assert!(matches!(e, Error::Format { .. }), "{what}: {e}");
    }
}

#[test]
fn the_pass_through_length_travels_with_the_file_and_old_files_fall_back() {
    // A file of an older build has no `pass_through`: it loads, and
    // predictions use the default length.
    let old = load(&small().to_bytes()).unwrap();
    assert_eq!(old.info().pass_through, None);
    assert_eq!(
        old.info().pass_through_length(),
        cnmp_core::DEFAULT_PASS_THROUGH
    );
    assert!(!small().to_container().metadata["cnmp"].contains("pass_through"));
    // A recorded one is kept bit for bit.
    let b = with_header(|h| h["info"]["pass_through"] = serde_json::json!(0.3561));
    let m = load(&b).unwrap();
    assert_eq!(m.info().pass_through, Some(0.3561));
    assert_eq!(m.info().pass_through_length(), 0.3561);
    assert_eq!(load(&m.to_bytes()).unwrap(), m);
}

#[test]
fn tensor_entries_are_validated() {
    let c = small().to_container();
    let good = c.to_bytes();
    // Rebuild the header by hand with a broken tensor entry and a valid crc.
    let rebuild = |edit: &dyn Fn(&mut serde_json::Map<String, serde_json::Value>)| {
        let n = u64::from_le_bytes(good[..8].try_into().unwrap()) as usize;
        let mut h: serde_json::Map<String, serde_json::Value> =
            serde_json::from_slice(&good[8..8 + n]).unwrap();
        edit(&mut h);
        h["__metadata__"]["crc32"] = "00000000".into();
        let mut hb = serde_json::to_vec(&h).unwrap();
        while !hb.len().is_multiple_of(8) {
            hb.push(b' ');
        }
        let mut out = (hb.len() as u64).to_le_bytes().to_vec();
        out.extend_from_slice(&hb);
        out.extend_from_slice(&good[8 + n..]);
        let text = String::from_utf8_lossy(&out).into_owned();
        let at = text.find("\"crc32\":\"").unwrap() + 9;
        let crc = format!("{:08x}", crc32fast_hash(&out));
        out[at..at + 8].copy_from_slice(crc.as_bytes());
        out
    };
    // the rebuilt header itself loads
    assert!(load(&rebuild(&|_| {})).is_ok());
    let first = |h: &mut serde_json::Map<String, serde_json::Value>| {
        h["encoder.0.weight"]["data_offsets"][0].as_u64().unwrap()
    };
    let cases: Vec<(&str, TensorEdit)> = vec![
        (
            "overlap",
            Box::new(|h| {
                let a = h["encoder.0.bias"]["data_offsets"].clone();
                h["encoder.0.weight"]["data_offsets"] = a;
            }),
        ),
        (
            "overflow",
            Box::new(|h| {
                h["encoder.0.weight"]["shape"] = serde_json::json!([u64::MAX, 2, 2]);
            }),
        ),
        (
            "beyond the data",
            Box::new(|h| {
                h["encoder.0.weight"]["data_offsets"] = serde_json::json!([0, 1u64 << 40]);
            }),
        ),
        (
            "dtype",
            Box::new(|h| h["encoder.0.weight"]["dtype"] = "F32".into()),
        ),
        (
            "shape against the settings",
            Box::new(move |h| {
                let _ = first(h);
                let s = h["encoder.0.weight"]["shape"].clone();
                let n = s[0].as_u64().unwrap() * s[1].as_u64().unwrap();
                h["encoder.0.weight"]["shape"] = serde_json::json!([n]);
            }),
        ),
        (
            "missing tensor",
            Box::new(|h| {
                h.remove("normaliser.scale");
            }),
        ),
    ];
    for (what, edit) in cases {
        let bytes = rebuild(&*edit);
        let r = std::panic::catch_unwind(|| load(&bytes));
        match r {
            Ok(Err(_)) => {}
            Ok(Ok(_)) => panic!("{what}: accepted"),
            Err(_) => panic!("{what}: panicked"),
        }
    }
}

#[test]
fn non_finite_weights_are_refused() {
    let mut c = small().to_container();
    c.tensors.get_mut("decoder.0.weight").unwrap().1[0] = f64::NAN;
    assert!(load(&c.to_bytes())
        .unwrap_err()
        .to_string()
        .contains("not finite"));
    let mut c = small().to_container();
    c.tensors.get_mut("normaliser.scale").unwrap().1[0] = 0.0;
    assert!(load(&c.to_bytes()).is_err());
}
