//! Hostile inputs: sweep files, system files, flags and environment that a careless or
//! malicious user could pass. Every case runs the real binary under a timeout and must end
//! with exit 2 and a message naming the file, line, key and rule (or, for a flag, the flag and
//! its rule), or with a failed row that says why; never a panic, an abort, a hang or a file
//! left behind by a refused command.

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use crate::common::*;

/// Longest a hostile case may take (s): every case is refused at plan time or computes at
/// most two runs of the paper set (well under a second each); a hang is caught here.
const CASE_TIMEOUT: Duration = Duration::from_secs(120);

/// What a case ended with.
struct Ended {
    code: i32,
    stdout: String,
    stderr: String,
}

/// Run the binary with `args` and `env` in `dir` under [`CASE_TIMEOUT`]; stdout and stderr
/// go to files (no pipe can fill up and stall the child). Panics on a timeout (after killing
/// the child) or a death by signal (an abort).
fn run_case(dir: &Path, args: &[String], env: &[(&str, &str)]) -> Ended {
    let (o, e) = (dir.join("stdout.txt"), dir.join("stderr.txt"));
    let mut cmd = bin();
    cmd.args(args)
        .current_dir(dir)
        .env_remove("SLURM_ARRAY_TASK_ID")
        .env_remove("JOB_COMPLETION_INDEX")
        .stdin(Stdio::null())
        .stdout(std::fs::File::create(&o).unwrap())
        .stderr(std::fs::File::create(&e).unwrap());
    for (k, v) in env {
        cmd.env(k, v);
    }
    let ended = wait_bounded(cmd, args);
    Ended {
        code: ended,
        stdout: std::fs::read_to_string(&o).unwrap(),
        stderr: std::fs::read_to_string(&e).unwrap(),
    }
}

/// Spawn `cmd` and wait at most [`CASE_TIMEOUT`]; its exit code.
fn wait_bounded(mut cmd: Command, what: &[String]) -> i32 {
    let mut child = cmd.spawn().expect("binary starts");
    let t0 = Instant::now();
    loop {
        if let Some(st) = child.try_wait().unwrap() {
            return st
                .code()
                .unwrap_or_else(|| panic!("{what:?} died by a signal: {st:?}"));
        }
        if t0.elapsed() > CASE_TIMEOUT {
            let _ = child.kill();
            let _ = child.wait();
            panic!("{what:?} did not finish within {CASE_TIMEOUT:?}");
        }
        std::thread::sleep(Duration::from_millis(20));
    }
}

/// No panic message, no backtrace hint.
fn assert_no_panic(e: &Ended, what: &str) {
    for bad in ["panicked", "RUST_BACKTRACE", "memory allocation"] {
        assert!(
            !e.stderr.contains(bad),
            "{what}: {bad} in stderr:\n{}",
            e.stderr
        );
    }
}

/// 1-based number of the first line of `text` containing `marker`.
fn line_of(text: &str, marker: &str) -> usize {
    text.lines()
        .position(|l| l.contains(marker))
        .unwrap_or_else(|| panic!("marker `{marker}` not in\n{text}"))
        + 1
}

/// Exit 2 with `file:line: key `key`: …rule…` on stderr.
fn assert_located(e: &Ended, what: &str, file: &Path, line: usize, key: &str, rule: &str) {
    assert_no_panic(e, what);
    assert_eq!(e.code, 2, "{what}: exit {}\n{}", e.code, e.stderr);
    let head = format!("{}:{line}: key `{key}`: ", file.display());
    assert!(
        e.stderr.contains(&head),
        "{what}: stderr lacks `{head}`:\n{}",
        e.stderr
    );
    let after = &e.stderr[e.stderr.find(&head).unwrap() + head.len()..];
    assert!(
        after.contains(rule),
        "{what}: rule lacks `{rule}`:\n{}",
        e.stderr
    );
}

/// Exit 2 with every one of `parts` on stderr.
fn assert_refused(e: &Ended, what: &str, parts: &[&str]) {
    assert_no_panic(e, what);
    assert_eq!(e.code, 2, "{what}: exit {}\n{}", e.code, e.stderr);
    for p in parts {
        assert!(
            e.stderr.contains(p),
            "{what}: stderr lacks `{p}`:\n{}",
            e.stderr
        );
    }
}

fn strs(v: &[&str]) -> Vec<String> {
    v.iter().map(|s| s.to_string()).collect()
}

/// A sweep-file case: the body below the `name` and `system` lines, the marker of the line the
/// error must name, its key and a fragment of its rule.
struct SweepCase {
    body: &'static str,
    marker: &'static str,
    key: &'static str,
    rule: &'static str,
}

const fn sc(
    body: &'static str,
    marker: &'static str,
    key: &'static str,
    rule: &'static str,
) -> SweepCase {
    SweepCase {
        body,
        marker,
        key,
        rule,
    }
}

