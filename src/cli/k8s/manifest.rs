//! The Kubernetes objects `gearsweep k8s` writes, as typed structures (the fields of the
//! batch/v1 Job and v1 ConfigMap APIs that it sets, in their API names), serialised through
//! serde and written as block YAML whose every string is a JSON string (a valid YAML
//! double-quoted scalar): no value can change the structure, and the objects validate
//! strictly against the official schemas (CI checks three Kubernetes versions).

use std::collections::BTreeMap;
use std::fmt::Write as _;

use serde::Serialize;

/// `metadata` of an object.
#[derive(Debug, Clone, Serialize)]
#[serde(rename_all = "camelCase")]
pub(crate) struct Meta {
    pub name: String,
    pub labels: BTreeMap<String, String>,
    #[serde(skip_serializing_if = "BTreeMap::is_empty")]
    pub annotations: BTreeMap<String, String>,
}

/// A v1 ConfigMap (the sweep's input files).
#[derive(Debug, Clone, Serialize)]
#[serde(rename_all = "camelCase")]
pub(crate) struct ConfigMap {
    pub api_version: &'static str,
    pub kind: &'static str,
    pub metadata: Meta,
    pub data: BTreeMap<String, String>,
}

/// A batch/v1 Job.
#[derive(Debug, Clone, Serialize)]
#[serde(rename_all = "camelCase")]
pub(crate) struct Job {
    pub api_version: &'static str,
    pub kind: &'static str,
    pub metadata: Meta,
    pub spec: JobSpec,
}

#[derive(Debug, Clone, Serialize)]
#[serde(rename_all = "camelCase")]
pub(crate) struct JobSpec {
    pub completion_mode: &'static str,
    pub completions: u64,
    pub parallelism: u64,
    pub backoff_limit_per_index: u32,
    pub max_failed_indexes: u64,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub ttl_seconds_after_finished: Option<u32>,
    pub pod_failure_policy: PodFailurePolicy,
    pub template: PodTemplate,
}

#[derive(Debug, Clone, Serialize)]
pub(crate) struct PodFailurePolicy {
    pub rules: Vec<PodFailureRule>,
}

#[derive(Debug, Clone, Serialize)]
#[serde(rename_all = "camelCase")]
pub(crate) struct PodFailureRule {
    pub action: &'static str,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub on_exit_codes: Option<OnExitCodes>,
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub on_pod_conditions: Vec<PodCondition>,
}

#[derive(Debug, Clone, Serialize)]
#[serde(rename_all = "camelCase")]
pub(crate) struct OnExitCodes {
    pub container_name: String,
    pub operator: &'static str,
    pub values: Vec<i32>,
}

/// A pod condition a rule matches: `status` is required by the API (`"True"`).
#[derive(Debug, Clone, Serialize)]
pub(crate) struct PodCondition {
    #[serde(rename = "type")]
    pub kind: &'static str,
    pub status: &'static str,
}

#[derive(Debug, Clone, Serialize)]
pub(crate) struct PodTemplate {
    pub metadata: TemplateMeta,
    pub spec: PodSpec,
}

#[derive(Debug, Clone, Serialize)]
pub(crate) struct TemplateMeta {
    pub labels: BTreeMap<String, String>,
}

#[derive(Debug, Clone, Serialize)]
#[serde(rename_all = "camelCase")]
pub(crate) struct PodSpec {
    pub restart_policy: &'static str,
    pub security_context: PodSecurityContext,
    pub containers: Vec<Container>,
    pub volumes: Vec<Volume>,
}

/// The pod runs as a fixed non-root user; `fsGroup` makes the shared volume writable by it.
#[derive(Debug, Clone, Serialize)]
#[serde(rename_all = "camelCase")]
pub(crate) struct PodSecurityContext {
    pub run_as_non_root: bool,
    pub run_as_user: u32,
    pub run_as_group: u32,
    pub fs_group: u32,
    pub seccomp_profile: SeccompProfile,
}

#[derive(Debug, Clone, Serialize)]
pub(crate) struct SeccompProfile {
    #[serde(rename = "type")]
    pub kind: &'static str,
}

#[derive(Debug, Clone, Serialize)]
#[serde(rename_all = "camelCase")]
pub(crate) struct Container {
    pub name: String,
    pub image: String,
    pub image_pull_policy: String,
    pub working_dir: String,
    pub command: Vec<String>,
    pub resources: Resources,
    pub security_context: ContainerSecurityContext,
    pub volume_mounts: Vec<VolumeMount>,
}

#[derive(Debug, Clone, Serialize)]
pub(crate) struct Resources {
    pub requests: BTreeMap<&'static str, String>,
    pub limits: BTreeMap<&'static str, String>,
}

/// No privilege escalation, no capabilities, a read-only root file system: the run writes
/// only to the shared volume.
#[derive(Debug, Clone, Serialize)]
#[serde(rename_all = "camelCase")]
pub(crate) struct ContainerSecurityContext {
    pub allow_privilege_escalation: bool,
    pub read_only_root_filesystem: bool,
    pub capabilities: Capabilities,
}

