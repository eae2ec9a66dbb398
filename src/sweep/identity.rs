//! Run identity: a content hash of the canonicalised parameters of one run.
//!
//! Owns: the canonical text of a resolved [`RawSystem`] (JSON with sorted keys, no whitespace,
//! floats in their shortest round-trip form, `-0.0` written as `0.0`; see [`canonical_json`]),
//! the `run_id` (hex blake3 of that text plus [`crate::MODEL_VERSION`]) and the spec hash of a
//! whole sweep. The grid position never enters a hash: the same physical run has the same id
//! in every sweep.

use toml::Value;

use crate::model::raw::RawSystem;

/// Why a value cannot be canonicalised.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[non_exhaustive]
pub enum CanonError {
    /// NaN or an infinity somewhere in the parameters.
    #[error("`{0}` is not a finite number (NaN and infinities are not allowed)")]
    NonFinite(String),
}

/// Append the canonical form of `v` to `out`: table keys sorted bytewise, no whitespace,
/// floats via their shortest round-trip text ([`canonical_f64`]), integers as integers,
/// strings JSON-escaped. NaN and infinities are refused.
pub fn write_canonical(v: &Value, path: &str, out: &mut String) -> Result<(), CanonError> {
    match v {
        Value::Boolean(b) => out.push_str(if *b { "true" } else { "false" }),
        Value::Integer(i) => out.push_str(&i.to_string()),
        Value::Float(f) => {
            out.push_str(&canonical_f64(*f).ok_or_else(|| CanonError::NonFinite(path.into()))?)
        }
        Value::String(s) => out.push_str(&serde_json::to_string(s).expect("a string serialises")),
        Value::Datetime(d) => {
            out.push_str(&serde_json::to_string(&d.to_string()).expect("a string serialises"))
        }
        Value::Array(a) => {
            out.push('[');
            for (i, e) in a.iter().enumerate() {
                if i > 0 {
                    out.push(',');
                }
                write_canonical(e, &format!("{path}[{i}]"), out)?;
            }
            out.push(']');
        }
        Value::Table(m) => {
            let mut keys: Vec<&String> = m.keys().collect();
            keys.sort_unstable();
            out.push('{');
            for (i, k) in keys.iter().enumerate() {
                if i > 0 {
                    out.push(',');
                }
                out.push_str(&serde_json::to_string(k).expect("a string serialises"));
                out.push(':');
                let p = if path.is_empty() {
                    (*k).clone()
                } else {
                    format!("{path}.{k}")
                };
                write_canonical(&m[*k], &p, out)?;
            }
            out.push('}');
        }
    }
    Ok(())
}

/// Shortest round-trip text of a finite float (Rust's `{:?}`: `0.1`, `100000000.0`, `1e-7`),
/// `-0.0` as `0.0`; `None` for NaN/∞.
pub fn canonical_f64(f: f64) -> Option<String> {
    if !f.is_finite() {
        return None;
    }
    let f = if f == 0.0 { 0.0 } else { f };
    Some(format!("{f:?}"))
}

/// Canonical JSON of the physics of a resolved system: every field except the labels `name`
/// and `description` (which do not change a result).
pub fn canonical_json(raw: &RawSystem) -> Result<String, CanonError> {
    let mut v = Value::try_from(raw).expect("a RawSystem serialises to TOML values");
    if let Value::Table(m) = &mut v {
        m.remove("name");
        m.remove("description");
    }
    let mut out = String::with_capacity(2048);
    write_canonical(&v, "", &mut out)?;
    Ok(out)
}

/// Hex blake3 of `canonical` and the model version: the run id.
pub fn run_id_of_canonical(canonical: &str) -> String {
    let mut h = blake3::Hasher::new();
    h.update(b"gearsweep-run\0model=");
    h.update(crate::MODEL_VERSION.as_bytes());
    h.update(b"\0");
    h.update(canonical.as_bytes());
    h.finalize().to_hex().to_string()
}

/// The run id of a resolved system.
pub fn run_id(raw: &RawSystem) -> Result<String, CanonError> {
    Ok(run_id_of_canonical(&canonical_json(raw)?))
}

/// The run id of a chained run: its physics id `physics` ([`run_id`]) with the direction, the
/// position in the chain and the continuation axis's values in the hash (`path`), so an
/// up-run and a down-run at the same parameters are two runs, and a run reached along
/// another path is another run.
pub fn chained_run_id(physics: &str, direction: &str, position: u64, path: &str) -> String {
    hash_text(
        "gearsweep-chain-run",
        &format!("{physics}\0{direction}\0{position}\0{path}"),
    )
}

/// Hex blake3 of an arbitrary canonical text with a domain label (spec hashes).
pub fn hash_text(domain: &str, text: &str) -> String {
    let mut h = blake3::Hasher::new();
    h.update(domain.as_bytes());
    h.update(b"\0");
    h.update(text.as_bytes());
    h.finalize().to_hex().to_string()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn canon(v: serde_json::Value) -> String {
        let mut s = String::new();
        let v = Value::try_from(v).unwrap();
        write_canonical(&v, "", &mut s).unwrap();
        s
    }

    #[test]
    fn keys_sorted_and_compact() {
        let v = serde_json::json!({"b": 1, "a": {"z": true, "y": [1.5, "x"]}});
        assert_eq!(canon(v), r#"{"a":{"y":[1.5,"x"],"z":true},"b":1}"#);
    }

    #[test]
    fn floats_shortest_round_trip_and_negative_zero() {
        assert_eq!(canonical_f64(-0.0).unwrap(), "0.0");
        assert_eq!(canonical_f64(0.1).unwrap(), "0.1");
        assert_eq!(canonical_f64(1e8).unwrap(), "100000000.0");
        assert_eq!(canonical_f64(1e-7).unwrap(), "1e-7");
        assert_eq!(canonical_f64(1e300).unwrap(), "1e300");
        for x in [0.1 + 0.2, 1.0 / 3.0, 6.02214076e23, -2.5e-300] {
            let s = canonical_f64(x).unwrap();
            assert_eq!(s.parse::<f64>().unwrap().to_bits(), x.to_bits(), "{s}");
        }
        assert!(canonical_f64(f64::NAN).is_none());
        assert!(canonical_f64(f64::INFINITY).is_none());
        assert_eq!(
            canon(serde_json::json!({"a": -0.0})),
            canon(serde_json::json!({"a": 0.0}))
        );
    }

    #[test]
    fn run_id_ignores_labels_and_key_order_but_not_values() {
        let text = std::fs::read_to_string(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/sweeps/systems/paper-l-ring.toml"
        ))
        .unwrap();
        let (raw, _) = crate::source::parse_toml::<RawSystem>("p", &text).unwrap();
        let mut renamed = raw.clone();
        renamed.name = Some("other".into());
        renamed.description = None;
        assert_eq!(run_id(&raw).unwrap(), run_id(&renamed).unwrap());
        let mut faster = raw.clone();
        faster.operating.sun_speed_rpm += 1.0;
        assert_ne!(run_id(&raw).unwrap(), run_id(&faster).unwrap());
        let mut neg0 = raw.clone();
        neg0.operating.sun_speed_rpm = -0.0;
        let mut pos0 = raw.clone();
        pos0.operating.sun_speed_rpm = 0.0;
        assert_eq!(run_id(&neg0).unwrap(), run_id(&pos0).unwrap());
        assert_eq!(run_id(&raw).unwrap().len(), 64);
        let mut nan = raw;
        nan.operating.sun_speed_rpm = f64::NAN;
        assert!(run_id(&nan).is_err());
    }
}