/// Sweep-file cases refused by `plan` (and so by `run`, `slurm`, `k8s`).
const SWEEP_CASES: &[SweepCase] = &[
    sc(
        "[axes]\n\"planets.count\" = []\n",
        "planets.count",
        "axes.planets.count",
        "at least one value",
    ),
    sc(
        "[axes]\n\"planets.count\" = [3, 4, 3]\n",
        "planets.count",
        "axes.planets.count[2]",
        "duplicate axis value: value 2 of axis `planets.count` equals value 0",
    ),
    sc(
        "[axes]\n\"operating.sun_speed_rpm\" = [1000.0, 2000.0, 1e3]\n",
        "sun_speed",
        "axes.operating.sun_speed_rpm[2]",
        "duplicate axis value",
    ),
    sc(
        "[axes]\n\"operating.sun_speed_rpm\" = [1000, 1000.0]\n",
        "sun_speed",
        "axes.operating.sun_speed_rpm[1]",
        "duplicate axis value",
    ),
    sc(
        "[axes]\n\"ring.model\" = [\"rigid\", \"modal\", \"rigid\"]\n",
        "ring.model",
        "axes.ring.model[2]",
        "duplicate axis value",
    ),
    sc(
        "[axes]\n\"operating.sun_speed_rpm\" = [0.0, -0.0]\n",
        "sun_speed",
        "axes.operating.sun_speed_rpm[1]",
        "duplicate axis value",
    ),
    sc(
        "[axes]\n\"operating.sun_speed_rpm\" = { from = 1, to = 5, step = 0 }\n",
        "sun_speed",
        "axes.operating.sun_speed_rpm.step",
        "step must not be zero",
    ),
    sc(
        "[axes]\n\"operating.sun_speed_rpm\" = { from = 10, to = 1, step = 1 }\n",
        "sun_speed",
        "axes.operating.sun_speed_rpm.step",
        "wrong sign",
    ),
    sc(
        "[axes]\n\"operating.sun_speed_rpm\" = { from = 1e17, to = 1.00000000000001e17, step = 1.0 }\n",
        "sun_speed",
        "axes.operating.sun_speed_rpm.step",
        "duplicate axis values: step 1 is below the floating-point resolution",
    ),
    sc(
        "[axes]\n\"operating.sun_speed_rpm\" = { from = 0, to = 1000000000000000000, step = 1 }\n",
        "sun_speed",
        "axes.operating.sun_speed_rpm",
        "range has too many values",
    ),
    sc(
        "[axes]\n\"operating.sun_speed_rpm\" = { from = 1, to = 2, step = 1, by = 3 }\n",
        "sun_speed",
        "axes.operating.sun_speed_rpm.by",
        "unknown range key `by`",
    ),
    sc(
        "[axes]\n\"operating.sun_speed_rpm\" = { from = 1, to = 2 }\n",
        "sun_speed",
        "axes.operating.sun_speed_rpm",
        "missing `step`",
    ),
    sc(
        "[axes]\n\"operating.sun_speed_rpm\" = { from = \"a\", to = 2, step = 1 }\n",
        "sun_speed",
        "axes.operating.sun_speed_rpm.from",
        "must be a number",
    ),
    sc(
        "[axes]\n\"operating.sun_speed_rpm\" = { from = 1.0, to = inf, step = 1.0 }\n",
        "sun_speed",
        "axes.operating.sun_speed_rpm.to",
        "finite",
    ),
    sc(
        "[axes]\n\"planets.count\" = [{ a = 1 }]\n",
        "planets.count",
        "axes.planets.count[0]",
        "wrong value type",
    ),
    sc(
        "[axes]\n\"ring.model\" = [\"rigid\", 3]\n",
        "ring.model",
        "axes.ring.model[1]",
        "one type",
    ),
    sc(
        "[axes]\n\"operating.sun_speed_rpm\" = [1000.0, nan]\n",
        "sun_speed",
        "axes.operating.sun_speed_rpm[1]",
        "finite",
    ),
    sc(
        "[axes]\n\"operating.sun_speed_rpm\" = 1000.0\n",
        "sun_speed",
        "axes.operating.sun_speed_rpm",
        "a list of values or a range",
    ),
    sc(
        "[axes]\n\"operating.warp_factor\" = [1, 2]\n",
        "warp_factor",
        "axes.operating.warp_factor",
        "not a system parameter",
    ),
    sc(
        "[axes]\n\"planets..count\" = [3, 4]\n",
        "planets..count",
        "axes.planets..count",
        "",
    ),
    sc(
        "[axes]\n\"planets.count\" = [\"three\", \"four\"]\n",
        "planets.count",
        "axes.planets.count",
        "wrong type",
    ),
    sc(
        "[axes]\n\"planets.count\" = [3, 4]\n[[zip]]\n\"planets.count\" = [5, 6]\n\"operating.sun_speed_rpm\" = [1000.0, 2000.0]\n",
        "\"planets.count\" = [5",
        "zip[0].planets.count",
        "duplicate axis `planets.count` (already varied at `axes.planets.count`)",
    ),
    sc(
        "[[zip]]\n\"planets.count\" = [3, 4]\n\"operating.sun_speed_rpm\" = [1000.0, 2000.0, 3000.0]\n",
        "sun_speed",
        "zip[0].operating.sun_speed_rpm",
        "equal lengths",
    ),
    sc(
        "[[zip]]\n\"planets.count\" = [3, 4, 3]\n\"ring.model\" = [\"rigid\", \"modal\", \"rigid\"]\n",
        "planets.count",
        "zip[0].planets.count[2]",
        "duplicate zipped values: entry 2 of [[zip]] group 0 equals entry 0",
    ),
    sc(
        "[random]\nseed = -1\nsamples = 2\n[random.axes]\n\"operating.sun_speed_rpm\" = { distribution = \"uniform\", low = 1000.0, high = 2000.0 }\n",
        "seed",
        "random.seed",
        "≥ 0",
    ),
    sc(
        "[random]\nseed = 1\nsamples = 0\n[random.axes]\n\"operating.sun_speed_rpm\" = { distribution = \"uniform\", low = 1000.0, high = 2000.0 }\n",
        "samples",
        "random.samples",
        "≥ 1",
    ),
    sc(
        "[random]\nseed = 1\nsamples = 2\n[random.axes]\n\"operating.sun_speed_rpm\" = { distribution = \"uniform\", low = 2000.0, high = 1000.0 }\n",
        "sun_speed",
        "random.axes.operating.sun_speed_rpm.high",
        "low < high",
    ),
    sc(
        "[random]\nseed = 1\nsamples = 2\n[random.axes]\n\"operating.sun_speed_rpm\" = { distribution = \"normal\", mean = 1000.0, std = -5.0 }\n",
        "sun_speed",
        "random.axes.operating.sun_speed_rpm.std",
        "> 0",
    ),
    sc(
        "[random]\nseed = 1\nsamples = 2\n[random.axes]\n\"operating.sun_speed_rpm\" = { distribution = \"normal\", mean = 1000.0, std = 5.0, low = 1.0 }\n",
        "sun_speed",
        "random.axes.operating.sun_speed_rpm.low",
        "does not apply",
    ),
    sc(
        "[random]\nseed = 1\nsamples = 2\n[random.axes]\n\"operating.sun_speed_rpm\" = { distribution = \"normal\", mean = 1000.0, std = 5.0, tolerance = 0.0 }\n",
        "sun_speed",
        "random.axes.operating.sun_speed_rpm.tolerance",
        "≥ 0.01 std",
    ),
    sc(
        "[random]\nseed = 1\nsamples = 2\n[random.axes]\n\"operating.sun_speed_rpm\" = { distribution = \"gauss\", mean = 1000.0, std = 5.0 }\n",
        "sun_speed",
        "random.axes.operating.sun_speed_rpm.distribution",
        "unknown variant",
    ),
    sc(
        "[set]\n\"operating.warp_factor\" = 9\n",
        "warp_factor",
        "set.operating.warp_factor",
        "not a system parameter",
    ),
    sc(
        "[set]\n\"operating.sun_speed_rpm\" = nan\n",
        "sun_speed",
        "set.operating.sun_speed_rpm",
        "finite",
    ),
    sc(
        "[output]\nbatch_size = 0\n",
        "batch_size",
        "output.batch_size",
        "1..=1000000",
    ),
    sc(
        "[output]\nbatch_size = 10000000\n",
        "batch_size",
        "output.batch_size",
        "1..=1000000",
    ),
    sc(
        "[output]\nshards = 0\n",
        "shards",
        "output.shards",
        "1..=100000",
    ),
    sc(
        "[output]\nshards = 100000000\n",
        "shards",
        "output.shards",
        "1..=100000",
    ),
    sc(
        "[output]\ntimeseries_decimation = 0\n",
        "decimation",
        "output.timeseries_decimation",
        "≥ 1",
    ),
    sc(
        "[output]\ntimeseries = \"yes\"\n",
        "timeseries",
        "output.timeseries",
        "invalid type",
    ),
    sc(
        "[output]\ncolour = \"red\"\n",
        "colour",
        "output.colour",
        "unknown field `colour`",
    ),
    sc(
        "[axes]\n\"operating.sun_speed_rpm\" = { from = 1, to = 100000, step = 1 }\n\"operating.power_kw\" = { from = 1, to = 100000, step = 1 }\n",
        "[axes]",
        "axes",
        "pass --yes",
    ),
    sc("[axes\n", "[axes", "", "TOML syntax error"),
];

