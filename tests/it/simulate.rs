//! `gearsweep simulate`: one coupled run through the real binary (static limit, step
//! convergence, typed failures, the one-run dataset) and the step plan of the reference run
//! pinned through the library.

use gearsweep::model::reference::published;

use crate::common::*;

/// The paper system with the load given as the rated torque (so a low speed keeps the rated
/// load instead of the rated power).
fn paper_torque(dir: &std::path::Path) -> std::path::PathBuf {
    let text = paper_with(
        "power_kw = 2958.8           # Table 1 -> T_s = 25 048 N m",
        "sun_torque_nm = 25048.3     # Table 1: P/omega at 1128 rpm",
    );
    write(dir, "paper-torque.toml", &text)
}

fn sim(p: &std::path::Path, args: &[&str]) -> serde_json::Value {
    let mut a = vec!["simulate", p.to_str().unwrap(), "--json"];
    a.extend_from_slice(args);
    run_json(&a)
}

fn list(v: &serde_json::Value, k: &str) -> Vec<f64> {
    v[k].as_array()
        .unwrap_or_else(|| panic!("{k}: {v}"))
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect()
}

/// Static limit: at 10 rpm without errors the mean mesh force of every planet equals
/// T_s/(N r_b,s) (statics of equally loaded planets), the dynamic factor tends to 1 and the
/// planets share the load equally.
#[test]
fn static_limit_at_10_rpm() {
    let dir = tempfile::tempdir().unwrap();
    let p = paper_torque(dir.path());
    let v = sim(&p, &["--speed-rpm", "10"]);
    // T_s/(N r_b,s) with r_b,s derived from the paper's Table 1.
    let r_b_mm = published()
        .paper
        .geometry("base_radius_sun_mm")
        .unwrap()
        .value;
    let f_static = 25048.3 / (3.0 * r_b_mm * 1e-3);
    for k in ["sun_force_mean_n", "ring_force_mean_n"] {
        for f in list(&v, k) {
            assert!(rel(f, f_static) < 5e-3, "{k}: {f} vs {f_static}");
        }
    }
    for k in ["dynamic_factor_sun", "dynamic_factor_ring"] {
        let d = v[k].as_f64().unwrap();
        assert!((1.0 - 5e-3..1.02).contains(&d), "{k} = {d}");
    }
    for k in ["load_sharing_sun", "load_sharing_ring"] {
        for l in list(&v, k) {
            assert!((l - 1.0).abs() <= 1e-3, "{k}: {l}");
        }
    }
    assert_eq!(v["contact_loss_sun"].as_f64(), Some(0.0));
}

/// Step convergence (docs/SOLVER.md): halving the time step (doubling steps per mesh cycle and
/// per mode period) changes every RMS metric by less than 1 % at 500, 1128 and 3000 rpm, where
/// the orbit is periodic. At 7000 rpm under the rated torque the sun meshes are out of contact
/// about half of the window and the orbit is quasi-periodic: there the per-planet maximum moves
/// by 1.2 % from 64 to 128 steps (measured), so the default step is held to 1.5 % and the
/// halved step to 0.2 % against a quarter step (measured 0.1 %): the metric converges, the
/// default step is the limit.
#[test]
fn halving_the_step_changes_rms_metrics_below_one_percent() {
    let p = system("paper-l-ring.toml");
    let keys = [
        "rms_rel_acc_sun_mean_m_s2",
        "rms_rel_acc_sun_max_m_s2",
        "rms_rel_acc_ring_mean_m_s2",
        "rms_rel_acc_ring_max_m_s2",
    ];
    let at = |rpm: &str, steps: u32| {
        let (s, m) = (format!("solver.steps_per_mesh_cycle={steps}"), steps / 8);
        let m = format!("solver.steps_per_mode_period={m}");
        sim(&p, &["--speed-rpm", rpm, "--set", &s, "--set", &m])
    };
    for (rpm, tol) in [
        ("500", 0.01),
        ("1128", 0.01),
        ("3000", 0.01),
        ("7000", 0.015),
    ] {
        let (a, b) = (at(rpm, 64), at(rpm, 128));
        let periodic = a["orbit"] == "periodic";
        assert_eq!(periodic, rpm != "7000", "{rpm} rpm: orbit {}", a["orbit"]);
        for k in keys {
            let (x, y) = (a[k].as_f64().unwrap(), b[k].as_f64().unwrap());
            assert!(rel(x, y) < tol, "{rpm} rpm {k}: {x} vs {y} (halved step)");
        }
        if !periodic {
            let c = at(rpm, 256);
            for k in keys {
                let (y, z) = (b[k].as_f64().unwrap(), c[k].as_f64().unwrap());
                assert!(
                    rel(y, z) < 0.002,
                    "{rpm} rpm {k}: {y} vs {z} (quarter step)"
                );
            }
        }
    }
}

