//! `gearsweep k8s SWEEP --out DIR --shards N [--parallel P] --image IMG [--pvc NAME]
//! [--mount PATH] [--cpu C] [--memory M] [--retries R] [--max-failed-indexes F] [--ttl S]
//! [--pull POLICY] [--uid U] [--inputs configmap|volume] [--name NAME] [-o FILE]`: write a
//! Kubernetes Indexed Job manifest (batch/v1) that runs shard `$JOB_COMPLETION_INDEX` of N,
//! preceded by a ConfigMap that carries the sweep's input files ([`inputs`]).
//!
//! The pods see one shared volume (a ReadWriteMany PersistentVolumeClaim the user provides)
//! mounted at `--mount`, which is also their working directory, so a relative DIR means on the
//! volume what it means here. The input files are mounted read-only from the ConfigMap (with
//! `--inputs volume`: read from the volume at the same relative paths). The shard count is
//! written into the command (`--shards N`); the index comes from `JOB_COMPLETION_INDEX`, which
//! Kubernetes sets in every pod of an Indexed Job. The pods run as a non-root user with no
//! capabilities and a read-only root file system; a finished Job is deleted after `--ttl`.
//!
//! Retry policy: `backoffLimitPerIndex` retries an index after an engine error or a lost pod
//! (a rerun resumes; a duplicate execution of an index rewrites identical parts), a
//! `podFailurePolicy` fails the job at once on bad input (exit 2: every index would fail alike),
//! fails just the index on exit 3 (the shard finished; its failed runs are rows, and a retry
//! would not recompute them) and ignores disruptions (preemption, eviction, node drain).
//!
//! The objects are typed structures ([`manifest`]) written as YAML whose every string is a
//! JSON string, so no value can break the structure; CI validates them strictly against the
//! official schemas of three Kubernetes versions.

mod inputs;
mod manifest;

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use crate::cli::Failure;

use manifest as m;

/// Arguments of `k8s`.
#[derive(Debug, clap::Args)]
pub(crate) struct K8sArgs {
    /// Sweep file (TOML), validated here; the pods read it from the input ConfigMap (or, with
    /// `--inputs volume`, at the same relative path on the volume).
    sweep: PathBuf,
    /// Dataset folder the pods write into (on the shared volume).
    #[arg(short = 'o', long, env = "GEARSWEEP_OUT")]
    out: PathBuf,
    /// Number of shards (Job completions, indices 0..N-1).
    #[arg(long)]
    shards: u64,
    /// At most this many pods at once (Job parallelism; default N).
    #[arg(long)]
    parallel: Option<u64>,
    /// Container image holding the `gearsweep` binary on its PATH.
    #[arg(long)]
    image: String,
    /// PersistentVolumeClaim of the shared folder (ReadWriteMany).
    #[arg(long, default_value = "gearsweep-data")]
    pvc: String,
    /// Where the volume is mounted in the pods (absolute; also the working directory).
    #[arg(long, default_value = "/data")]
    mount: String,
    /// CPUs per pod (request = limit), also the run's worker threads.
    #[arg(long, default_value_t = 1)]
    cpu: usize,
    /// Memory per pod (request = limit), a Kubernetes quantity such as `1Gi` or `512Mi`.
    #[arg(long, default_value = "1Gi")]
    memory: String,
    /// Retries per index after an engine error or a lost pod (`backoffLimitPerIndex`).
    #[arg(long, default_value_t = 3)]
    retries: u32,
    /// Fail the whole Job once more than this many indices failed (`maxFailedIndexes`;
    /// default: the shard count, never early). Exit 3 counts as a failed index.
    #[arg(long)]
    max_failed_indexes: Option<u64>,
    /// Seconds a finished Job is kept before Kubernetes deletes it with its pods
    /// (`ttlSecondsAfterFinished`; `none` keeps it).
    #[arg(long, default_value = "604800")]
    ttl: String,
    /// When the node pulls the image (`imagePullPolicy`).
    #[arg(long, default_value = "IfNotPresent", value_parser = ["Always", "IfNotPresent", "Never"])]
    pull: String,
    /// User and group id the pods run as (non-root; also the volume's `fsGroup`).
    #[arg(long, default_value_t = 1000)]
    uid: u32,
    /// Where the pods find the sweep's input files.
    #[arg(long, value_enum, default_value_t = InputsFrom::Configmap)]
    inputs: InputsFrom,
    /// Where the input ConfigMap is mounted in the pods (absolute).
    #[arg(long, default_value = "/gearsweep-inputs")]
    inputs_mount: String,
    /// Job name (default `gearsweep-` + the sweep name, as a DNS label).
    #[arg(long)]
    name: Option<String>,
    /// Write the manifest to FILE instead of stdout.
    #[arg(long = "manifest", visible_alias = "output", value_name = "FILE")]
    output: Option<PathBuf>,
}

