//! The sbatch array script of `gearsweep slurm`, built from checked values: no value may hold
//! a control character (so none can end a line), and each is written in the one form its place
//! needs — shell words single-quoted, `#SBATCH` values backslash-escaped the way sbatch's
//! directive parser reads them, comment text escaped — so no value can run as a command or
//! add a directive. The user's prelude lines are the one place meant to run as written.
//!
//! The task's shell runs `gearsweep run` as a child and forwards the early-warning signal
//! (`#SBATCH --signal=B:SIG@N`, sent to the batch shell N seconds before the time limit) and
//! SIGTERM to it; the run commits every finished run and exits 75 (interrupted), and after the
//! warning the shell requeues its own task (`scontrol requeue $SLURM_JOB_ID`), which resumes
//! the shard. SIGTERM alone (scancel, or the limit reached without a warning) is not requeued.

use std::fmt::Write as _;

/// Why a value cannot go into the script.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[non_exhaustive]
pub(crate) enum ScriptError {
    /// A value holds a control character (newline, carriage return, tab, NUL, escape, …).
    #[error(
        "{flag} `{}`: holds a control character ({}); a value of the batch script must be one line of printable text",
        .value.escape_debug(),
        .found.escape_debug()
    )]
    ControlChar {
        flag: String,
        value: String,
        found: char,
    },
    /// A value that is not in its documented form.
    #[error("{flag} `{}`: {rule}", .value.escape_debug())]
    Form {
        flag: String,
        value: String,
        rule: String,
    },
}

/// Refuse a value with a control character; `flag` names where it came from.
pub(crate) fn one_line(flag: &str, value: &str) -> Result<(), ScriptError> {
    match value.chars().find(|c| c.is_control()) {
        Some(found) => Err(ScriptError::ControlChar {
            flag: flag.into(),
            value: value.into(),
            found,
        }),
        None => Ok(()),
    }
}

fn form(flag: &str, value: &str, rule: &str) -> ScriptError {
    ScriptError::Form {
        flag: flag.into(),
        value: value.into(),
        rule: rule.into(),
    }
}

/// A POSIX shell word that stands for `s` exactly: single-quoted, each `'` written `'\''`.
pub(crate) fn shell_word(s: &str) -> String {
    format!("'{}'", s.replace('\'', "'\\''"))
}

/// A value of an `#SBATCH` line as sbatch reads it: sbatch splits a directive line at
/// whitespace outside quotes, strips `"…"` and `'…'` quotes, drops backslashes and ends the
/// line at an unquoted `#`. So a value with whitespace, a quote or `#` is written in the quotes
/// it does not hold; a value holding a backslash, or both quotes, cannot be written (checked
/// on Slurm 22.05 with `sbatch` and `scontrol show job`).
pub(crate) fn directive_value(flag: &str, s: &str) -> Result<String, ScriptError> {
    one_line(flag, s)?;
    if s.contains('\\') {
        return Err(form(
            flag,
            s,
            "holds a backslash, which sbatch drops from an #SBATCH line",
        ));
    }
    if !s
        .chars()
        .any(|c| c.is_whitespace() || matches!(c, '"' | '\'' | '#'))
    {
        Ok(s.to_string())
    } else if !s.contains('"') {
        Ok(format!("\"{s}\""))
    } else if !s.contains('\'') {
        Ok(format!("'{s}'"))
    } else {
        Err(form(
            flag,
            s,
            "holds both quote characters, which an #SBATCH line cannot carry",
        ))
    }
}

/// An `#SBATCH` line: `--NAME` or `--NAME=VALUE` with the value written by
/// [`directive_value`].
fn directive(flag: &str, option: &str) -> Result<String, ScriptError> {
    Ok(match option.split_once('=') {
        Some((name, value)) => format!("#SBATCH {name}={}\n", directive_value(flag, value)?),
        None => format!("#SBATCH {}\n", directive_value(flag, option)?),
    })
}

/// A Slurm file-name pattern for the literal text `s` (`%` is Slurm's pattern character,
/// `%%` a literal `%`).
pub(crate) fn literal_pattern(s: &str) -> String {
    s.replace('%', "%%")
}

/// A Slurm time limit (`--time`): `M`, `M:S`, `H:M:S`, `D-H`, `D-H:M` or `D-H:M:S` (Slurm's
/// forms; minutes and seconds after a `:` below 60, hours after a `-` below 24), or
/// `UNLIMITED`/`INFINITE`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub(crate) struct TimeLimit {
    text: String,
    /// The limit in seconds; `None` for no limit.
    pub seconds: Option<u64>,
}