#[test]
fn hostile_sweep_files_are_refused_with_file_line_key_and_rule() {
    let dir = tempfile::tempdir().unwrap();
    for (i, c) in SWEEP_CASES.iter().enumerate() {
        let text = format!(
            "name = \"hostile\"\nsystem = \"{}\"\n{}",
            paper_file(),
            c.body
        );
        let f = write(dir.path(), &format!("case-{i}.toml"), &text);
        let what = format!("sweep case {i} ({})", c.body.trim());
        let out = dir.path().join(format!("out-{i}"));
        let e = run_case(
            dir.path(),
            &strs(&["run", f.to_str().unwrap(), "--out", out.to_str().unwrap()]),
            &[],
        );
        let line = line_of(&text, c.marker);
        if c.key.is_empty() {
            assert_refused(&e, &what, &[&format!("{}:{line}: ", f.display()), c.rule]);
        } else {
            assert_located(&e, &what, &f, line, c.key, c.rule);
        }
        assert!(
            !out.exists(),
            "{what}: a refused run created {}",
            out.display()
        );
    }
    assert!(SWEEP_CASES.len() >= 30);
}

/// Sweep files whose fault is in the file as a whole or in the `system` it names.
#[test]
fn hostile_sweep_headers_and_base_system_paths_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let plan = |f: &Path| {
        run_case(
            d,
            &strs(&["plan", f.to_str().unwrap(), "--calibrate", "0"]),
            &[],
        )
    };
    // No `name`.
    let f = write(
        d,
        "noname.toml",
        &format!("system = \"{}\"\n", paper_file()),
    );
    assert_refused(
        &plan(&f),
        "no name",
        &[&f.display().to_string(), "missing field `name`"],
    );
    // No `system`.
    let f = write(d, "nosystem.toml", "name = \"x\"\n");
    assert_located(
        &plan(&f),
        "no system",
        &f,
        1,
        "system",
        "missing base system",
    );
    // `system` of the wrong type.
    let f = write(d, "systype.toml", "name = \"x\"\nsystem = 3\n");
    assert_located(
        &plan(&f),
        "system = 3",
        &f,
        2,
        "system",
        "path string or a table",
    );
    // A base system that does not exist, a folder, a device, a FIFO, a file that is not TOML:
    // refused, never read forever, nothing of its content quoted.
    std::fs::create_dir(d.join("folder.toml")).unwrap();
    let fifo = d.join("fifo.toml");
    assert!(
        Command::new("mkfifo")
            .arg(&fifo)
            .status()
            .unwrap()
            .success(),
        "mkfifo"
    );
    for (name, path, rule) in [
        ("missing", "nope/system.toml", "cannot be read"),
        ("folder", "folder.toml", "not a regular file"),
        ("device", "/dev/zero", "not a regular file"),
        ("fifo", "fifo.toml", "not a regular file"),
    ] {
        let f = write(
            d,
            &format!("sys-{name}.toml"),
            &format!("name = \"x\"\nsystem = \"{path}\"\n"),
        );
        assert_located(&plan(&f), name, &f, 2, "system", rule);
    }
    let f = write(d, "passwd.toml", "name = \"x\"\nsystem = \"/etc/passwd\"\n");
    let e = plan(&f);
    assert_refused(&e, "/etc/passwd", &["/etc/passwd:1", "TOML syntax error"]);
    assert!(!e.stderr.contains("root:"), "content quoted:\n{}", e.stderr);
    // Nesting deep enough to overflow a recursive parser's stack.
    let deep = format!(
        "name = \"x\"\nsystem = \"{}\"\n[set]\n\"operating.sun_speed_rpm\" = {}{}\n",
        paper_file(),
        "[".repeat(100_000),
        "]".repeat(100_000)
    );
    let f = write(d, "deep.toml", &deep);
    assert_refused(
        &plan(&f),
        "deep nesting",
        &[&format!("{}:4: ", f.display())],
    );
    // The sweep file itself: missing, a device, not UTF-8, above the input limit (a sparse
    // file: its size is refused before a byte is read).
    let big = d.join("big.toml");
    std::fs::File::create(&big)
        .unwrap()
        .set_len(gearsweep::sweep::plan::MAX_INPUT_BYTES + 1)
        .unwrap();
    let binary = d.join("binary.toml");
    std::fs::write(&binary, [0xff, 0xfe, 0x00, 0x80]).unwrap();
    for (name, p, rule) in [
        ("missing", d.join("absent.toml"), "No such file"),
        ("device", PathBuf::from("/dev/zero"), "not a regular file"),
        ("binary", binary, "not UTF-8"),
        ("big", big, "larger than the input limit"),
    ] {
        let e = plan(&p);
        assert_refused(
            &e,
            name,
            &[&p.display().to_string(), "cannot read the sweep file", rule],
        );
    }
}

