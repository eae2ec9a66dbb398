//! The start of a run (`solve::start`) seen through the solver's front door
//! (`solve::run::prepare`) and whole runs (`post::run::simulate`): where the periodic start is
//! the steady state, where it falls back to rest, and that the short transient it plans gives
//! the metrics of a long one.

use gearsweep::model::samples;
use gearsweep::model::system::System;
use gearsweep::post::record::{OutputOptions, RunOutput};
use gearsweep::post::run::simulate;
use gearsweep::solve::run::{Caches, Prepared, prepare};

fn paper(sets: &[(&str, &str)]) -> System {
    samples::paper_l_ring_with(sets)
}

fn prepared(sets: &[(&str, &str)]) -> Prepared {
    prepare(&paper(sets), &Caches::new()).unwrap()
}

fn run(base: &[(&str, &str)], decay: &str) -> RunOutput {
    let mut sets = base.to_vec();
    sets.push(("solver.transient_decay", decay));
    simulate(&paper(&sets), &OutputOptions::default(), &Caches::new()).unwrap()
}

/// With constant mesh stiffness the model is linear and time-invariant apart from the
/// damping coupling the start corrects for, so the periodic start is the steady state:
/// recording from t = 0 (no transient) gives the metrics of a long transient, and the
/// planned transient is short; a start at rest would not.
#[test]
fn periodic_start_of_a_linear_system_is_its_steady_state() {
    let base = [
        ("mesh.time_varying", "\"constant\""),
        ("errors.sun.eccentricity_um", "10"),
    ];
    let p = prepared(&base);
    assert!(p.start.periodic);
    let t_tr = gearsweep::solve::start::transient_time(&p.start.modes, p.start.scale, 1e-3);
    assert!(t_tr < 0.15, "planned transient {t_tr} s");
    let (none, long) = (run(&base, "0.999"), run(&base, "1e-9"));
    assert!(none.f64("transient_duration_s") < 1e-3);
    assert!(
        long.f64("transient_duration_s") > 0.2,
        "{}",
        long.f64("transient_duration_s")
    );
    for key in [
        "rms_rel_acc_sun_mean_m_s2",
        "rms_rel_acc_ring_mean_m_s2",
        "dynamic_factor_sun",
        "dynamic_factor_ring",
        "load_sharing_sun_max",
    ] {
        let (a, b) = (none.f64(key), long.f64(key));
        // 1e-4: the periodic start is the steady state of the LTI part; what remains is the
        // free vibration of the damping coupling's neglected terms, decayed to < 1e-4.
        assert!((a - b).abs() <= 1e-4 * b.abs() + 1e-6, "{key}: {a} vs {b}");
    }
    // The start at rest differs from that steady state by a visible free vibration.
    let rest = p.dynamics.static_equilibrium().unwrap();
    let off = rest
        .iter()
        .zip(&p.start.q)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0f64, f64::max);
    assert!(off > 1e-9, "{off}");
}

/// Runs `base` at the default transient decay and at 1e-9 (a long transient, where the
/// start no longer matters) and checks that the RMS, dynamic-factor and load-sharing
/// metrics agree to 1e-4 (the default decay, 1e-3, of a start whose free vibration is
/// already small); returns (default, long).
fn short_matches_long(base: &[(&str, &str)]) -> (RunOutput, RunOutput) {
    let (short, long) = (run(base, "1e-3"), run(base, "1e-9"));
    for key in [
        "rms_rel_acc_sun_max_m_s2",
        "rms_rel_acc_ring_max_m_s2",
        "dynamic_factor_sun",
        "dynamic_factor_ring",
        "load_sharing_sun_max",
    ] {
        let (a, b) = (short.f64(key), long.f64(key));
        assert!((a - b).abs() <= 1e-4 * b.abs(), "{key}: {a} vs {b}");
    }
    (short, long)
}

/// The reference run (flexible ring, sun eccentricity, 1128 rpm): the Picard corrections
/// contract, the start takes more than the first, and the transient planned from what it
/// leaves is short, yet the metrics equal those after a long transient (decay 1e-9).
#[test]
fn later_picard_steps_shorten_the_transient_without_loss() {
    let base = [
        ("ring.model", "\"modal\""),
        ("errors.sun.eccentricity_um", "10"),
    ];
    let p = prepared(&base);
    assert!(p.start.periodic && p.start.picard_steps >= 2);
    let (short, long) = short_matches_long(&base);
    assert!(short.f64("transient_duration_s") < 0.1);
    assert!(long.f64("transient_duration_s") > 1.0);
    let (a, b) = (
        short.f64("load_sharing_ring_max"),
        long.f64("load_sharing_ring_max"),
    );
    assert!((a - b).abs() <= 1e-4 * b, "{a} vs {b}");
}

/// The paper set with five planets at 1900 rpm (flexible ring): the summed line amplitudes
/// exceed the mean deflection, yet the response stays in contact, so the start is
/// periodic, and its short transient gives the metrics of a long one.
#[test]
fn periodic_start_where_only_the_sharp_contact_bound_clears() {
    let base = [
        ("ring.model", "\"modal\""),
        ("planets.count", "5"),
        ("operating.sun_speed_rpm", "1900"),
    ];
    assert!(prepared(&base).start.periodic);
    let (short, _) = short_matches_long(&base);
    assert!(short.f64("transient_duration_s") < 0.15);
    assert_eq!(short.f64("contact_loss_sun"), 0.0);
}

/// At 7000 rpm the linear response loses contact: the start falls back to the static
/// equilibrium at rest; at the shipped speed it does not.
#[test]
fn contact_loss_falls_back_to_a_start_at_rest() {
    let p = prepared(&[("operating.sun_speed_rpm", "7000")]);
    assert!(!p.start.periodic);
    assert_eq!(p.start.q, p.dynamics.static_equilibrium().unwrap());
    assert!(p.start.v.iter().all(|&v| v == 0.0));
    assert!(prepared(&[]).start.periodic);
}

/// The flexible-ring start uses the rotating mean state (the ring-mode twins turn with the
/// planets); a rigid ring has none.
#[test]
fn the_flexible_ring_starts_on_the_rotating_mean_state() {
    let p = prepared(&[("ring.model", "\"modal\"")]);
    assert!(p.start.rotating && p.start.periodic);
    assert!(!prepared(&[]).start.rotating);
}