impl TimeLimit {
    pub(crate) fn parse(s: &str) -> Result<Self, ScriptError> {
        one_line("--time", s)?;
        let bad = || {
            form(
                "--time",
                s,
                "expected a Slurm time limit: MINUTES, MM:SS, HH:MM:SS, DAYS-HH, DAYS-HH:MM or DAYS-HH:MM:SS (e.g. 02:00:00, 1-12:00:00), or UNLIMITED",
            )
        };
        if s.eq_ignore_ascii_case("unlimited") || s.eq_ignore_ascii_case("infinite") {
            return Ok(Self {
                text: s.into(),
                seconds: None,
            });
        }
        let num = |t: &str| -> Option<u64> {
            (!t.is_empty() && t.len() <= 9 && t.bytes().all(|b| b.is_ascii_digit()))
                .then(|| t.parse().ok())
                .flatten()
        };
        let (days, rest) = match s.split_once('-') {
            Some((d, r)) => (Some(num(d).ok_or_else(bad)?), r),
            None => (None, s),
        };
        let parts: Vec<u64> = rest
            .split(':')
            .map(num)
            .collect::<Option<_>>()
            .ok_or_else(bad)?;
        let below = |v: u64, n: u64| if v < n { Ok(v) } else { Err(bad()) };
        let seconds = match (days, parts.as_slice()) {
            (None, [m]) => m * 60,
            (None, [m, sec]) => m * 60 + below(*sec, 60)?,
            (None, [h, m, sec]) => h * 3600 + below(*m, 60)? * 60 + below(*sec, 60)?,
            (Some(d), [h]) => d * 86_400 + below(*h, 24)? * 3600,
            (Some(d), [h, m]) => d * 86_400 + below(*h, 24)? * 3600 + below(*m, 60)? * 60,
            (Some(d), [h, m, sec]) => {
                d * 86_400 + below(*h, 24)? * 3600 + below(*m, 60)? * 60 + below(*sec, 60)?
            }
            _ => return Err(bad()),
        };
        Ok(Self {
            text: s.into(),
            // Slurm reads a limit of 0 as "no limit".
            seconds: (seconds > 0).then_some(seconds),
        })
    }
}

/// A Slurm memory size (`--mem`): a whole number with an optional unit `K`, `M` (the
/// default), `G` or `T`; `0` asks for all of a node's memory.
pub(crate) fn check_mem(s: &str) -> Result<(), ScriptError> {
    one_line("--mem", s)?;
    let num = s.strip_suffix(['K', 'M', 'G', 'T']).unwrap_or(s);
    if num.is_empty() || num.len() > 12 || !num.bytes().all(|b| b.is_ascii_digit()) {
        return Err(form(
            "--mem",
            s,
            "expected a Slurm memory size: a whole number with an optional unit K, M, G or T (e.g. 4G, 1500M)",
        ));
    }
    Ok(())
}

/// The early warning before the time limit (`--signal SIG@SECONDS`): which signal the batch
/// shell gets, and how many seconds before the limit.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct Warning {
    /// `USR1` or `USR2`.
    pub signal: &'static str,
    /// Seconds before the limit (Slurm sends it up to a minute earlier than asked).
    pub seconds: u32,
}

impl Warning {
    /// `USR1@120`, `USR2@300` (`SIG` also written `SIGUSR1`, and `B:` accepted in front, as
    /// in sbatch's own option).
    pub(crate) fn parse(s: &str) -> Result<Self, ScriptError> {
        one_line("--signal", s)?;
        let bad = || {
            form(
                "--signal",
                s,
                "expected SIGNAL@SECONDS with SIGNAL USR1 or USR2 and 1 ≤ SECONDS ≤ 65535, e.g. USR1@120, or `none`",
            )
        };
        let t = s.strip_prefix("B:").unwrap_or(s);
        let (sig, secs) = t.split_once('@').ok_or_else(bad)?;
        let signal = match sig.strip_prefix("SIG").unwrap_or(sig) {
            "USR1" => "USR1",
            "USR2" => "USR2",
            _ => return Err(bad()),
        };
        let seconds: u32 = secs.parse().map_err(|_| bad())?;
        if !(1..=65_535).contains(&seconds) || secs.starts_with('+') {
            return Err(bad());
        }
        Ok(Self { signal, seconds })
    }

