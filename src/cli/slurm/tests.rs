//! The generated script against hostile values, one test per field: each value either is
//! refused (a control character, a form Slurm does not take) or arrives where it belongs as
//! data, checked by running the script with bash (a recording stand-in for the binary and for
//! `scontrol`) and by reading its `#SBATCH` lines the way sbatch does.

use std::path::{Path, PathBuf};
use std::process::Command;

use super::script::{
    Script, ScriptError, TimeLimit, Warning, check_extra, check_mem, directive_value, job_name,
    one_line,
};

/// Values that would run `touch PWNED` if pasted into a shell line or a comment.
const HOSTILE: [&str; 6] = [
    "x\ntouch PWNED\n#",
    "x\rtouch PWNED",
    "$(touch PWNED)",
    "`touch PWNED`",
    "'; touch PWNED; '",
    "\"; touch PWNED; \"",
];

/// A stand-in for the gearsweep binary: records its arguments (one per line; no value may
/// hold a newline) and `$GS_PRELUDE`; with `$GS_HOLD` set it waits for USR1/TERM and exits 75,
/// as an interrupted run does.
const FAKE_EXE: &str = r#"#!/bin/bash
printf '%s\n' "$@" > "$GS_REC/args"
printf '%s\n' "${GS_PRELUDE:-}" > "$GS_REC/prelude"
if [ -n "${GS_HOLD:-}" ]; then
  trap 'echo USR1 > "$GS_REC/signal"; exit 75' USR1
  trap 'echo TERM > "$GS_REC/signal"; exit 75' TERM
  touch "$GS_REC/ready"
  for _ in $(seq 1 400); do sleep 0.05; done
  exit 9
fi
exit 0
"#;

/// A stand-in for `scontrol`: records its arguments.
const FAKE_SCONTROL: &str = "#!/bin/bash\nprintf '%s\\n' \"$@\" > \"$GS_REC/scontrol\"\n";

fn executable(path: &Path, text: &str) {
    use std::os::unix::fs::PermissionsExt as _;
    std::fs::write(path, text).unwrap();
    std::fs::set_permissions(path, std::fs::Permissions::from_mode(0o755)).unwrap();
}

struct Bench {
    dir: tempfile::TempDir,
}

impl Bench {
    fn new() -> Self {
        let b = Self {
            dir: tempfile::tempdir().unwrap(),
        };
        std::fs::create_dir_all(b.rec()).unwrap();
        std::fs::create_dir_all(b.path().join("bin")).unwrap();
        executable(&b.path().join("bin/scontrol"), FAKE_SCONTROL);
        b
    }
    fn path(&self) -> &Path {
        self.dir.path()
    }
    fn rec(&self) -> PathBuf {
        self.path().join("rec")
    }
    /// A script with ordinary values, the stand-in binary at `exe_name` in the bench.
    fn script(&self, exe_name: &str) -> Script {
        let exe = self.path().join(exe_name);
        executable(&exe, FAKE_EXE);
        Script {
            sweep_name: "quick".into(),
            total: 16,
            shards: 4,
            array: "0-3".into(),
            parallel: Some(2),
            job_name: job_name("quick"),
            logs: self.path().join("out/.logs").to_str().unwrap().into(),
            threads: 2,
            partition: Some("debug".into()),
            time: Some(TimeLimit::parse("00:10:00").unwrap()),
            mem: Some("2G".into()),
            warning: Some(Warning::default_for(600)),
            max_requeues: 3,
            extra: vec!["--account=proj".into()],
            prelude: vec![],
            exe: exe.to_str().unwrap().into(),
            sweep: self.path().join("sweep.toml").to_str().unwrap().into(),
            out: self.path().join("out").to_str().unwrap().into(),
        }
    }
    fn command(&self, s: &Script, env: &[(&str, &str)]) -> Command {
        let file = self.path().join("task.sbatch");
        std::fs::write(&file, s.render().unwrap()).unwrap();
        let mut c = Command::new("bash");
        c.arg(&file)
            .current_dir(self.path())
            .env("GS_REC", self.rec())
            .env(
                "PATH",
                format!("{}:/usr/bin:/bin", self.path().join("bin").display()),
            )
            .env("SLURM_JOB_ID", "1234")
            .env("SLURM_ARRAY_JOB_ID", "1230")
            .env("SLURM_ARRAY_TASK_ID", "2")
            .env_remove("SLURM_CPUS_PER_TASK")
            .env_remove("SLURM_RESTART_COUNT");
        for (k, v) in env {
            c.env(k, v);
        }
        c
    }
    /// Run the script with bash to its end: exit status and the binary's arguments.
    fn run(&self, s: &Script) -> (i32, Vec<String>) {
        let o = self.command(s, &[]).output().unwrap();
        assert!(
            !self.path().join("PWNED").exists(),
            "a value ran as a command:\n{}",
            s.render().unwrap()
        );
        let args = std::fs::read_to_string(self.rec().join("args")).unwrap_or_default();
        (
            o.status.code().unwrap_or(-1),
            args.lines().map(str::to_string).collect(),
        )
    }
}