/// A system-file case: `from` replaced by `to` in the paper system, the marker of the line
/// the error names, its key and a fragment of its rule.
struct SystemCase {
    from: &'static str,
    to: &'static str,
    marker: &'static str,
    key: &'static str,
    rule: &'static str,
}

const fn yc(
    from: &'static str,
    to: &'static str,
    marker: &'static str,
    key: &'static str,
    rule: &'static str,
) -> SystemCase {
    SystemCase {
        from,
        to,
        marker,
        key,
        rule,
    }
}

const SYSTEM_CASES: &[SystemCase] = &[
    yc("count = 3", "count = 0", "count = 0", "planets.count", ""),
    yc(
        "count = 3",
        "count = 100000",
        "count = 100000",
        "planets.count",
        "",
    ),
    yc(
        "count = 3",
        "count = 3.5",
        "count = 3.5",
        "planets.count",
        "invalid type",
    ),
    yc(
        "module_mm = 3.8",
        "module_mm = -3.8",
        "module_mm",
        "gears.module_mm",
        "> 0",
    ),
    yc(
        "module_mm = 3.8",
        "module_mm = nan",
        "module_mm",
        "gears.module_mm",
        "",
    ),
    yc(
        "module_mm = 3.8",
        "module_mm = \"big\"",
        "module_mm",
        "gears.module_mm",
        "invalid type",
    ),
    yc(
        "face_width_mm = 88.0",
        "face_width_mm = 0.0",
        "face_width_mm",
        "gears.face_width_mm",
        "> 0",
    ),
    yc(
        "face_width_mm = 88.0",
        "face_width_mm = inf",
        "face_width_mm",
        "gears.face_width_mm",
        "",
    ),
    yc(
        "pressure_angle_deg = 22.5",
        "pressure_angle_deg = 89.0",
        "pressure_angle",
        "gears.pressure_angle_deg",
        "",
    ),
    yc(
        "teeth = 48",
        "teeth = -48",
        "teeth = -48",
        "gears.sun.teeth",
        "",
    ),
    yc(
        "teeth = 162",
        "teeth = 2",
        "teeth = 2",
        "gears.ring.teeth",
        "",
    ),
    yc(
        "module_mm = 3.8",
        "module_mm = 3.8\nmodule_mm = 3.9",
        "module_mm = 3.9",
        "",
        "TOML syntax error",
    ),
    yc(
        "[gears]",
        "[gears]\nhelix_twist = 3",
        "helix_twist",
        "gears.helix_twist",
        "unknown field `helix_twist`",
    ),
    yc(
        "sun_speed_rpm = 1128.0",
        "sun_speed_rpm = -1.0",
        "sun_speed_rpm",
        "operating.sun_speed_rpm",
        "",
    ),
    yc(
        "power_kw = 2958.8",
        "power_kw = nan",
        "power_kw",
        "operating.power_kw",
        "",
    ),
    yc(
        "youngs_modulus_gpa = 210.0",
        "youngs_modulus_gpa = 0.0",
        "youngs_modulus",
        "material.youngs_modulus_gpa",
        "> 0",
    ),
    yc(
        "poisson_ratio = 0.3",
        "poisson_ratio = 0.7",
        "poisson_ratio",
        "material.poisson_ratio",
        "",
    ),
    yc(
        "spacing = \"equal\"",
        "spacing = \"lumpy\"",
        "spacing",
        "planets.spacing",
        "unknown variant",
    ),
    yc(
        "sun_bearing_n_per_m = 1.0e8",
        "sun_bearing_n_per_m = -1.0e8",
        "sun_bearing",
        "supports.sun_bearing_n_per_m",
        "",
    ),
    yc(
        "[ring]",
        "[damping]\nmesh_ratio = 1.5\n[ring]",
        "mesh_ratio",
        "damping.mesh_ratio",
        "",
    ),
    yc(
        "[ring]",
        "[mesh]\nbacklash_um = -1.0\n[ring]",
        "backlash_um",
        "mesh.backlash_um",
        "≥ 0",
    ),
    yc(
        "[ring]",
        "[mesh]\nimpact_harmonics = 1000\n[ring]",
        "impact_harmonics",
        "mesh.impact_harmonics",
        "1..=64",
    ),
    yc(
        "[ring]",
        "[solver]\ntransient_decay = 0.0\n[ring]",
        "transient_decay",
        "solver.transient_decay",
        "",
    ),
    yc(
        "[ring]",
        "[solver]\ntransient_decay = 1.0\n[ring]",
        "transient_decay",
        "solver.transient_decay",
        "",
    ),
    yc(
        "[ring]",
        "[solver]\nsteps_per_mesh_cycle = 2\n[ring]",
        "steps_per_mesh_cycle",
        "solver.steps_per_mesh_cycle",
        "",
    ),
    yc(
        "model = \"rigid\"",
        "model = \"wobbly\"",
        "model = \"wobbly\"",
        "ring.model",
        "unknown variant",
    ),
];

