//! `gearsweep k8s SWEEP --out DIR --shards N [--parallel P] --image IMG [--pvc NAME]
//! [--mount PATH] [--cpu C] [--memory M] [--retries R] [--name NAME] [-o FILE]`: write a
//! Kubernetes Indexed Job manifest (batch/v1) that runs shard `$JOB_COMPLETION_INDEX` of N.
//!
//! The pods see one shared volume (a ReadWriteMany PersistentVolumeClaim) mounted at `--mount`,
//! which is also their working directory, so relative SWEEP and DIR paths mean on the volume
//! what they mean here (copy the sweep file and the files it names onto the volume at the same
//! relative paths). The shard count is written into the command (`--shards N`); the index comes
//! from `JOB_COMPLETION_INDEX`, which Kubernetes sets in every pod of an Indexed Job.
//!
//! Retry policy: `backoffLimitPerIndex` retries an index after an engine error or a lost pod
//! (a rerun resumes; a duplicate execution of an index rewrites identical parts), a
//! `podFailurePolicy` fails the job at once on bad input (exit 2: every index would fail alike),
//! fails just the index on exit 3 (the shard finished; its failed runs are rows, and a retry
//! would not recompute them) and ignores disruptions (preemption, eviction, node drain).
//!
//! YAML is written by hand: every string scalar is a JSON string (a valid YAML double-quoted
//! scalar), so no value can break the structure.

use std::path::{Path, PathBuf};

use crate::cli::Failure;

/// Arguments of `k8s`.
#[derive(Debug, clap::Args)]
pub(crate) struct K8sArgs {
    /// Sweep file (TOML), validated here; the pods read it at the same path on the volume.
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
    s.replace(['\n', '\r'], " ")
}

/// A YAML scalar that cannot be misread: a JSON string.
fn q(s: &str) -> String {
    serde_json::to_string(s).expect("strings serialise")
}

/// The manifest's contents.
#[derive(Debug)]
pub(crate) struct Manifest<'a> {
    pub name: &'a str,
    pub sweep_name: &'a str,
    pub total: u64,
    pub shards: u64,
    pub parallel: u64,
    pub image: &'a str,
    pub pvc: &'a str,
    pub mount: &'a str,
    pub cpu: usize,
    pub memory: &'a str,
    pub retries: u32,
    pub sweep: &'a str,
    pub out: &'a str,
}

impl Manifest<'_> {
    pub(crate) fn render(&self) -> String {
        let command: Vec<String> = [
            "gearsweep",
            "run",
            self.sweep,
            "--out",
            self.out,
            "--shards",
            &self.shards.to_string(),
            "--threads",
            &self.cpu.to_string(),
        ]
        .iter()
        .map(|s| q(s))
        .collect();
        let label = q(&self.sweep_name.chars().take(200).collect::<String>());
        format!(
            r#"# gearsweep sweep `{sweep_name}`: {total} runs in {shards} shards, one Indexed Job completion per shard.
# Written by `gearsweep k8s`; create with `kubectl apply -f THIS_FILE`. Each pod runs shard
# $JOB_COMPLETION_INDEX of {shards} into the shared folder {out} on the volume {pvc_c}
# (ReadWriteMany), mounted at {mount_c}, the pods' working directory. A retried or duplicated
# index resumes harmlessly; `gearsweep status {out} --shards {shards}` lists the shards still to
# run. Exit 2 (bad input) fails the job, exit 3 (some runs failed, recorded as rows) fails the
# index without a retry, other failures are retried up to {retries} times per index.
# Needs Kubernetes >= 1.29 (backoffLimitPerIndex, podFailurePolicy action FailIndex).
apiVersion: batch/v1
kind: Job
metadata:
  name: {name}
  labels:
    app.kubernetes.io/name: gearsweep
    app.kubernetes.io/component: sweep
  annotations:
    gearsweep/sweep: {label}
    gearsweep/total-runs: "{total}"
    gearsweep/shards: "{shards}"
spec:
  completionMode: Indexed
  completions: {shards}
  parallelism: {parallel}
  backoffLimitPerIndex: {retries}
  podFailurePolicy:
    rules:
      - action: FailJob
        onExitCodes:
          containerName: gearsweep
          operator: In
          values: [2]
      - action: FailIndex
        onExitCodes:
          containerName: gearsweep
          operator: In
          values: [3]
      - action: Ignore
        onPodConditions:
          - type: DisruptionTarget
  template:
    metadata:
      labels:
        app.kubernetes.io/name: gearsweep
        app.kubernetes.io/component: sweep
    spec:
      restartPolicy: Never
      containers:
        - name: gearsweep
          image: {image}
          workingDir: {mount}
          command: [{command}]
          resources:
            requests:
              cpu: "{cpu}"
              memory: {memory}
            limits:
              cpu: "{cpu}"
              memory: {memory}
          volumeMounts:
            - name: data
              mountPath: {mount}
      volumes:
        - name: data
          persistentVolumeClaim:
            claimName: {pvc}
"#,
            sweep_name = one_line(self.sweep_name),
            total = self.total,
            shards = self.shards,
            out = one_line(self.out),
            pvc_c = self.pvc,
            mount_c = self.mount,
            retries = self.retries,
            name = q(self.name),
            label = label,
            parallel = self.parallel,
            image = q(self.image),
            mount = q(self.mount),
            command = command.join(", "),
            cpu = self.cpu,
            memory = q(self.memory),
            pvc = q(self.pvc),
        )
    }
}

pub(crate) fn run(a: &K8sArgs) -> Result<(), Failure> {
    // Validate the sweep now, so a bad file fails here and not in every pod.
    let plan = crate::cli::load_sharded(&a.sweep, a.shards)?;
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
    let name = match &a.name {
        Some(n) if is_dns_label(n) => n.clone(),
        Some(n) => {
            return Err(Failure::Input(format!(
                "--name `{n}`: a Job name must be a DNS label (lowercase letters, digits and `-`, at most 63)"
            )));
        }
        None => job_name(plan.name()),
    };
    let sweep = pod_path(&a.sweep)?;
    let out = pod_path(&a.out)?;
    let text = Manifest {
        name: &name,
        sweep_name: plan.name(),
        total: plan.total(),
        shards: a.shards,
        parallel: parallel.min(a.shards),
        image: &a.image,
        pvc: &a.pvc,
        mount: &a.mount,
        cpu: a.cpu,
        memory: &a.memory,
        retries: a.retries,
        sweep: &sweep,
        out: &out,
    }
    .render();
    match &a.output {
        Some(p) => {
            std::fs::write(p, &text)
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
}