/// The arguments sbatch reads from one `#SBATCH` line (the rules of its directive parser:
/// whitespace separates, `'…'` and `"…"` quote, a backslash escapes the next character, an
/// unescaped `#` starts a comment).
fn sbatch_args(line: &str) -> Vec<String> {
    let rest = line.strip_prefix("#SBATCH").expect("a directive");
    let (mut args, mut cur, mut quote, mut esc, mut any) =
        (vec![], String::new(), None, false, false);
    for c in rest.chars() {
        if esc {
            cur.push(c);
            esc = false;
        } else if c == '\\' {
            esc = true;
            any = true;
        } else if let Some(q) = quote {
            if c == q {
                quote = None;
            } else {
                cur.push(c);
            }
        } else if c == '"' || c == '\'' {
            quote = Some(c);
            any = true;
        } else if c == '#' {
            break;
        } else if c.is_whitespace() {
            if any || !cur.is_empty() {
                args.push(std::mem::take(&mut cur));
                any = false;
            }
        } else {
            cur.push(c);
        }
    }
    if any || !cur.is_empty() {
        args.push(cur);
    }
    args
}

fn directives(s: &Script) -> Vec<Vec<String>> {
    s.render()
        .unwrap()
        .lines()
        .filter(|l| l.starts_with("#SBATCH"))
        .map(sbatch_args)
        .collect()
}

fn expected_args(s: &Script) -> Vec<String> {
    [
        "run",
        &s.sweep,
        "--out",
        &s.out,
        "--shards",
        &s.shards.to_string(),
        "--threads",
        &s.threads.to_string(),
    ]
    .map(str::to_string)
    .to_vec()
}

#[test]
fn an_ordinary_script_runs_the_shard_with_every_option() {
    let b = Bench::new();
    let s = b.script("gearsweep");
    let (rc, args) = b.run(&s);
    assert_eq!((rc, &args), (0, &expected_args(&s)));
    let d = directives(&s);
    for want in [
        "--job-name=gearsweep-quick",
        "--array=0-3%2",
        "--partition=debug",
        "--time=00:10:00",
        "--mem=2G",
        "--signal=B:USR1@120",
        "--account=proj",
        "--requeue",
        "--cpus-per-task=2",
    ] {
        assert!(d.iter().any(|a| a == &[want]), "{want} missing: {d:?}");
    }
    // $SLURM_CPUS_PER_TASK (what Slurm gave the task) wins over the written default.
    let o = b
        .command(&s, &[("SLURM_CPUS_PER_TASK", "5")])
        .output()
        .unwrap();
    assert!(o.status.success());
    let args = std::fs::read_to_string(b.rec().join("args")).unwrap();
    assert_eq!(args.lines().last(), Some("5"));
}