#[test]
fn hostile_system_files_are_refused_with_file_line_key_and_rule() {
    let dir = tempfile::tempdir().unwrap();
    for (i, c) in SYSTEM_CASES.iter().enumerate() {
        let text = paper_with(c.from, c.to);
        let f = write(dir.path(), &format!("sys-{i}.toml"), &text);
        let what = format!("system case {i} ({})", c.to);
        let e = run_case(dir.path(), &strs(&["info", f.to_str().unwrap()]), &[]);
        let line = line_of(&text, c.marker);
        if c.key.is_empty() {
            assert_refused(&e, &what, &[&format!("{}:{line}: ", f.display()), c.rule]);
        } else {
            assert_located(&e, &what, &f, line, c.key, c.rule);
        }
    }
    assert!(SYSTEM_CASES.len() >= 20);
}

/// The paper system with the modal ring read from `modes_file`.
fn modal_with(modes_file: &str) -> String {
    paper_with("model = \"rigid\"", "model = \"modal\"").replacen(
        "modes_file = \"paper-l-ring-modes.csv\"",
        &format!("modes_file = \"{modes_file}\""),
        1,
    )
}

/// `ring.modes_file` pointing at something that is not a modal table: refused naming the
/// file, never read forever, and nothing of its content echoed (a path may point anywhere:
/// absolute paths and `..` are allowed, the error names the path and the rule only).
#[test]
fn modes_file_errors_name_the_file_and_never_quote_it() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    std::fs::create_dir(d.join("a-folder")).unwrap();
    let secret = write(d, "secret.txt", "hunter2:s3cr3t:line\nsecond line\n");
    let bad_row = write(
        d,
        "bad-row.csv",
        &(std::fs::read_to_string(system("paper-l-ring-modes.csv")).unwrap()
            + "9ND-a,not-a-number,0.02,9.5,9,cos,1,-0.1,nodal-diameter\n"),
    );
    let cases: [(&str, String, &[&str]); 5] = [
        (
            "passwd",
            "/etc/passwd".into(),
            &["/etc/passwd:1", "key `header`", "not a known column"],
        ),
        (
            "secret",
            secret.display().to_string(),
            &["secret.txt:1", "key `header`", "field 1 of the header"],
        ),
        (
            "device",
            "/dev/zero".into(),
            &["/dev/zero", "not a regular file"],
        ),
        (
            "folder",
            "a-folder".into(),
            &["a-folder", "not a regular file"],
        ),
        (
            "missing",
            "../no/such.csv".into(),
            &["no/such.csv", "cannot read the ring modes file"],
        ),
    ];
    for (name, path, parts) in cases {
        let text = modal_with(&path);
        let f = write(d, &format!("modes-{name}.toml"), &text);
        let e = run_case(d, &strs(&["info", f.to_str().unwrap()]), &[]);
        assert_refused(&e, name, parts);
        for leak in ["root:", "hunter2", "s3cr3t", "second line"] {
            assert!(
                !e.stderr.contains(leak),
                "{name}: quoted `{leak}`:\n{}",
                e.stderr
            );
        }
    }
    // A table with a valid header: a bad value is located at its line and column.
    let text = modal_with(&bad_row.display().to_string());
    let f = write(d, "modes-bad-row.toml", &text);
    let e = run_case(d, &strs(&["info", f.to_str().unwrap()]), &[]);
    let rows = std::fs::read_to_string(&bad_row).unwrap();
    let line = line_of(&rows, "not-a-number");
    assert_located(
        &e,
        "bad row",
        &bad_row,
        line,
        "frequency_hz",
        "finite number",
    );
}

