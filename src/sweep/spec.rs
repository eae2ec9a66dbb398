//! Raw sweep-file types: the TOML format of `sweeps/*.toml`, field for field, before any
//! validation.
//!
//! Owns: the serde / JSON-Schema mirror of the sweep file (`schemas/sweep.v1.json` is generated
//! from these types; a test keeps the two equal) and [`parse`], which reads the text into a
//! [`RawSweep`] and a [`SourceMap`]. Unknown keys are errors everywhere. Axis values are kept as
//! TOML values here and typed by [`crate::sweep::plan::Plan::from_raw`], the one constructor that
//! validates a sweep into a plan, so every error can name its line and rule.

use schemars::JsonSchema;
use serde::de::{MapAccess, Visitor};
use serde::{Deserialize, Deserializer, Serialize};

use crate::source::{SourceMap, SpecError, parse_toml};

/// Version of the sweep-file format; `schemas/sweep.v{N}.json` holds its schema.
pub const SWEEP_SCHEMA_VERSION: u32 = 1;

/// One sweep: a base system, grid axes, zipped axes, random samples and output options.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct RawSweep {
    /// Name of the sweep (used in messages and the dataset metadata).
    pub name: String,
    /// Free text.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub description: Option<String>,
    /// The base system: a path to a system file, relative to the sweep file
    /// (`"systems/paper-l-ring.toml"`), or an inline `[system]` table in the system-file
    /// format (`schemas/system.v1.json`). Required.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schemars(schema_with = "system_ref_schema")]
    pub system: Option<toml::Value>,
    /// Base overrides applied to the system before any axis: system key path → value
    /// (`"planets.enforce_assembly" = false`).
    #[serde(default)]
    #[schemars(schema_with = "set_schema")]
    pub set: Ordered<toml::Value>,
    /// Grid axes, combined as a Cartesian product in file order (the first axis varies
    /// slowest): system key path → a list of values (numbers, strings or booleans) or a range
    /// `{ from, to, step }` (inclusive of `to` when it falls on the step).
    #[serde(default)]
    #[schemars(schema_with = "axes_schema")]
    pub axes: Ordered<toml::Value>,
    /// Groups of axes that vary together (equal lengths); each group acts as one axis of the
    /// product, after the `[axes]`, in file order.
    #[serde(default)]
    #[schemars(schema_with = "zips_schema")]
    pub zip: Vec<Ordered<toml::Value>>,
    /// Seeded random sampling (tolerance studies); the samples act as the last (fastest) axis.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub random: Option<RawRandom>,
    /// Continuation along one grid axis: runs along a line of that axis form chains, each
    /// run starting from its predecessor's end state (docs/SWEEPS.md, "Continuation").
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub continuation: Option<RawContinuation>,
    /// Output and execution options.
    #[serde(default)]
    pub output: RawOutput,
}

/// `[continuation]`: which grid axis the chains follow, in which direction, and when a step is
/// reported as too coarse.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct RawContinuation {
    /// Key path of a numeric `[axes]` axis with at least two values, typically
    /// `"operating.sun_speed_rpm"`.
    pub axis: String,
    /// `"up"` (ascending values), `"down"` (descending) or `"both"` (one chain each way: twice
    /// the runs).
    pub direction: String,
    /// Largest relative state change from a run's start (its predecessor's end state) to its
    /// own end state before the run is warned about as too coarse a step (> 0). Default 0.5.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_state_change: Option<f64>,
}

/// Seeded random sampling: `samples` draws of every key in `axes`, each drawn independently
/// from (seed, key, sample index) so any sample can be generated alone.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct RawRandom {
    /// Seed (any integer ≥ 0).
    pub seed: i64,
    /// Number of samples (≥ 1).
    pub samples: i64,
    /// System key path → distribution.
    pub axes: Ordered<RawDistribution>,
}

/// A distribution of one random key.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct RawDistribution {
    /// `"uniform"` (needs `low` < `high`) or `"normal"` (needs `mean`, `std` > 0; truncated to
    /// `mean ± tolerance`, default tolerance 3 std).
    pub distribution: Distribution,
    /// Uniform: lower bound.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub low: Option<f64>,
    /// Uniform: upper bound.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub high: Option<f64>,
    /// Normal: mean.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mean: Option<f64>,
    /// Normal: standard deviation (> 0).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub std: Option<f64>,
    /// Normal: half-width of the truncation interval around the mean, in the key's unit (> 0).
    /// Default 3 std.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub tolerance: Option<f64>,
}

/// Distribution family.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "lowercase")]
pub enum Distribution {
    /// Uniform on [low, high).
    Uniform,
    /// Normal, truncated to mean ± tolerance.
    Normal,
}

/// Output and execution options.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct RawOutput {
    /// Record time series (`timeseries/` table). Default false.
    #[serde(default)]
    pub timeseries: bool,
    /// Keep every k-th time-series sample (≥ 1). Default 1.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub timeseries_decimation: Option<i64>,
    /// Runs per committed part file (1 ..= 1 000 000). Default 64.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub batch_size: Option<i64>,
    /// Shard count used when a job gets only its shard index from the environment
    /// (`SLURM_ARRAY_TASK_ID`, `JOB_COMPLETION_INDEX`) and no `--shards`. Default 1.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub shards: Option<i64>,
}

/// A map that keeps its keys in file order (the order of the axes is the order of the
/// mixed-radix product).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Ordered<V>(pub Vec<(String, V)>);

impl<V> Default for Ordered<V> {
    fn default() -> Self {
        Self(Vec::new())
    }
}