#[test]
fn a_hostile_sweep_name_stays_in_its_comment() {
    for name in HOSTILE {
        let b = Bench::new();
        let mut s = b.script("gearsweep");
        s.sweep_name = name.into();
        s.job_name = job_name(name);
        let (rc, args) = b.run(&s);
        assert_eq!((rc, args), (0, expected_args(&s)), "{name:?}");
        let d = directives(&s);
        assert!(d.iter().all(|a| a.len() == 1), "{d:?}");
        assert!(
            d.iter()
                .any(|a| a[0].starts_with("--job-name=gearsweep-x") || a[0].contains("touch_PWNED")),
            "{d:?}"
        );
    }
}

#[test]
fn hostile_paths_arrive_as_one_argument_each() {
    for h in HOSTILE.iter().filter(|h| !h.contains(['\n', '\r'])) {
        let b = Bench::new();
        let mut s = b.script(&format!("bin dir {h}"));
        let dir = b.path().join(format!("out {h} #x %j"));
        s.out = dir.to_str().unwrap().into();
        s.logs = format!("{}/.logs", s.out);
        s.sweep = b
            .path()
            .join(format!("sweep {h}.toml"))
            .to_str()
            .unwrap()
            .into();
        let (rc, args) = b.run(&s);
        assert_eq!((rc, &args), (0, &expected_args(&s)), "{h:?}");
        // sbatch reads the log path back whole, with `%j` kept literal (`%%j`).
        let want = format!(
            "--output={}/.logs/slurm-%A_%a.out",
            s.out.replace('%', "%%")
        );
        assert!(
            directives(&s).iter().any(|a| a == &[want.clone()]),
            "{want}"
        );
    }
    // A path with a newline cannot be written at all.
    assert!(matches!(
        one_line("--out", "/data/x\ntouch PWNED"),
        Err(ScriptError::ControlChar { found: '\n', .. })
    ));
}

#[test]
fn partition_time_mem_and_signal_take_only_their_forms() {
    for h in HOSTILE {
        assert!(TimeLimit::parse(h).is_err(), "{h:?}");
        assert!(check_mem(h).is_err(), "{h:?}");
        assert!(Warning::parse(h).is_err(), "{h:?}");
        assert!(check_extra(h).is_err(), "{h:?}");
    }
    for (t, secs) in [
        ("90", Some(5400)),
        ("10:30", Some(630)),
        ("02:00:00", Some(7200)),
        ("1-12", Some(129_600)),
        ("1-00:30", Some(88_200)),
        ("2-01:02:03", Some(176_523)),
        ("0", None),
        ("UNLIMITED", None),
    ] {
        assert_eq!(TimeLimit::parse(t).unwrap().seconds, secs, "{t}");
    }
    for t in [
        "",
        "1:60",
        "1:2:3:4",
        "1-24",
        "-5",
        "1h",
        "02:00:00\n",
        " 10",
        "1-2-3",
    ] {
        assert!(TimeLimit::parse(t).is_err(), "{t:?}");
    }
    for m in ["4G", "1500M", "0", "2048"] {
        assert!(check_mem(m).is_ok(), "{m}");
    }
    for m in ["", "4GB", "G", "1.5G", "-1G", "4 G"] {
        assert!(check_mem(m).is_err(), "{m:?}");
    }
    assert_eq!(
        Warning::parse("B:SIGUSR2@300").unwrap(),
        Warning {
            signal: "USR2",
            seconds: 300
        }
    );
    for w in [
        "USR1",
        "TERM@60",
        "USR1@0",
        "USR1@70000",
        "USR1@+5",
        "USR1@6 0",
    ] {
        assert!(Warning::parse(w).is_err(), "{w:?}");
    }
    assert_eq!(Warning::default_for(3600).seconds, 120);
    assert_eq!(Warning::default_for(120).seconds, 30);
    // A hostile partition reaches sbatch as one value (its own characters escaped).
    let b = Bench::new();
    let mut s = b.script("gearsweep");
    s.partition = Some("debug#x 'a'".into());
    assert!(
        directives(&s)
            .iter()
            .any(|a| a == &["--partition=debug#x 'a'".to_string()])
    );
    assert_eq!(b.run(&s).0, 0);
}