/// A quick sweep file of two runs in `dir`.
fn two_runs(dir: &Path) -> PathBuf {
    write(
        dir,
        "two.toml",
        &format!(
            "name = \"two\"\nsystem = \"{}\"\n[axes]\n\"operating.sun_speed_rpm\" = [1000.0, 2000.0]\n[output]\nbatch_size = 2\n",
            paper_file()
        ),
    )
}

/// A sweep of 10¹² runs (four axes of 1000 values).
fn trillion(dir: &Path) -> PathBuf {
    write(
        dir,
        "trillion.toml",
        &format!(
            "name = \"trillion\"\nsystem = \"{}\"\n[axes]\n\"operating.sun_speed_rpm\" = {{ from = 1001, to = 2000, step = 1 }}\n\"operating.power_kw\" = {{ from = 1001, to = 2000, step = 1 }}\n\"supports.sun_bearing_n_per_m\" = {{ from = 100000001, to = 100001000, step = 1 }}\n\"supports.planet_bearing_n_per_m\" = {{ from = 100000001, to = 100001000, step = 1 }}\n",
            paper_file()
        ),
    )
}

#[test]
fn hostile_flags_and_environment_are_refused_with_the_flag_and_rule() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let sweep = two_runs(d);
    let sw = sweep.to_str().unwrap();
    let file = write(d, "a-file", "not a folder\n");
    let out = d.join("out");
    let o = out.to_str().unwrap();
    let under_file = d.join("a-file/sub");
    type Case<'a> = (&'a str, Vec<&'a str>, Vec<(&'a str, &'a str)>, Vec<&'a str>);
    let cases: Vec<Case> = vec![
        (
            "plan shards 0",
            vec!["plan", sw, "--shards", "0", "--calibrate", "0"],
            vec![],
            vec!["--shards 0", "1..=2"],
        ),
        (
            "plan shards > runs",
            vec!["plan", sw, "--shards", "3", "--calibrate", "0"],
            vec![],
            vec!["--shards 3", "1..=2"],
        ),
        (
            "plan calibrate > 256",
            vec!["plan", sw, "--calibrate", "1000"],
            vec![],
            vec!["--calibrate"],
        ),
        (
            "plan threads 0",
            vec!["plan", sw, "--threads", "0", "--calibrate", "0"],
            vec![],
            vec!["--threads must be ≥ 1"],
        ),
        (
            "plan no such file",
            vec!["plan", "no-such.toml"],
            vec![],
            vec!["no-such.toml", "cannot read"],
        ),
        (
            "unknown flag",
            vec!["plan", sw, "--frobnicate"],
            vec![],
            vec!["--frobnicate"],
        ),
        (
            "run shard 5/4",
            vec!["run", sw, "--out", o, "--shard", "5/4"],
            vec![],
            vec!["--shard `5/4`"],
        ),
        (
            "run shard abc",
            vec!["run", sw, "--out", o, "--shard", "abc"],
            vec![],
            vec!["--shard `abc`"],
        ),
        (
            "run shard 0/0",
            vec!["run", sw, "--out", o, "--shard", "0/0"],
            vec![],
            vec!["--shard `0/0`"],
        ),
        (
            "run shards without index",
            vec!["run", sw, "--out", o, "--shards", "2"],
            vec![],
            vec!["--shards 2 without a shard index"],
        ),
        (
            "run threads 0",
            vec!["run", sw, "--out", o, "--threads", "0"],
            vec![],
            vec!["--threads must be ≥ 1"],
        ),
        (
            "slurm task id text",
            vec!["run", sw, "--out", o, "--shards", "2"],
            vec![("SLURM_ARRAY_TASK_ID", "abc")],
            vec!["$SLURM_ARRAY_TASK_ID = `abc`"],
        ),
        (
            "slurm task id too big",
            vec!["run", sw, "--out", o, "--shards", "2"],
            vec![("SLURM_ARRAY_TASK_ID", "7")],
            vec!["$SLURM_ARRAY_TASK_ID = 7", "below the shard count 2"],
        ),
        (
            "k8s index without count",
            vec!["run", sw, "--out", o],
            vec![("JOB_COMPLETION_INDEX", "0")],
            vec!["$JOB_COMPLETION_INDEX = 0", "no shard count"],
        ),
        (
            "k8s index negative",
            vec!["run", sw, "--out", o, "--shards", "2"],
            vec![("JOB_COMPLETION_INDEX", "-1")],
            vec!["$JOB_COMPLETION_INDEX = `-1`"],
        ),
        (
            "out is a file",
            vec!["run", sw, "--out", file.to_str().unwrap()],
            vec![],
            vec!["--out", "exists and is not a folder"],
        ),
        (
            "out under a file",
            vec!["run", sw, "--out", under_file.to_str().unwrap()],
            vec![],
            vec!["--out", "cannot use the folder: Not a directory"],
        ),
        (
            "out in /proc",
            vec!["run", sw, "--out", "/proc/gearsweep-hostile"],
            vec![],
            vec!["--out /proc/gearsweep-hostile", "cannot create"],
        ),
        (
            "resume without dataset",
            vec!["run", sw, "--out", o, "--resume"],
            vec![],
            vec!["--out", "--resume needs an existing dataset folder"],
        ),
        (
            "slurm shards 10^8",
            vec!["slurm", sw, "--out", o, "--shards", "100000000"],
            vec![],
            vec!["--shards 100000000", "1..=2"],
        ),
        (
            "k8s shards 0",
            vec!["k8s", sw, "--out", o, "--shards", "0", "--image", "x"],
            vec![],
            vec!["--shards 0"],
        ),
    ];
    for (what, args, env, parts) in &cases {
        let e = run_case(d, &strs(args), env);
        assert_refused(&e, what, parts);
        assert!(!out.exists(), "{what}: created {}", out.display());
        assert!(!under_file.exists());
    }
    assert_eq!(std::fs::read_to_string(&file).unwrap(), "not a folder\n");
    assert!(cases.len() >= 15);
}

