//! Solver benchmarks (harness = false): one RK4 time step (rigid and flexible ring,
//! N = 3 and 5), one reference run, mesh-stiffness evaluation and modal analysis, plus the
//! heap allocations of a time step counted by a counting global allocator (must be zero; the
//! bench exits non-zero otherwise).
//!
//! `cargo bench --bench solver` (about a minute) or `cargo bench --bench solver -- --quick`
//! (a few seconds; CI). An optional further argument filters the benches by substring.
//! Inputs: the canonical paper set (`gearsweep::model::samples`) at its 1128 rpm with 10 µm
//! sun eccentricity and tooth-count phasing; the random states of the stiffness bench come
//! from a fixed SplitMix64 seed. Each bench repeats a batch until a time budget is spent and
//! prints the median, minimum and maximum per iteration over the batches; compare figures from
//! one invocation only (the machine is shared). Figures go to docs/PERFORMANCE.md.

// The counting allocator needs an `unsafe impl GlobalAlloc`; the crate forbids nothing more
// than `deny` so this file alone may allow it (Cargo.toml [lints.rust]).
#![allow(unsafe_code)]

use std::alloc::{GlobalAlloc, Layout, System as SysAlloc};
use std::hint::black_box;
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::{Duration, Instant};

use gearsweep::model::lumped::{LumpedModel, MeshKind};
use gearsweep::model::samples;
use gearsweep::model::system::System;
use gearsweep::post::record::OutputOptions;
use gearsweep::post::run::simulate;
use gearsweep::rng::SplitMix64;
use gearsweep::solve::dynamics::Dynamics;
use gearsweep::solve::inputs::{Caches, PEM_SAMPLES, cycle_tables};
use gearsweep::solve::integrate::{self, Rk4};
use gearsweep::solve::modal;
use gearsweep::solve::run::prepare;

/// Counts every allocation and reallocation, then defers to the system allocator.
struct Counting;

static ALLOCS: AtomicU64 = AtomicU64::new(0);