#[test]
fn pass_through_options_are_one_directive_each() {
    assert!(check_extra("--account=proj").is_ok());
    assert!(check_extra("--constraint=a&b").is_ok());
    assert!(check_extra("--exclusive").is_ok());
    for bad in [
        "-A proj",
        "--array=0-3",
        "--output=/x",
        "--time=1",
        "account=x",
        "--Account=x",
    ] {
        assert!(check_extra(bad).is_err(), "{bad}");
    }
    let b = Bench::new();
    let mut s = b.script("gearsweep");
    s.extra = vec!["--comment=two words # and $(touch PWNED)".into()];
    assert!(
        directives(&s)
            .iter()
            .any(|a| a == &["--comment=two words # and $(touch PWNED)".to_string()])
    );
    assert_eq!(b.run(&s).0, 0);
    assert_eq!(directive_value("--sbatch", "a b").unwrap(), "\"a b\"");
    assert_eq!(
        directive_value("--sbatch", "say \"hi\"").unwrap(),
        "'say \"hi\"'"
    );
    assert_eq!(directive_value("--sbatch", "plain").unwrap(), "plain");
    // Values an #SBATCH line cannot carry are refused, not mangled.
    assert!(directive_value("--sbatch", "a\\b").is_err());
    assert!(directive_value("--sbatch", "it's \"x\"").is_err());
    let mut s = b.script("gearsweep");
    s.partition = Some("it's \"x\"".into());
    assert!(s.render().is_err());
}

#[test]
fn prelude_lines_run_first_and_cannot_span_lines() {
    let b = Bench::new();
    let mut s = b.script("gearsweep");
    s.prelude = vec!["export GS_PRELUDE='set by the prelude' # a comment".into()];
    let (rc, args) = b.run(&s);
    assert_eq!((rc, args), (0, expected_args(&s)));
    let got = std::fs::read_to_string(b.rec().join("prelude")).unwrap();
    assert_eq!(got.trim_end(), "set by the prelude");
    assert!(one_line("--prelude", "module load gcc\n#SBATCH --wrap=x").is_err());
    // A failing prelude stops the task before the run.
    let b = Bench::new();
    let mut s = b.script("gearsweep");
    s.prelude = vec!["false".into()];
    let (rc, args) = b.run(&s);
    assert_eq!(rc, 1);
    assert!(args.is_empty());
}

/// Run the script with the binary holding until a signal; send `sig` to the task's shell.
fn interrupted(sig: &str, env: &[(&str, &str)]) -> (i32, Option<String>, String) {
    let b = Bench::new();
    let s = b.script("gearsweep");
    let mut child = b
        .command(&s, &[&[("GS_HOLD", "1")], env].concat())
        .spawn()
        .unwrap();
    let t0 = std::time::Instant::now();
    while !b.rec().join("ready").exists() {
        assert!(t0.elapsed().as_secs() < 20, "the stand-in never started");
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    let k = Command::new("kill")
        .args([&format!("-{sig}"), &child.id().to_string()])
        .status()
        .unwrap();
    assert!(k.success());
    let rc = child.wait().unwrap().code().unwrap_or(-1);
    let requeue = std::fs::read_to_string(b.rec().join("scontrol")).ok();
    let got = std::fs::read_to_string(b.rec().join("signal")).unwrap_or_default();
    (rc, requeue, got.trim().to_string())
}

#[test]
fn the_warning_is_forwarded_and_the_task_requeues_itself() {
    let (rc, requeue, got) = interrupted("USR1", &[]);
    assert_eq!((rc, got.as_str()), (0, "USR1"));
    assert_eq!(requeue.as_deref(), Some("requeue\n1234\n"));
    // SIGTERM (scancel, or the limit itself) is forwarded but not requeued: exit 75 stays.
    let (rc, requeue, got) = interrupted("TERM", &[]);
    assert_eq!((rc, requeue, got.as_str()), (75, None, "TERM"));
    // After max_requeues requeues the task stops asking for more.
    let (rc, requeue, _) = interrupted("USR1", &[("SLURM_RESTART_COUNT", "3")]);
    assert_eq!((rc, requeue), (75, None));
}