/// `--threads` far above the machine: clamped with a warning, the run finishes.
#[test]
fn absurd_thread_counts_are_clamped_with_a_warning() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let sweep = two_runs(d);
    let out = d.join("out");
    let e = run_case(
        d,
        &strs(&[
            "run",
            sweep.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
            "--threads",
            "100000",
            "-q",
        ]),
        &[],
    );
    assert_no_panic(&e, "threads 100000");
    assert_eq!(e.code, 0, "{}", e.stderr);
    assert!(
        e.stderr.contains("warning: --threads 100000 clamped to 2 "),
        "{}",
        e.stderr
    );
    // `status` of that dataset split into more shards than runs.
    let e = run_case(
        d,
        &strs(&["status", out.to_str().unwrap(), "--shards", "100000000"]),
        &[],
    );
    assert_refused(&e, "status --shards 10^8", &["--shards 100000000", "1..=2"]);
    let e = run_case(
        d,
        &strs(&[
            "plan",
            sweep.to_str().unwrap(),
            "--threads",
            "100000",
            "--calibrate",
            "1",
            "--json",
        ]),
        &[],
    );
    assert_eq!(e.code, 0, "{}", e.stderr);
    assert!(e.stderr.contains("clamped to 2 "), "{}", e.stderr);
    let v: serde_json::Value = serde_json::from_str(&e.stdout).unwrap();
    assert_eq!(v["calibration"]["threads"], 2);
}

/// Run the binary under an address-space limit of `kib` KiB (the shell's `ulimit -v`).
fn run_limited(dir: &Path, kib: u64, args: &[&str]) -> Ended {
    let mut line = format!("ulimit -v {kib} && exec \"$0\"");
    for (i, _) in args.iter().enumerate() {
        line.push_str(&format!(" \"${{{}}}\"", i + 1));
    }
    let (o, e) = (dir.join("stdout.txt"), dir.join("stderr.txt"));
    let mut cmd = Command::new("sh");
    cmd.arg("-c")
        .arg(line)
        .arg(env!("CARGO_BIN_EXE_gearsweep"))
        .args(args)
        .current_dir(dir)
        .stdin(Stdio::null())
        .stdout(std::fs::File::create(&o).unwrap())
        .stderr(std::fs::File::create(&e).unwrap());
    let code = wait_bounded(cmd, &strs(args));
    Ended {
        code,
        stdout: std::fs::read_to_string(&o).unwrap(),
        stderr: std::fs::read_to_string(&e).unwrap(),
    }
}

/// Address space the 10¹²-run cases may use (KiB): 2 GiB, against the 125 GB a bit per run
/// would take; a few threads' stacks and arenas fit many times.
const TRILLION_LIMIT_KIB: u64 = 2 << 20;

/// A plan of 10¹² runs: `plan` and `run` of one of its shards take memory independent of the
/// grid size; without `--yes` it is refused before anything is created; a shard count above
/// the limit is refused.
#[test]
fn a_trillion_run_plan_runs_in_bounded_memory() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let sweep = trillion(d);
    let sw = sweep.to_str().unwrap();
    let out = d.join("out");
    let o = out.to_str().unwrap();
    let e = run_limited(
        d,
        TRILLION_LIMIT_KIB,
        &[
            "plan",
            sw,
            "--yes",
            "--calibrate",
            "0",
            "--shards",
            "100000",
            "--json",
        ],
    );
    assert_no_panic(&e, "plan 10^12");
    assert_eq!(e.code, 0, "{}", e.stderr);
    let v: serde_json::Value = serde_json::from_str(&e.stdout).unwrap();
    assert_eq!(v["total_runs"], 1_000_000_000_000u64);
    assert_eq!(v["shards"].as_array().unwrap().len(), 100_000);
    let e = run_limited(
        d,
        TRILLION_LIMIT_KIB,
        &[
            "plan",
            sw,
            "--yes",
            "--calibrate",
            "0",
            "--shards",
            "100000000",
        ],
    );
    assert_refused(
        &e,
        "plan --shards 10^8",
        &["--shards 100000000", "above the limit of 100000 shards"],
    );
    let e = run_limited(d, TRILLION_LIMIT_KIB, &["run", sw, "--out", o]);
    assert_located(
        &e,
        "run 10^12 without --yes",
        &sweep,
        line_of(&std::fs::read_to_string(&sweep).unwrap(), "[axes]"),
        "axes",
        "pass --yes",
    );
    assert!(!out.exists(), "a refused run created the dataset folder");
    // The last shard of 10^12 holds one run: computed, committed, in bounded memory.
    let e = run_limited(
        d,
        TRILLION_LIMIT_KIB,
        &[
            "run",
            sw,
            "--out",
            o,
            "--yes",
            "--threads",
            "1",
            "-q",
            "--shard",
            "999999999999/1000000000000",
        ],
    );
    assert_no_panic(&e, "run 10^12");
    assert_eq!(e.code, 0, "{}", e.stderr);
    assert!(
        e.stdout
            .contains("1 runs in shard, 0 done before, 1 computed now"),
        "{}",
        e.stdout
    );
    let e = run_limited(d, TRILLION_LIMIT_KIB, &["status", o, "--json"]);
    assert_eq!(e.code, 0, "{}", e.stderr);
    let v: serde_json::Value = serde_json::from_str(&e.stdout).unwrap();
    assert_eq!(v["done"], 1, "{v}");
}