/// A run that diverges (RK4 beyond its stability limit: ω Δt = π on a stiff planet-bearing
/// mode that contact loss cannot detune) is a typed error naming the time, the speed and the
/// quantity; exit status 1; no panic.
#[test]
fn divergence_is_a_typed_error() {
    let p = system("paper-l-ring.toml");
    let out = run(&[
        "simulate",
        p.to_str().unwrap(),
        "--speed-rpm",
        "100",
        "--set",
        "solver.steps_per_mode_period=2",
        "--set",
        "supports.planet_bearing_n_per_m=1e11",
    ]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(!err.contains("panicked"), "{err}");
    assert!(err.contains("diverged at t ="), "{err}");
    assert!(err.contains("100 rpm"), "{err}");
    assert!(err.contains("displacement"), "{err}");
}

#[test]
fn bad_set_is_bad_input() {
    let p = system("paper-l-ring.toml");
    for (set, key) in [
        (
            "solver.steps_per_mesh_cycle=2",
            "solver.steps_per_mesh_cycle",
        ),
        (
            "errors.sun.eccentricity_um=-3",
            "errors.sun.eccentricity_um",
        ),
        ("mesh.no_such_key=1", "mesh.no_such_key"),
    ] {
        let out = run(&["simulate", p.to_str().unwrap(), "--set", set]);
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{set}: {err}");
        assert!(err.contains(key), "{set}: {err}");
    }
}

/// At four times the default steps per mesh cycle the two schemes agree to 1 % on the reference
/// run (docs/SOLVER.md has the full comparison; Newmark at the default step is ~3 % off).
#[test]
fn newmark_converges_to_rk4_on_the_reference_run() {
    let p = system("paper-l-ring.toml");
    let ecc = "errors.sun.eccentricity_um=10";
    let fine = [
        "--set",
        "solver.steps_per_mesh_cycle=256",
        "--set",
        "solver.steps_per_mode_period=32",
    ];
    let mut args = vec!["--set", ecc];
    args.extend_from_slice(&fine);
    let a = sim(&p, &args);
    let b = sim(
        &p,
        &[
            "--set",
            ecc,
            "--set",
            "solver.scheme=\"newmark\"",
            "--set",
            "solver.steps_per_mesh_cycle=256",
            "--set",
            "solver.steps_per_mode_period=32",
        ],
    );
    for k in [
        "rms_rel_acc_sun_mean_m_s2",
        "rms_rel_acc_ring_mean_m_s2",
        "dynamic_factor_sun",
    ] {
        let (x, y) = (a[k].as_f64().unwrap(), b[k].as_f64().unwrap());
        assert!(rel(x, y) < 0.01, "{k}: rk4 {x} vs newmark {y}");
    }
}

/// `simulate --out DIR` writes the run's tables as a one-run dataset (the sweep engine's layout),
/// which `status` reads back as complete.
#[test]
fn simulate_out_writes_a_one_run_dataset() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("one");
    let p = system("paper-l-ring.toml");
    let v = sim(
        &p,
        &[
            "--set",
            "errors.sun.eccentricity_um=10",
            "--set",
            "solver.steps_per_mesh_cycle=16",
            "--out",
            out.to_str().unwrap(),
        ],
    );
    assert!(v["rms_rel_acc_sun_mean_m_s2"].as_f64().unwrap() > 0.0);
    for t in ["runs", "spectra", "timeseries"] {
        let n = std::fs::read_dir(out.join(t)).unwrap().count();
        assert_eq!(n, 1, "{t}");
    }
    let st = run_json(&["status", out.to_str().unwrap(), "--json"]);
    assert_eq!(st["done"], 1);
    assert_eq!(st["complete"], true);
}