// SAFETY: every call is forwarded unchanged to the system allocator; the counter is atomic.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        ALLOCS.fetch_add(1, Ordering::Relaxed);
        // SAFETY: same contract as the caller's.
        unsafe { SysAlloc.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: `ptr` came from `SysAlloc.alloc` with this layout.
        unsafe { SysAlloc.dealloc(ptr, layout) }
    }
    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        ALLOCS.fetch_add(1, Ordering::Relaxed);
        // SAFETY: same contract as the caller's.
        unsafe { SysAlloc.alloc_zeroed(layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        ALLOCS.fetch_add(1, Ordering::Relaxed);
        // SAFETY: same contract as the caller's.
        unsafe { SysAlloc.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

fn allocations() -> u64 {
    ALLOCS.load(Ordering::Relaxed)
}

struct Bencher {
    budget: Duration,
    filter: Option<String>,
}

impl Bencher {
    /// Time `f` (which does `per_call` units of work) over batches until the budget is spent;
    /// print median / min / max per unit.
    fn run(&self, name: &str, unit: &str, per_call: f64, mut f: impl FnMut()) -> Option<f64> {
        if self
            .filter
            .as_ref()
            .is_some_and(|s| !name.contains(s.as_str()))
        {
            return None;
        }
        // Calibrate a batch to ~1/20 of the budget (at least one call).
        let t0 = Instant::now();
        f();
        let one = t0.elapsed().max(Duration::from_nanos(1));
        let batch =
            ((self.budget.as_secs_f64() / 20.0) / one.as_secs_f64()).clamp(1.0, 1e7) as usize;
        let mut per = Vec::new();
        let start = Instant::now();
        while start.elapsed() < self.budget || per.len() < 3 {
            let t = Instant::now();
            for _ in 0..batch {
                f();
            }
            per.push(t.elapsed().as_secs_f64() / (batch as f64 * per_call));
        }
        per.sort_by(f64::total_cmp);
        let med = per[per.len() / 2];
        let (lo, hi) = (per[0], per[per.len() - 1]);
        let scale = |x: f64| match unit {
            "ns" => x * 1e9,
            "us" => x * 1e6,
            _ => x * 1e3,
        };
        println!(
            "{name:<44} {:>10.3} {unit}  (min {:.3}, max {:.3}; {} batches of {batch})",
            scale(med),
            scale(lo),
            scale(hi),
            per.len()
        );
        Some(med)
    }
}

/// The reference system: the paper set with `n` planets, the given ring model, sun
/// eccentricity 10 µm, 1128 rpm, tooth-count phasing, default accuracy.
fn reference(n: usize, ring: &str) -> System {
    let sets: Vec<(String, String)> = [
        ("planets.count", n.to_string()),
        ("ring.model", format!("\"{ring}\"")),
        ("errors.sun.eccentricity_um", "10".to_string()),
    ]
    .into_iter()
    .map(|(k, v)| (k.to_string(), v))
    .collect();
    System::from_toml_str_with_sets(
        "paper-l-ring.toml",
        samples::PAPER_L_RING_TOML,
        &sets,
        &samples::embedded,
    )
    .expect("reference system")
}

/// The equations and the time grid of `sys` from the solver's front door, with `caches`.
fn dynamics_of(sys: &System, caches: &Caches) -> (Dynamics, integrate::Plan) {
    let p = prepare(sys, caches).expect("prepare");
    (p.dynamics, p.plan)
}

fn main() {
    let mut quick = false;
    let mut filter = None;
    for a in std::env::args().skip(1) {
        match a.as_str() {
            "--quick" => quick = true,
            "--bench" => {}
            s if s.starts_with("--") => {}
            s => filter = Some(s.to_string()),
        }
    }
    let b = Bencher {
        budget: Duration::from_millis(if quick { 150 } else { 2000 }),
        filter,
    };
    println!(
        "solver benches ({}; one thread; median per iteration)",
        if quick { "--quick" } else { "full" }
    );
    let mut failed = false;

    // 1. One RK4 time step from a state on the steady orbit (after 2 000 steps).
    for (n, ring) in [(3, "rigid"), (3, "modal"), (5, "rigid"), (5, "modal")] {
        let sys = reference(n, ring);
        let (d, plan) = dynamics_of(&sys, &Caches::new());
        let q0 = d.static_equilibrium().expect("equilibrium");
        let mut s = Rk4::new(&d, plan.dt, q0, vec![0.0; d.n()]);
        for _ in 0..2000 {
            s.step(&d);
        }
        let before = allocations();
        for _ in 0..1000 {
            s.step(&d);
        }
        let allocs = allocations() - before;
        println!(
            "alloc/step N={n} {ring:<5} ({} DOF): {} allocations in 1000 steps",
            d.n(),
            allocs
        );
        if allocs != 0 {
            failed = true;
        }
        b.run(
            &format!("rk4 step N={n} {ring} ({} DOF)", d.n()),
            "us",
            100.0,
            || {
                for _ in 0..100 {
                    s.step(&d);
                }
                black_box(&s.q);
            },
        );
    }

    // 2. The reference run, end to end (assembly, modal data, plan, integration, metrics,
    //    spectra).
    for ring in ["modal", "rigid"] {
        let sys = reference(3, ring);
        let warm = Caches::new();
        let out = simulate(&sys, &OutputOptions::default(), &warm).expect("reference run");
        let steps = out.f64("steps");
        let name = format!("reference run N=3 {ring}");
        // Cold: the PEM tables computed as in a single `gearsweep simulate`.
        if let Some(t) = b.run(&format!("{name}, cold"), "ms", 1.0, || {
            black_box(simulate(&sys, &OutputOptions::default(), &Caches::new()).expect("run"));
        }) {
            println!(
                "{:<44} {steps} steps, {:.3} us/step (whole run / steps)",
                "",
                t * 1e6 / steps
            );
        }
        // In a sweep: the PEM tables from the caches of an earlier run.
        if let Some(t) = b.run(&format!("{name}, in a sweep"), "ms", 1.0, || {
            black_box(simulate(&sys, &OutputOptions::default(), &warm).expect("run"));
        }) {
            println!(
                "{:<44} {steps} steps, {:.3} us/step (whole run / steps)",
                "",
                t * 1e6 / steps
            );
        }
    }

    // 3. Mesh stiffness: the PEM table of one mesh cycle (once per run) and one interpolated
    //    evaluation (per mesh, per stage time).
    let sys = reference(3, "rigid");
    for (kind, internal, name) in [
        (MeshKind::SunPlanet, false, "sun-planet"),
        (MeshKind::RingPlanet, true, "ring-planet"),
    ] {
        let pair = gearsweep::model::pem::pem_pair_for_system(&sys, kind).expect("gears");
        b.run(
            &format!("pem table {name} (256 samples)"),
            "ms",
            1.0,
            || {
                black_box(gearsweep::model::pem::pem_cycle_uncached(
                    &pair,
                    internal,
                    PEM_SAMPLES,
                ));
            },
        );
    }
    let caches = Caches::new();
    b.run(
        "pem table, cache hit (a sweep's later runs)",
        "us",
        1.0,
        || {
            black_box(
                caches
                    .pem()
                    .for_system(&sys, MeshKind::RingPlanet, PEM_SAMPLES),
            );
        },
    );
    let (table, _) = cycle_tables(&sys, &caches).expect("tables");
    let mut rng = SplitMix64::new(12_345);
    let taus: Vec<f64> = (0..1024).map(|_| 100.0 * rng.next_unit()).collect();
    b.run(
        "mesh stiffness eval (table, per call)",
        "ns",
        1024.0,
        || {
            let mut s = 0.0;
            for &t in &taus {
                s += table.eval(t).0;
            }
            black_box(s);
        },
    );

    // 4. Modal analysis: the lumped model (18 / 24 DOF) and the coupled system with the ring
    //    modes (38 DOF, part of every flexible run's assembly).
    for n in [3, 5] {
        let sys = reference(n, "rigid");
        let model = LumpedModel::new(&sys);
        b.run(&format!("modal analysis lumped N={n}"), "us", 1.0, || {
            black_box(modal::analyse(&model, 0.0).expect("modes"));
        });
    }
    let sys = reference(3, "modal");
    let caches = Caches::new();
    let (d, _) = dynamics_of(&sys, &caches);
    let (k, _) = d.mean_matrices(0.0);
    let mut m = vec![0.0; d.n() * d.n()];
    for i in 0..d.n() {
        m[i * d.n() + i] = d.mass()[i];
    }
    b.run(
        &format!("generalized eigen coupled ({} DOF)", d.n()),
        "us",
        1.0,
        || {
            black_box(modal::generalized_eigen(&k, &m, d.n()).expect("eigen"));
        },
    );
    b.run(
        "assemble coupled N=3 modal (incl. eigen)",
        "us",
        1.0,
        || {
            black_box(dynamics_of(&sys, &caches));
        },
    );

    if failed {
        eprintln!("FAILED: a time step allocated on the heap");
        std::process::exit(1);
    }
}
