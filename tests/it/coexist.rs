//! `gearsweep simulate --coexist`: the coexistence probe through the real binary.

use crate::common::*;

const RIGID_N3: [&str; 8] = [
    "--planets",
    "3",
    "--set",
    "ring.model=rigid",
    "--set",
    "planets.enforce_assembly=false",
    "--speed-rpm",
    "4200",
];

/// Inside the hysteresis band of the rigid N = 3 paper system (`chain.rs`: the up- and
/// down-chains differ from 3 800 to 4 600 rpm), 4 200 rpm: rest, the linear steady state and
/// the smaller perturbations reach the period-1 orbit in contact; the largest perturbations
/// reach the contact-loss branch. Measured (seed 1, 6 perturbations): ring RMS 9 228 m/s²
/// in contact against 35 233 m/s² with 57 % contact loss at the ring meshes. The test asks
/// for a ring RMS ratio above 2 (the chain test's criterion for the two branches) and for
/// contact loss only on the second orbit.
#[test]
fn coexist_finds_both_branches_inside_the_hysteresis_band() {
    let sys = system("paper-l-ring.toml");
    let mut args = vec!["simulate", s(&sys)];
    args.extend_from_slice(&RIGID_N3);
    args.extend_from_slice(&["--coexist", "--starts", "6", "--seed", "1", "--json"]);
    let v = run_json(&args);
    let starts = v["starts"].as_array().unwrap();
    assert_eq!(starts.len(), 8, "{v}");
    let orbits = v["orbits"].as_array().unwrap();
    assert_eq!(orbits.len(), 2, "two distinct orbits: {v:#}");
    let names = |o: &serde_json::Value| -> Vec<String> {
        o["starts"]
            .as_array()
            .unwrap()
            .iter()
            .map(|x| x.as_str().unwrap().to_string())
            .collect()
    };
    let (a, b) = (&orbits[0], &orbits[1]);
    assert!(
        names(a).starts_with(&["rest".into(), "linear".into()]),
        "{a}"
    );
    assert_eq!(a["orbit"], "periodic", "{a}");
    assert_eq!(a["orbit_period_cycles"], 1, "{a}");
    assert_eq!(a["contact_loss_ring"].as_f64(), Some(0.0), "{a}");
    let (ra, rb) = (
        a["rms_rel_acc_ring_max_m_s2"].as_f64().unwrap(),
        b["rms_rel_acc_ring_max_m_s2"].as_f64().unwrap(),
    );
    assert!(rb > 2.0 * ra, "contact-loss branch {rb} vs in contact {ra}");
    assert!(b["contact_loss_ring"].as_f64().unwrap() > 0.1, "{b}");
    // Every start is in exactly one orbit.
    let mut all: Vec<String> = orbits.iter().flat_map(names).collect();
    all.sort();
    let mut want: Vec<String> = starts.iter().map(|x| x.as_str().unwrap().into()).collect();
    want.sort();
    assert_eq!(all, want);
}

#[test]
fn coexist_bad_options_exit_2_naming_the_option() {
    let sys = system("paper-l-ring.toml");
    for (extra, needle) in [
        (&["--coexist", "--starts", "0"][..], "--starts"),
        (&["--coexist", "--starts", "-3"][..], "--starts"),
        (&["--coexist", "--seed", "-1"][..], "--seed"),
        (&["--starts", "3"][..], "--starts"),
        (&["--seed", "3"][..], "--seed"),
        (&["--coexist", "--out", "/nonexistent/x"][..], "--out"),
    ] {
        let mut args = vec!["simulate", s(&sys)];
        args.extend_from_slice(&RIGID_N3);
        args.extend_from_slice(extra);
        let out = run(&args);
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{extra:?}: {err}");
        assert!(err.contains(needle), "{extra:?}: {err}");
        assert!(out.stdout.is_empty(), "{extra:?}: nothing on stdout");
    }
}