/// The reference run (docs/PERFORMANCE.md, benches/solver.rs): the paper set, N = 3, flexible
/// ring, 1128 rpm, sun eccentricity 10 µm, default accuracy.
fn reference_run() -> gearsweep::model::system::System {
    gearsweep::model::samples::paper_l_ring_with(&[
        ("ring.model", "\"modal\""),
        ("errors.sun.eccentricity_um", "10"),
    ])
}

/// The step plan of the reference run, pinned. Every number is an exact integer by
/// construction: steps per mesh cycle = max(steps_per_mesh_cycle, ⌈T_mesh f_max
/// steps_per_mode_period⌉), the transient an integer number of mesh cycles (⌈t_tr / T_mesh⌉,
/// t_tr from the start's Picard estimate of the free vibration it leaves), the steady window
/// `steady_revolutions` × z_r mesh cycles, and the Picard steps a count. The run is
/// deterministic (no threads, no clocks, fixed order of summation), so these do not drift
/// with the machine; a change here is a change of the step planning or of the start
/// (`solve::integrate::plan`, `solve::start`) and must be deliberate: re-measure the solver
/// cost (docs/PERFORMANCE.md) and update the numbers.
#[test]
fn reference_run_step_plan_is_pinned() {
    let sys = reference_run();
    let caches = gearsweep::solve::run::Caches::new();
    let s = gearsweep::solve::run::solve(&sys, &caches).unwrap();
    let z_r = published().paper.table1.ring_teeth as usize;
    assert_eq!(
        s.plan.steps_per_mesh, STEPS_PER_MESH,
        "steps per mesh cycle"
    );
    assert_eq!(s.plan.transient_steps, TRANSIENT_STEPS, "transient steps");
    assert_eq!(s.plan.transient_steps % s.plan.steps_per_mesh, 0);
    assert_eq!(
        s.plan.steady_steps,
        s.plan.revolutions * z_r * s.plan.steps_per_mesh
    );
    assert_eq!(s.response.steps, STEPS, "steps taken");
    assert_eq!(s.start.picard_steps, PICARD_STEPS, "Picard steps");
    // The run's metrics report the same plan.
    let opts = gearsweep::post::record::OutputOptions::default();
    let out = gearsweep::post::run::simulate(&sys, &opts, &caches).unwrap();
    assert_eq!(
        out.metric("steps"),
        Some(&gearsweep::post::record::Value::I64(STEPS as i64))
    );
    let t_tr = out.f64("transient_duration_s");
    assert_eq!(t_tr, TRANSIENT_STEPS as f64 * s.plan.dt);
}

/// Steps per mesh cycle of the reference run: the default 64 (`solver.steps_per_mesh_cycle`)
/// covers what the highest mode asks for (steps_per_mode_period per period).
const STEPS_PER_MESH: usize = 64;
/// Transient steps of the reference run: 27 mesh cycles (t_tr = 0.0388 s).
const TRANSIENT_STEPS: usize = 1728;
/// Steps taken by the reference run: transient + 1 carrier revolution (162 mesh cycles).
const STEPS: usize = 12_096;
/// Picard steps of the periodic problem in the reference run's start.
const PICARD_STEPS: usize = 3;