/// A DNS-1123 label (lowercase alphanumerics and `-`, ≤ 63, alphanumeric at both ends).
fn is_dns_label(s: &str) -> bool {
    !s.is_empty()
        && s.len() <= 63
        && s.bytes()
            .all(|b| b.is_ascii_lowercase() || b.is_ascii_digit() || b == b'-')
        && !s.starts_with('-')
        && !s.ends_with('-')
}

/// `gearsweep-` + the sweep name lowered to a DNS label (other characters → `-`), at most 63
/// characters.
pub(crate) fn job_name(sweep_name: &str) -> String {
    let mut s = String::from("gearsweep-");
    for c in sweep_name.chars() {
        let c = c.to_ascii_lowercase();
        if c.is_ascii_lowercase() || c.is_ascii_digit() {
            s.push(c);
        } else if !s.ends_with('-') {
            s.push('-');
        }
    }
    s.truncate(63);
    s.trim_end_matches('-').to_string()
}

/// A Kubernetes quantity as accepted for memory: a positive decimal number with an optional
/// binary (`Ki`…`Ei`) or decimal (`k`, `M`, `G`, `T`, `P`, `E`) suffix.
fn is_memory_quantity(s: &str) -> bool {
    const SUFFIXES: [&str; 12] = [
        "Ki", "Mi", "Gi", "Ti", "Pi", "Ei", "k", "M", "G", "T", "P", "E",
    ];
    let num = SUFFIXES
        .iter()
        .find_map(|suf| s.strip_suffix(suf))
        .unwrap_or(s);
    !num.is_empty()
        && num.bytes().all(|b| b.is_ascii_digit() || b == b'.')
        && num.bytes().filter(|&b| b == b'.').count() <= 1
        && num.bytes().any(|b| b.is_ascii_digit() && b != b'0')
}

/// A path as the pods see it: relative paths stay relative to the mount (the working
/// directory), absolute ones are kept.
fn pod_path(p: &Path) -> Result<String, Failure> {
    p.to_str()
        .map(str::to_string)
        .ok_or_else(|| Failure::Input(format!("{}: not a UTF-8 path", p.display())))
}

/// Text for a comment line.
fn one_line(s: &str) -> String {
    s.chars()
        .map(|c| if c.is_control() { ' ' } else { c })
        .collect()
}

/// Where the pods find the sweep's input files.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub(crate) enum InputsFrom {
    /// In a ConfigMap written beside the Job (the files planning the sweep reads), mounted
    /// read-only at `--inputs-mount`.
    Configmap,
    /// Already on the shared volume, at the same relative paths as here.
    Volume,
}

/// The manifest's contents, checked.
#[derive(Debug)]
pub(crate) struct Manifest<'a> {
    pub name: &'a str,
    pub sweep_name: &'a str,
    pub total: u64,
    pub shards: u64,
    pub parallel: u64,
    pub image: &'a str,
    pub pull: &'a str,
    pub pvc: &'a str,
    pub mount: &'a str,
    pub cpu: usize,
    pub memory: &'a str,
    pub retries: u32,
    pub max_failed: u64,
    pub ttl: Option<u32>,
    pub uid: u32,
    /// The sweep file as the pod reads it.
    pub sweep: &'a str,
    pub out: &'a str,
    /// The ConfigMap of input files and where it is mounted, with `--inputs configmap`.
    pub inputs: Option<(&'a inputs::InputFiles, &'a str)>,
}

fn labels() -> BTreeMap<String, String> {
    BTreeMap::from([
        (
            "app.kubernetes.io/name".to_string(),
            "gearsweep".to_string(),
        ),
        (
            "app.kubernetes.io/component".to_string(),
            "sweep".to_string(),
        ),
    ])
}

const CONTAINER: &str = "gearsweep";