    /// The default for a time limit of `limit` seconds: two minutes before it, or a quarter
    /// of a limit shorter than eight minutes (at least 10 s).
    pub(crate) fn default_for(limit: u64) -> Self {
        let seconds = if limit >= 480 {
            120
        } else {
            (limit / 4).max(10)
        };
        Self {
            signal: "USR1",
            seconds: seconds as u32,
        }
    }
}

/// Options the script writes itself; `--sbatch` may not set them (they carry the resume and
/// requeue logic, or have a flag of their own).
const OWN_OPTIONS: [&str; 15] = [
    "array",
    "output",
    "error",
    "open-mode",
    "requeue",
    "no-requeue",
    "ntasks",
    "cpus-per-task",
    "partition",
    "time",
    "mem",
    "signal",
    "wrap",
    "job-name",
    "parsable",
];

/// A pass-through sbatch option (`--sbatch=--account=proj`): the long form `--NAME` or
/// `--NAME=VALUE` (NAME of lowercase letters, digits and `-`), none of [`OWN_OPTIONS`].
pub(crate) fn check_extra(s: &str) -> Result<(), ScriptError> {
    one_line("--sbatch", s)?;
    let name = s
        .strip_prefix("--")
        .map(|t| t.split_once('=').map_or(t, |(n, _)| n));
    let Some(name) = name.filter(|n| {
        !n.is_empty()
            && n.bytes()
                .all(|b| b.is_ascii_lowercase() || b.is_ascii_digit() || b == b'-')
    }) else {
        return Err(form(
            "--sbatch",
            s,
            "expected a long sbatch option, --NAME or --NAME=VALUE, e.g. --account=proj or --qos=normal",
        ));
    };
    if OWN_OPTIONS.contains(&name) {
        return Err(form(
            "--sbatch",
            s,
            &format!(
                "the script sets --{name} itself{}",
                match name {
                    "partition" | "time" | "mem" | "signal" | "array" => " (use its own flag)",
                    "cpus-per-task" | "ntasks" => " (use --threads)",
                    _ => "",
                }
            ),
        ));
    }
    Ok(())
}

/// Everything the script holds. Build it with checked values (see [`super::run`]); rendering
/// cannot fail.
#[derive(Debug, Clone)]
pub(crate) struct Script {
    /// The sweep's name (shown in a comment, escaped).
    pub sweep_name: String,
    pub total: u64,
    pub shards: u64,
    /// `--array` list (`0-7`, `1,3-4`), checked against the shard count.
    pub array: String,
    pub parallel: Option<u64>,
    /// Job name (sanitised to `[A-Za-z0-9._-]`).
    pub job_name: String,
    /// Folder of the per-task logs.
    pub logs: String,
    pub threads: usize,
    pub partition: Option<String>,
    pub time: Option<TimeLimit>,
    pub mem: Option<String>,
    pub warning: Option<Warning>,
    /// Requeues after the warning, at most ($SLURM_RESTART_COUNT counts them).
    pub max_requeues: u32,
    /// Pass-through sbatch options, checked by [`check_extra`].
    pub extra: Vec<String>,
    /// Shell lines run before the sweep (module load, environment), one line each.
    pub prelude: Vec<String>,
    /// Absolute paths: binary, sweep file, dataset folder.
    pub exe: String,
    pub sweep: String,
    pub out: String,
}

/// `gearsweep-` + the sweep name with every character outside `[A-Za-z0-9._-]` as `_`.
pub(crate) fn job_name(sweep_name: &str) -> String {
    let mut s = String::from("gearsweep-");
    s.extend(sweep_name.chars().take(100).map(|c| {
        if c.is_ascii_alphanumeric() || matches!(c, '.' | '_' | '-') {
            c
        } else {
            '_'
        }
    }));
    s
}