impl<'de, V: Deserialize<'de>> Deserialize<'de> for Ordered<V> {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V2<V>(std::marker::PhantomData<V>);
        impl<'de, V: Deserialize<'de>> Visitor<'de> for V2<V> {
            type Value = Ordered<V>;
            fn expecting(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
                f.write_str("a table of key paths")
            }
            fn visit_map<A: MapAccess<'de>>(self, mut m: A) -> Result<Self::Value, A::Error> {
                let mut out = Vec::new();
                while let Some((k, v)) = m.next_entry::<String, V>()? {
                    out.push((k, v));
                }
                Ok(Ordered(out))
            }
        }
        d.deserialize_map(V2(std::marker::PhantomData))
    }
}

impl<V: JsonSchema> JsonSchema for Ordered<V> {
    fn schema_name() -> std::borrow::Cow<'static, str> {
        format!("KeyPathTable_{}", V::schema_name()).into()
    }
    fn json_schema(g: &mut schemars::SchemaGenerator) -> schemars::Schema {
        let v = g.subschema_for::<V>();
        schemars::json_schema!({
            "type": "object",
            "description": "System key path (dotted, e.g. `operating.sun_speed_rpm`) → value, in file order.",
            "additionalProperties": v,
        })
    }
}

fn scalar_schema() -> serde_json::Value {
    serde_json::json!({ "type": ["number", "integer", "string", "boolean"] })
}

fn axis_value_schema() -> serde_json::Value {
    serde_json::json!({
        "oneOf": [
            { "type": "array", "minItems": 1, "items": scalar_schema(),
              "description": "The axis values, all of one type (integers and floats may mix: the column is then float64)." },
            { "type": "object", "additionalProperties": false, "required": ["from", "to", "step"],
              "properties": {
                "from": { "type": "number" }, "to": { "type": "number" },
                "step": { "type": "number", "description": "Non-zero, with the sign of to − from." }
              },
              "description": "Inclusive range from, from + step, ... up to to." }
        ]
    })
}

fn system_ref_schema(_: &mut schemars::SchemaGenerator) -> schemars::Schema {
    schemars::json_schema!({
        "description": "Path of a system file relative to the sweep file, or an inline system table (schemas/system.v1.json).",
        "oneOf": [ { "type": "string" }, { "type": "object" } ]
    })
}

fn set_schema(_: &mut schemars::SchemaGenerator) -> schemars::Schema {
    schemars::json_schema!({
        "type": "object",
        "description": "Base overrides: system key path → value.",
        "additionalProperties": true,
    })
}

fn axes_schema(_: &mut schemars::SchemaGenerator) -> schemars::Schema {
    schemars::json_schema!({
        "type": "object",
        "description": "Grid axes: system key path → list of values or {from, to, step}; file order, first slowest.",
        "additionalProperties": axis_value_schema(),
    })
}

fn zips_schema(_: &mut schemars::SchemaGenerator) -> schemars::Schema {
    schemars::json_schema!({
        "type": "array",
        "description": "Zipped axis groups: the axes of one group have equal lengths and vary together.",
        "items": { "type": "object", "additionalProperties": axis_value_schema() },
    })
}

/// The JSON Schema of the sweep-file format, as stored in `schemas/sweep.v1.json`.
pub fn sweep_schema_json() -> String {
    let mut schema =
        serde_json::to_value(schemars::schema_for!(RawSweep)).expect("a JSON Schema serialises");
    if let Some(obj) = schema.as_object_mut() {
        obj.insert(
            "$id".into(),
            serde_json::Value::String(format!(
                "https://gearsweep.invalid/schemas/sweep.v{SWEEP_SCHEMA_VERSION}.json"
            )),
        );
    }
    serde_json::to_string_pretty(&schema).expect("a JSON value serialises")
}

/// Parse a sweep file's text (syntax, unknown keys, wrong types), keeping the source map.
/// The key-path tables come back in file order (the TOML deserialiser yields sorted keys; the
/// source map's line numbers restore the order the user wrote).
pub fn parse(file: &str, text: &str) -> Result<(RawSweep, SourceMap), SpecError> {
    let (mut raw, map) = parse_toml::<RawSweep>(file, text)?;
    let order = |prefix: &str, o: &mut Vec<(String, toml::Value)>| {
        o.sort_by_key(|(k, _)| map.line_of(&format!("{prefix}.{k}")).unwrap_or(usize::MAX));
    };
    order("set", &mut raw.set.0);
    order("axes", &mut raw.axes.0);
    for (i, z) in raw.zip.iter_mut().enumerate() {
        order(&format!("zip[{i}]"), &mut z.0);
    }
    if let Some(r) = &mut raw.random {
        r.axes.0.sort_by_key(|(k, _)| {
            map.line_of(&format!("random.axes.{k}"))
                .unwrap_or(usize::MAX)
        });
    }
    Ok((raw, map))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn axes_keep_file_order() {
        let text = "name = \"t\"\nsystem = \"s.toml\"\n[axes]\n\"z.b\" = [1]\n\"a.c\" = [2]\n\"m\" = [3]\n";
        let (raw, map) = parse("t.toml", text).unwrap();
        let keys: Vec<&str> = raw.axes.0.iter().map(|(k, _)| k.as_str()).collect();
        assert_eq!(keys, ["z.b", "a.c", "m"]);
        assert_eq!(map.line_of("axes.a.c"), Some(5));
    }

    #[test]
    fn unknown_distribution_is_located() {
        let text = "name = \"t\"\nsystem = \"s.toml\"\n[random]\nseed = 1\nsamples = 2\n[random.axes]\n\"a\" = { distribution = \"gauss\", mean = 1.0, std = 1.0 }\n";
        let e = parse("t.toml", text).unwrap_err();
        assert_eq!(e.line, Some(7), "{e}");
        assert!(e.rule.contains("unknown variant"), "{e}");
    }
}