impl Manifest<'_> {
    fn inputs_name(&self) -> String {
        let mut n = format!("{}-inputs", self.name);
        n.truncate(253);
        n
    }

    fn policy(&self) -> m::PodFailurePolicy {
        let exit = |action, code| m::PodFailureRule {
            action,
            on_exit_codes: Some(m::OnExitCodes {
                container_name: CONTAINER.into(),
                operator: "In",
                values: vec![code],
            }),
            on_pod_conditions: vec![],
        };
        m::PodFailurePolicy {
            rules: vec![
                exit("FailJob", 2),
                exit("FailIndex", 3),
                m::PodFailureRule {
                    action: "Ignore",
                    on_exit_codes: None,
                    on_pod_conditions: vec![m::PodCondition {
                        kind: "DisruptionTarget",
                        status: "True",
                    }],
                },
            ],
        }
    }

    fn container(&self) -> m::Container {
        let shards = self.shards.to_string();
        let cpu = self.cpu.to_string();
        let command = [
            "gearsweep",
            "run",
            self.sweep,
            "--out",
            self.out,
            "--shards",
            &shards,
            "--threads",
            &cpu,
        ]
        .map(str::to_string)
        .to_vec();
        let res = BTreeMap::from([("cpu", cpu.clone()), ("memory", self.memory.to_string())]);
        let mut volume_mounts = vec![m::VolumeMount {
            name: "data".into(),
            mount_path: self.mount.into(),
            read_only: false,
        }];
        if let Some((_, at)) = self.inputs {
            volume_mounts.push(m::VolumeMount {
                name: "inputs".into(),
                mount_path: at.into(),
                read_only: true,
            });
        }
        m::Container {
            name: CONTAINER.into(),
            image: self.image.into(),
            image_pull_policy: self.pull.into(),
            working_dir: self.mount.into(),
            command,
            resources: m::Resources {
                requests: res.clone(),
                limits: res,
            },
            security_context: m::ContainerSecurityContext {
                allow_privilege_escalation: false,
                read_only_root_filesystem: true,
                capabilities: m::Capabilities { drop: vec!["ALL"] },
            },
            volume_mounts,
        }
    }

    fn job(&self) -> m::Job {
        let mut volumes = vec![m::Volume {
            name: "data".into(),
            persistent_volume_claim: Some(m::ClaimRef {
                claim_name: self.pvc.into(),
            }),
            config_map: None,
        }];
        if let Some((files, _)) = self.inputs {
            volumes.push(m::Volume {
                name: "inputs".into(),
                persistent_volume_claim: None,
                config_map: Some(m::ConfigMapRef {
                    name: self.inputs_name(),
                    items: files.items(),
                }),
            });
        }
        let annotations = BTreeMap::from([
            (
                "gearsweep/sweep".to_string(),
                self.sweep_name.chars().take(200).collect(),
            ),
            ("gearsweep/total-runs".to_string(), self.total.to_string()),
            ("gearsweep/shards".to_string(), self.shards.to_string()),
        ]);
        m::Job {
            api_version: "batch/v1",
            kind: "Job",
            metadata: m::Meta {
                name: self.name.into(),
                labels: labels(),
                annotations,
            },
            spec: m::JobSpec {
                completion_mode: "Indexed",
                completions: self.shards,
                parallelism: self.parallel,
                backoff_limit_per_index: self.retries,
                max_failed_indexes: self.max_failed,
                ttl_seconds_after_finished: self.ttl,
                pod_failure_policy: self.policy(),
                template: m::PodTemplate {
                    metadata: m::TemplateMeta { labels: labels() },
                    spec: m::PodSpec {
                        restart_policy: "Never",
                        security_context: m::PodSecurityContext {
                            run_as_non_root: true,
                            run_as_user: self.uid,
                            run_as_group: self.uid,
                            fs_group: self.uid,
                            seccomp_profile: m::SeccompProfile {
                                kind: "RuntimeDefault",
                            },
                        },
                        containers: vec![self.container()],
                        volumes,
                    },
                },
            },
        }
    }

    pub(crate) fn render(&self) -> String {
        let shards = self.shards;
        let out = one_line(self.out);
        let mut s = format!(
            r#"# gearsweep sweep `{sweep_name}`: {total} runs in {shards} shards, one Indexed Job completion per shard.
# Written by `gearsweep k8s`; create with `kubectl apply -f THIS_FILE`. Each pod runs shard
# $JOB_COMPLETION_INDEX of {shards} into the shared folder {out} on the volume {pvc}
# (ReadWriteMany), mounted at {mount}, the pods' working directory, as user {uid} (fsGroup
# {uid}: the volume must let that group write). A retried or duplicated index resumes
# harmlessly; `gearsweep status {out} --shards {shards}` lists the shards still to run.
# Exit 2 (bad input) fails the job, exit 3 (some runs failed, recorded as rows) fails the
# index without a retry, other failures (75: interrupted by SIGTERM) are retried up to
# {retries} times per index; disruptions (eviction, preemption) are not counted.
# Needs Kubernetes >= 1.29 (backoffLimitPerIndex, maxFailedIndexes, action FailIndex).
"#,
            sweep_name = one_line(self.sweep_name),
            total = self.total,
            pvc = self.pvc,
            mount = self.mount,
            uid = self.uid,
            retries = self.retries,
        );
        if let Some((files, at)) = self.inputs {
            let _ = writeln!(
                s,
                "# The sweep's input files travel in the ConfigMap {}, mounted read-only at {at}.",
                self.inputs_name()
            );
            let cm = m::ConfigMap {
                api_version: "v1",
                kind: "ConfigMap",
                metadata: m::Meta {
                    name: self.inputs_name(),
                    labels: labels(),
                    annotations: BTreeMap::new(),
                },
                data: files
                    .items()
                    .into_iter()
                    .zip(&files.files)
                    .map(|(k, (_, text))| (k.key, text.clone()))
                    .collect(),
            };
            s.push_str(&m::yaml(&cm));
            s.push_str(
                "---
",
            );
        }
        s.push_str(&m::yaml(&self.job()));
        s
    }
}