impl Script {
    fn directives(&self, s: &mut String) -> Result<(), ScriptError> {
        let throttle = self.parallel.map(|p| format!("%{p}")).unwrap_or_default();
        let log = format!("{}/slurm-%A_%a.out", literal_pattern(&self.logs));
        let lines = [
            ("--out", format!("--job-name={}", self.job_name)),
            ("--array", format!("--array={}{throttle}", self.array)),
            ("--out", format!("--output={log}")),
            ("--out", "--open-mode=append".to_string()),
            ("--out", "--requeue".to_string()),
            ("--threads", "--ntasks=1".to_string()),
            ("--threads", format!("--cpus-per-task={}", self.threads)),
        ];
        for (flag, line) in lines {
            s.push_str(&directive(flag, &line)?);
        }
        if let Some(p) = &self.partition {
            s.push_str(&directive("--partition", &format!("--partition={p}"))?);
        }
        if let Some(t) = &self.time {
            s.push_str(&directive("--time", &format!("--time={}", t.text))?);
        }
        if let Some(m) = &self.mem {
            s.push_str(&directive("--mem", &format!("--mem={m}"))?);
        }
        if let Some(w) = &self.warning {
            let v = format!("--signal=B:{}@{}", w.signal, w.seconds);
            s.push_str(&directive("--signal", &v)?);
        }
        for e in &self.extra {
            s.push_str(&directive("--sbatch", e)?);
        }
        Ok(())
    }

    /// The script's text; an error names a value an `#SBATCH` line cannot carry.
    pub(crate) fn render(&self) -> Result<String, ScriptError> {
        let mut s = String::from("#!/bin/bash\n");
        let _ = writeln!(
            s,
            "# gearsweep sweep \"{}\": {} runs in {} shards, one array task per shard.",
            self.sweep_name.escape_debug(),
            self.total,
            self.shards
        );
        s.push_str(HEADER);
        self.directives(&mut s)?;
        s.push_str("set -uo pipefail\n");
        if !self.prelude.is_empty() {
            s.push_str(
                "# The prelude (`gearsweep slurm --prelude`), run as written:\nprelude() {\n",
            );
            for l in &self.prelude {
                let _ = writeln!(s, "{l}");
            }
            s.push_str("}\nprelude || { echo \"gearsweep: the prelude failed (status $?)\" >&2; exit 1; }\n");
        }
        let _ = writeln!(s, "exe={}", shell_word(&self.exe));
        let _ = writeln!(s, "sweep={}", shell_word(&self.sweep));
        let _ = writeln!(s, "out={}", shell_word(&self.out));
        let _ = writeln!(s, "shards={}", self.shards);
        let _ = writeln!(s, "threads=${{SLURM_CPUS_PER_TASK:-{}}}", self.threads);
        let _ = writeln!(s, "max_requeues={}", self.max_requeues);
        let warn = self.warning.map_or("none", |w| w.signal);
        let _ = writeln!(s, "warning={warn}");
        s.push_str(BODY);
        Ok(s)
    }
}

const HEADER: &str = "\
# Written by `gearsweep slurm`; submit with `sbatch THIS_FILE`. Requeue-safe: a task rerun
# resumes its shard. Before the time limit (--signal) a task commits its finished runs and
# requeues itself; `gearsweep slurm … --missing` resubmits what is still to run.
";

/// The task: a progress line, the run as a child with the signals forwarded, the requeue.
const BODY: &str = r#"task="${SLURM_ARRAY_JOB_ID:-?}_${SLURM_ARRAY_TASK_ID:-?}"
echo "gearsweep: task $task (job ${SLURM_JOB_ID:-?}, restart ${SLURM_RESTART_COUNT:-0}) on $(hostname): shard ${SLURM_ARRAY_TASK_ID:-?} of $shards, $threads threads" >&2
# The traps are set before the run starts, so no signal finds the shell without them.
warned=0
child=
trap 'warned=1; [ -n "$child" ] && kill -USR1 "$child" 2>/dev/null' USR1 USR2
trap '[ -n "$child" ] && kill -TERM "$child" 2>/dev/null' TERM
"$exe" run "$sweep" --out "$out" --shards "$shards" --threads "$threads" &
child=$!
# `wait` returns early when a trapped signal arrives: wait until the run has ended, then take
# its status (bash keeps it).
while kill -0 "$child" 2>/dev/null; do wait "$child"; done
wait "$child"
rc=$?
echo "gearsweep: task $task: run exited with status $rc" >&2
if [ "$rc" -eq 75 ] && [ "$warned" -eq 1 ] && [ "$warning" != none ]; then
    if [ "${SLURM_RESTART_COUNT:-0}" -lt "$max_requeues" ]; then
        echo "gearsweep: task $task: stopped before the time limit, finished runs committed; requeueing" >&2
        scontrol requeue "${SLURM_JOB_ID:?}" && exit 0
        echo "gearsweep: task $task: scontrol requeue failed; resubmit with gearsweep slurm --missing" >&2
    else
        echo "gearsweep: task $task: requeued $max_requeues times already; resubmit with gearsweep slurm --missing" >&2
    fi
fi
exit "$rc"
"#;