#[derive(Debug, Clone, Serialize)]
pub(crate) struct Capabilities {
    pub drop: Vec<&'static str>,
}

#[derive(Debug, Clone, Serialize)]
#[serde(rename_all = "camelCase")]
pub(crate) struct VolumeMount {
    pub name: String,
    pub mount_path: String,
    #[serde(skip_serializing_if = "std::ops::Not::not")]
    pub read_only: bool,
}

#[derive(Debug, Clone, Serialize)]
#[serde(rename_all = "camelCase")]
pub(crate) struct Volume {
    pub name: String,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub persistent_volume_claim: Option<ClaimRef>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub config_map: Option<ConfigMapRef>,
}

#[derive(Debug, Clone, Serialize)]
#[serde(rename_all = "camelCase")]
pub(crate) struct ClaimRef {
    pub claim_name: String,
}

#[derive(Debug, Clone, Serialize)]
pub(crate) struct ConfigMapRef {
    pub name: String,
    pub items: Vec<KeyToPath>,
}

#[derive(Debug, Clone, Serialize)]
pub(crate) struct KeyToPath {
    pub key: String,
    pub path: String,
}

/// One object as block YAML: mappings nest by two spaces, sequences of mappings as `- `
/// items, sequences of scalars and empty collections in flow form, strings as JSON strings.
pub(crate) fn yaml(object: &impl Serialize) -> String {
    let v = serde_json::to_value(object).expect("manifest types serialise");
    let mut out = String::new();
    block(&mut out, &v, 0);
    out
}

fn scalar(v: &serde_json::Value) -> String {
    serde_json::to_string(v).expect("a JSON value serialises")
}

fn is_scalar(v: &serde_json::Value) -> bool {
    !(v.is_object() || v.is_array())
}

/// The flow form of a value that needs no block: a scalar, an empty collection, or a
/// sequence of scalars (`[2]`, `["a", "b"]`).
fn flow(v: &serde_json::Value) -> Option<String> {
    match v {
        serde_json::Value::Object(m) if m.is_empty() => Some("{}".into()),
        serde_json::Value::Array(a) if a.iter().all(is_scalar) => Some(format!(
            "[{}]",
            a.iter().map(scalar).collect::<Vec<_>>().join(", ")
        )),
        v if is_scalar(v) => Some(scalar(v)),
        _ => None,
    }
}

/// The entries of mapping `v` at `indent`; the first one's indentation is already written
/// when `first_inline` (a `- ` item).
fn block(out: &mut String, v: &serde_json::Value, indent: usize) {
    let serde_json::Value::Object(m) = v else {
        unreachable!("block() is called on mappings only")
    };
    for (k, v) in m {
        let key = if k
            .bytes()
            .all(|b| b.is_ascii_alphanumeric() || b"./-_".contains(&b))
        {
            k.clone()
        } else {
            scalar(&serde_json::Value::String(k.clone()))
        };
        let pad = " ".repeat(indent);
        if let Some(f) = flow(v) {
            let _ = writeln!(out, "{pad}{key}: {f}");
            continue;
        }
        let _ = writeln!(out, "{pad}{key}:");
        match v {
            serde_json::Value::Object(_) => block(out, v, indent + 2),
            serde_json::Value::Array(items) => {
                for item in items {
                    item_block(out, item, indent + 2);
                }
            }
            _ => unreachable!("scalars are flow"),
        }
    }
}

/// One `- ` item of a block sequence at `indent`.
fn item_block(out: &mut String, item: &serde_json::Value, indent: usize) {
    let pad = " ".repeat(indent);
    if let Some(f) = flow(item) {
        let _ = writeln!(out, "{pad}- {f}");
        return;
    }
    let mut inner = String::new();
    match item {
        serde_json::Value::Object(_) => block(&mut inner, item, indent + 2),
        _ => {
            // A sequence of sequences: not in these objects; written in flow form by JSON.
            let _ = writeln!(inner, "{}{}", " ".repeat(indent + 2), scalar(item));
        }
    }
    // The item's first line goes after the dash.
    let _ = write!(out, "{pad}- {}", &inner[indent + 2..]);
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_yaml_nests_blocks_and_quotes_every_string() {
        let v = serde_json::json!({
            "a": {"b": 1, "c": "x\ny: 2", "e": {}},
            "l": [{"k": "v", "m": [1, 2]}, {"n": true}],
            "s": ["p", "q"],
            "odd key": "#",
        });
        assert_eq!(
            yaml(&v),
            "a:\n  b: 1\n  c: \"x\\ny: 2\"\n  e: {}\nl:\n  - k: \"v\"\n    m: [1, 2]\n  - n: true\n\"odd key\": \"#\"\ns: [\"p\", \"q\"]\n"
        );
    }
}