/// `ttlSecondsAfterFinished` and `maxFailedIndexes` from the flags.
fn retention(a: &K8sArgs) -> Result<(Option<u32>, u64), Failure> {
    let ttl = match a.ttl.as_str() {
        "none" => None,
        t => Some(t.parse::<u32>().map_err(|_| {
            Failure::Input(format!(
                "--ttl `{}`: expected seconds (e.g. 86400) or `none`",
                t.escape_debug()
            ))
        })?),
    };
    let max_failed = a.max_failed_indexes.unwrap_or(a.shards);
    if max_failed > a.shards {
        return Err(Failure::Input(format!(
            "--max-failed-indexes {max_failed}: at most the shard count {}",
            a.shards
        )));
    }
    Ok((ttl, max_failed))
}

/// `--shards`, `--parallel`, `--cpu`, `--image` and `--memory` checked; the parallel pods
/// asked for (default: one per shard).
fn check_pod_flags(a: &K8sArgs) -> Result<u64, Failure> {
    // Kubernetes caps completions of an Indexed Job at 100 000.
    if a.shards > 100_000 {
        return Err(Failure::Input(format!(
            "--shards {}: an Indexed Job holds at most 100000 completions",
            a.shards
        )));
    }
    let parallel = a.parallel.unwrap_or(a.shards);
    if parallel == 0 || a.cpu == 0 {
        return Err(Failure::Input("--parallel and --cpu must be ≥ 1".into()));
    }
    if a.image.trim().is_empty() || a.image.chars().any(char::is_whitespace) {
        return Err(Failure::Input(format!(
            "--image `{}`: expected an image reference such as `ghcr.io/org/gearsweep:0.1`",
            a.image
        )));
    }
    if !is_memory_quantity(&a.memory) {
        return Err(Failure::Input(format!(
            "--memory `{}`: expected a Kubernetes quantity such as `1Gi`, `512Mi` or `2G`",
            a.memory
        )));
    }
    Ok(parallel)
}

/// `--mount`, `--inputs-mount`, `--uid` and `--pvc` checked.
fn check_volume_flags(a: &K8sArgs) -> Result<(), Failure> {
    if !a.mount.starts_with('/') || !a.inputs_mount.starts_with('/') || a.mount == a.inputs_mount {
        return Err(Failure::Input(format!(
            "--mount `{}` / --inputs-mount `{}`: two different absolute paths in the pod",
            a.mount, a.inputs_mount
        )));
    }
    if a.uid == 0 {
        return Err(Failure::Input(
            "--uid 0: the pods run as a non-root user".into(),
        ));
    }
    if !a.mount.starts_with('/') {
        return Err(Failure::Input(format!(
            "--mount `{}`: must be an absolute path in the pod",
            a.mount
        )));
    }
    // A claim name is a DNS subdomain; the labels we need are a subset of it.
    if a.pvc.len() > 253
        || !a.pvc.split('.').all(is_dns_label)
        || a.pvc.split('.').any(str::is_empty)
    {
        return Err(Failure::Input(format!(
            "--pvc `{}`: not a valid claim name (lowercase letters, digits, `-` and `.`)",
            a.pvc
        )));
    }
    Ok(())
}

/// The Job name: `--name` (a DNS label), else one made from the sweep's name `sweep_name`.
fn job_name_flag(a: &K8sArgs, sweep_name: &str) -> Result<String, Failure> {
    match &a.name {
        Some(n) if is_dns_label(n) => Ok(n.clone()),
        Some(n) => Err(Failure::Input(format!(
            "--name `{n}`: a Job name must be a DNS label (lowercase letters, digits and `-`, at most 63)"
        ))),
        None => Ok(job_name(sweep_name)),
    }
}