/// An integer range beyond 2^53 is counted in integers: 8 values, 8 runs, 8 run ids.
#[test]
fn integer_ranges_beyond_float_precision_plan_every_value() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let f = write(
        d,
        "big-int.toml",
        &format!(
            "name = \"bigint\"\nsystem = \"{}\"\n[axes]\n\"solver.steps_per_mesh_cycle\" = {{ from = 9223372036854775800, to = 9223372036854775807, step = 1 }}\n",
            paper_file()
        ),
    );
    let e = run_case(
        d,
        &strs(&["plan", f.to_str().unwrap(), "--calibrate", "0", "--json"]),
        &[],
    );
    assert_eq!(e.code, 0, "{}", e.stderr);
    let v: serde_json::Value = serde_json::from_str(&e.stdout).unwrap();
    assert_eq!(v["total_runs"], 8);
}

/// Valid but suspicious systems run and are flagged: a warning on stderr and in the
/// `warnings` column; a system that cannot be built is a failed row with its reason.
#[test]
fn suspicious_runs_are_flagged_and_invalid_ones_fail_with_a_reason() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let f = write(
        d,
        "odd.toml",
        &format!(
            "name = \"odd\"\nsystem = \"{}\"\n[axes]\n\"solver.transient_decay\" = [1e-3, 1e-12]\n\"planets.count\" = [3, 0]\n[output]\nbatch_size = 4\n",
            paper_file()
        ),
    );
    let out = d.join("out");
    let e = run_case(
        d,
        &strs(&[
            "run",
            f.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
            "-q",
            "--threads",
            "2",
        ]),
        &[],
    );
    assert_no_panic(&e, "odd sweep");
    assert_eq!(e.code, 3, "{}", e.stderr);
    assert!(
        e.stderr
            .contains("warning: run 2: solver.transient_decay = 1e-12 is below 1e-9"),
        "{}",
        e.stderr
    );
    let e = run_case(d, &strs(&["status", out.to_str().unwrap(), "--json"]), &[]);
    let v: serde_json::Value = serde_json::from_str(&e.stdout).unwrap();
    assert_eq!(
        (v["done"].as_u64(), v["failed"].as_u64()),
        (Some(4), Some(2)),
        "{v}"
    );
    let rows = runs_rows(&out);
    assert_eq!(rows.len(), 4);
    for (g, status, error, warnings) in &rows {
        match g {
            0 => assert_eq!((status.as_str(), warnings.as_str()), ("ok", "")),
            2 => {
                assert_eq!(status, "ok");
                assert!(
                    warnings.starts_with("solver.transient_decay = 1e-12"),
                    "{warnings}"
                );
            }
            _ => {
                assert_eq!(status, "failed");
                assert!(error.contains("planets.count"), "{error}");
            }
        }
    }
}

/// (grid index, status, error, warnings) of every runs row of the dataset at `out`.
fn runs_rows(out: &Path) -> Vec<(i64, String, String, String)> {
    use arrow::array::{Array, Int64Array, StringArray};
    let mut rows = Vec::new();
    for e in std::fs::read_dir(out.join("runs")).unwrap() {
        let p = e.unwrap().path();
        if p.extension().is_none_or(|x| x != "parquet") {
            continue;
        }
        let file = std::fs::File::open(&p).unwrap();
        let r = parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder::try_new(file)
            .unwrap()
            .build()
            .unwrap();
        for b in r {
            let b = b.unwrap();
            let col = |n: &str| b.column_by_name(n).unwrap().clone();
            let g = col("grid_index");
            let g = g.as_any().downcast_ref::<Int64Array>().unwrap();
            let text = |n: &str| {
                let c = col(n);
                c.as_any().downcast_ref::<StringArray>().unwrap().clone()
            };
            let (st, er, wa) = (text("status"), text("error"), text("warnings"));
            for i in 0..b.num_rows() {
                let er = if er.is_null(i) {
                    String::new()
                } else {
                    er.value(i).to_string()
                };
                rows.push((
                    g.value(i),
                    st.value(i).to_string(),
                    er,
                    wa.value(i).to_string(),
                ));
            }
        }
    }
    rows.sort();
    rows
}

/// An OS error reaches stderr once (not once per layer of the error chain).
#[test]
fn os_errors_are_printed_once() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let sweep = two_runs(d);
    let out = d.join("out");
    let args = strs(&[
        "run",
        sweep.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "-q",
        "--threads",
        "1",
    ]);
    assert_eq!(run_case(d, &args, &[]).code, 0);
    // A file where the dataset keeps its staging folder: creating it fails with EEXIST.
    std::fs::remove_dir_all(out.join(".staging")).unwrap();
    std::fs::write(out.join(".staging"), "in the way\n").unwrap();
    let e = run_case(d, &args, &[]);
    assert_no_panic(&e, "staging is a file");
    assert_eq!(e.code, 1, "{}", e.stderr);
    assert!(e.stderr.contains(".staging"), "{}", e.stderr);
    assert_eq!(e.stderr.matches("os error").count(), 1, "{}", e.stderr);
}