/// `--mount` and `--inputs-mount` hold no control character and no `:`.
fn check_mount_chars(a: &K8sArgs) -> Result<(), Failure> {
    for (flag, p) in [("--mount", &a.mount), ("--inputs-mount", &a.inputs_mount)] {
        if p.chars().any(char::is_control) || p.contains(':') {
            return Err(Failure::Input(format!(
                "--{} `{}`: a mount path holds no control character and no `:`",
                flag.trim_start_matches('-'),
                p.escape_debug()
            )));
        }
    }
    Ok(())
}

/// The manifest `text` into the file `output` (its path on stdout, the `kubectl apply`
/// command on stderr), else onto stdout (a closed stdout ends the process with status 0).
fn write_manifest(output: Option<&Path>, text: &str) -> Result<(), Failure> {
    match output {
        Some(p) => {
            std::fs::write(p, text)
                .map_err(|e| Failure::Engine(anyhow::anyhow!("{}: {e}", p.display())))?;
            outln!("{}", p.display());
            eprintln!("create with: kubectl apply -f {}", p.display());
        }
        None => {
            use std::io::Write as _;
            if std::io::stdout().write_all(text.as_bytes()).is_err() {
                std::process::exit(0);
            }
        }
    }
    Ok(())
}

pub(crate) fn run(a: &K8sArgs) -> Result<(), Failure> {
    // Validate the sweep now, so a bad file fails here and not in every pod.
    let plan = crate::cli::load_sharded(&a.sweep, a.shards)?;
    let parallel = check_pod_flags(a)?;
    check_volume_flags(a)?;
    let name = job_name_flag(a, plan.name())?;
    let (ttl, max_failed) = retention(a)?;
    check_mount_chars(a)?;
    let files = match a.inputs {
        InputsFrom::Configmap => Some(inputs::InputFiles::collect(&a.sweep)?),
        InputsFrom::Volume => None,
    };
    let sweep = match &files {
        Some(f) => format!("{}/{}", a.inputs_mount.trim_end_matches('/'), f.files[0].0),
        None => pod_path(&a.sweep)?,
    };
    let out = pod_path(&a.out)?;
    let text = Manifest {
        name: &name,
        sweep_name: plan.name(),
        total: plan.total(),
        shards: a.shards,
        parallel: parallel.min(a.shards),
        image: &a.image,
        pull: &a.pull,
        pvc: &a.pvc,
        mount: &a.mount,
        cpu: a.cpu,
        memory: &a.memory,
        retries: a.retries,
        max_failed,
        ttl,
        uid: a.uid,
        sweep: &sweep,
        out: &out,
        inputs: files.as_ref().map(|f| (f, a.inputs_mount.as_str())),
    }
    .render();
    write_manifest(a.output.as_deref(), &text)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_and_quantities() {
        assert_eq!(job_name("Paper Fig.12"), "gearsweep-paper-fig-12");
        assert_eq!(job_name(&"x".repeat(100)).len(), 63);
        assert!(is_dns_label(&job_name("--a--")));
        assert!(is_memory_quantity("1Gi") && is_memory_quantity("512Mi"));
        assert!(is_memory_quantity("2G") && is_memory_quantity("1.5Gi"));
        assert!(!is_memory_quantity("Gi") && !is_memory_quantity("0Mi"));
        assert!(!is_memory_quantity("1 Gi") && !is_memory_quantity("1GB"));
        assert!(!is_dns_label("A") && !is_dns_label("a-") && !is_dns_label(""));
    }

    #[test]
    fn the_inputs_are_what_planning_reads_under_their_common_folder() {
        // tests/data/ci-small.toml names ../../sweeps/systems/paper-l-ring.toml, which names
        // paper-l-ring-modes.csv beside it: the common folder is the repository's root.
        let f = inputs::InputFiles::collect(Path::new("tests/data/ci-small.toml")).unwrap();
        let paths: Vec<&str> = f.files.iter().map(|(p, _)| p.as_str()).collect();
        assert_eq!(
            paths,
            [
                "tests/data/ci-small.toml",
                "sweeps/systems/paper-l-ring.toml",
                "sweeps/systems/paper-l-ring-modes.csv"
            ]
        );
        let items = f.items();
        assert_eq!(items[1].key, "f1-paper-l-ring.toml");
        assert_eq!(items[2].path, "sweeps/systems/paper-l-ring-modes.csv");
        let text = std::fs::read_to_string("sweeps/systems/paper-l-ring-modes.csv").unwrap();
        assert_eq!(f.files[2].1, text);
    }
}
