//! Ring FE benchmark (harness = false): the modal analysis of an L-ring section like the
//! paper's (rim 25 mm × 88 mm at r = 0.295–0.320 m, an axial web 10 mm × 38 mm and a radial
//! flange 50 mm × 12 mm, clamped on its face outside the web), harmonics 0..=10, default
//! refinement, and the convergence of its frequencies below 3 kHz on meshes of 2, 1, ½ and ¼
//! times the default element size (deviations from the finest).
//!
//! A second case times the shipped reconstruction of the paper's ring
//! (`sweeps/systems/paper-l-ring-fitted.toml`) as a run pays for it: the system loaded with a
//! fresh cache (validation, modal analysis, static supports).
//!
//! `cargo bench --bench ring_fe` (a few seconds) or `cargo bench --bench ring_fe -- --quick`
//! (CI). An optional further argument filters: `analyse` or `convergence`. One thread; the
//! median, minimum and maximum wall time per analysis and the mean CPU time per analysis
//! (/proc/self/stat) are printed; compare figures from one invocation only (the machine is
//! shared). Figures go to docs/PERFORMANCE.md, the
//! convergence table to docs/RING.md.

use std::hint::black_box;
use std::time::{Duration, Instant};

use gearsweep::model::ring_fe::section::{Block, Clamp, Section};
use gearsweep::model::ring_fe::{Elastic, FeModes, FeOptions, ModeClass, Point, analyse};

/// The L-ring section, metres.
fn l_ring() -> Section {
    let b = |r_in_m, r_out_m, z_min_m, z_max_m| Block {
        r_in_m,
        r_out_m,
        z_min_m,
        z_max_m,
    };
    Section {
        blocks: vec![
            b(0.295, 0.320, 0.0, 0.088),
            b(0.310, 0.320, 0.088, 0.126),
            b(0.310, 0.360, 0.126, 0.138),
        ],
        clamps: vec![Clamp::AxialFace {
            z_m: 0.138,
            r_min_m: 0.320,
            r_max_m: 0.360,
        }],
    }
}

const STEEL: Elastic = Elastic {
    youngs_pa: 210e9,
    poisson: 0.3,
    density_kg_m3: 7850.0,
};

/// Mesh circle (pitch radius of the paper's ring, face-width centre) and rim probe.
const PROBES: [Point; 2] = [
    Point {
        r_m: 0.3078,
        z_m: 0.044,
    },
    Point {
        r_m: 0.320,
        z_m: 0.044,
    },
];

fn run(opts: &FeOptions) -> FeModes {
    analyse(&l_ring(), &STEEL, opts, &PROBES).expect("L-ring analysis")
}

/// CPU time (user + system) of this process so far, s, from /proc/self/stat (clock ticks of
/// 1/100 s, Linux's USER_HZ); `None` where that file is absent. On a shared machine the wall
/// time of a run includes the time other processes hold the core; the CPU time does not.
fn cpu_s() -> Option<f64> {
    let stat = std::fs::read_to_string("/proc/self/stat").ok()?;
    // Fields after the parenthesised command name; utime and stime are fields 14 and 15.
    let rest = stat.rsplit_once(')')?.1;
    let f: Vec<&str> = rest.split_whitespace().collect();
    let ticks: f64 = f.get(11)?.parse::<f64>().ok()? + f.get(12)?.parse::<f64>().ok()?;
    Some(ticks / 100.0)
}

/// Call `f` until `budget` has passed (at least 3 times); print the median / min / max of the
/// wall time and the mean CPU time per call under `label`.
fn time_it(label: &str, budget: Duration, mut f: impl FnMut()) {
    let mut per = Vec::new();
    let cpu0 = cpu_s();
    let start = Instant::now();
    while start.elapsed() < budget || per.len() < 3 {
        let t = Instant::now();
        f();
        per.push(t.elapsed().as_secs_f64());
    }
    let cpu = cpu0.zip(cpu_s()).map_or("-".to_string(), |(a, b)| {
        format!("{:.1}", (b - a) / per.len() as f64 * 1e3)
    });
    per.sort_by(f64::total_cmp);
    println!(
        "{label:<44} {:>10.3} ms  (min {:.3}, max {:.3}; {} runs; CPU {cpu} ms per run)",
        per[per.len() / 2] * 1e3,
        per[0] * 1e3,
        per[per.len() - 1] * 1e3,
        per.len()
    );
}

/// Time the default analysis of the L-ring above.
fn bench_analyse(budget: Duration) {
    let opts = FeOptions::default();
    let modes = run(&opts);
    println!(
        "L-ring: {} elements, {} DOF per harmonic, {} modes (harmonics 0..={})",
        modes.elements,
        modes.dof,
        modes.modes.len(),
        opts.harmonic_max
    );
    time_it("ring_fe analyse L-ring m 0..=10 (default)", budget, || {
        black_box(run(black_box(&opts)));
    });
}

/// The shipped reconstruction of the paper's ring (`sweeps/systems/paper-l-ring-fitted.toml`,
/// docs/RING.md §7.2): its modal analysis alone (harmonics 0..=10, default mesh, the file's
/// steel), then as a run pays for a new ring structure: the system file read into a `System`
/// with a fresh cache, i.e. its validation, the FE modal analysis and the static support
/// solution.
fn bench_paper_ring(budget: Duration) {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/sweeps/systems/paper-l-ring-fitted.toml"
    );
    let text = std::fs::read_to_string(path).expect("the shipped fitted system");
    let sets = [("ring.model".to_string(), "\"modal\"".to_string())];
    let load = || {
        gearsweep::model::system::System::from_toml_str_with_sets(
            "paper-l-ring-fitted.toml",
            &text,
            &sets,
            &gearsweep::model::samples::embedded,
        )
        .expect("the shipped fitted system loads")
    };
    let sys = load();
    let fe = sys.ring_body().fe_modes.clone().expect("structure modes");
    println!(
        "paper ring (fitted): {} elements, {} DOF per harmonic, {} modes",
        fe.elements,
        fe.dof,
        fe.modes.len()
    );
    let st = sys.ring_body().structure.clone().expect("a ring structure");
    let probes = [st.mesh_point, st.rim_probe].map(|p| Point {
        r_m: p.r_m,
        z_m: p.z_m,
    });
    let opts = FeOptions::default();
    time_it("ring_fe analyse paper ring m 0..=10", budget, || {
        black_box(analyse(&st.section, &STEEL, &opts, &probes).expect("paper ring analysis"));
    });
    time_it("system load: paper ring FE + statics", budget, || {
        black_box(load());
    });
}

/// Frequencies below 3 kHz on meshes of 2, 1, ½ and ¼ times the default element size, with
/// the deviation of each from the finest.
fn convergence() {
    let base = FeOptions::default();
    let sizes = [1.0, 0.5, 0.25, 0.125].map(|f| base.element_size_m * 2.0 * f);
    let runs: Vec<FeModes> = sizes
        .iter()
        .map(|&h| {
            run(&FeOptions {
                element_size_m: h,
                ..base
            })
        })
        .collect();
    let finest = runs.last().expect("runs");
    let header: Vec<String> = sizes
        .iter()
        .map(|h| format!("h = {:.3} mm", h * 1e3))
        .collect();
    println!("| mode | {} |", header.join(" | "));
    let mut worst = vec![0.0_f64; sizes.len()];
    let wanted = finest.modes.iter().filter(|m| {
        m.freq_hz < 3000.0 && m.family != gearsweep::model::ring_fe::Family::Antisymmetric
    });
    for (k, fm) in wanted.enumerate() {
        let cells: Vec<String> = runs
            .iter()
            .enumerate()
            .map(|(i, r)| {
                let same = r
                    .modes
                    .iter()
                    .filter(|x| x.harmonic == fm.harmonic && x.family == fm.family)
                    .nth(rank(finest, fm));
                same.map_or("-".into(), |x| {
                    let dev = 100.0 * (x.freq_hz / fm.freq_hz - 1.0);
                    worst[i] = worst[i].max(dev.abs());
                    format!("{:.1} ({dev:+.2} %)", x.freq_hz)
                })
            })
            .collect();
        let class = match fm.class {
            ModeClass::NodalDiameter => "ND",
            ModeClass::NodalCircle => "NC",
            ModeClass::Coupling => "coupling",
            ModeClass::Torsion => "torsion",
            ModeClass::Breathing => "breathing",
            ModeClass::RigidBody => "rigid",
        };
        println!(
            "| {} m={} {class} | {} |",
            k + 1,
            fm.harmonic,
            cells.join(" | ")
        );
    }
    let w: Vec<String> = worst.iter().map(|x| format!("{x:.2} %")).collect();
    println!("| worst | {} |", w.join(" | "));
    for (h, r) in sizes.iter().zip(&runs) {
        println!(
            "h = {:.3} mm: {} elements, {} DOF",
            h * 1e3,
            r.elements,
            r.dof
        );
    }
}

/// Rank of `m` among the modes of its harmonic and family in `modes`.
fn rank(modes: &FeModes, m: &gearsweep::model::ring_fe::FeMode) -> usize {
    modes
        .modes
        .iter()
        .filter(|x| x.harmonic == m.harmonic && x.family == m.family)
        .position(|x| std::ptr::eq(x, m))
        .expect("mode of the set")
}

fn main() {
    let mut quick = false;
    let mut filter = None;
    for a in std::env::args().skip(1) {
        match a.as_str() {
            "--quick" => quick = true,
            s if s.starts_with("--") => {}
            s => filter = Some(s.to_string()),
        }
    }
    let budget = Duration::from_millis(if quick { 300 } else { 3000 });
    println!(
        "ring_fe benches ({}; one thread)",
        if quick { "--quick" } else { "full" }
    );
    let on = |name: &str| filter.as_deref().is_none_or(|f| name.contains(f));
    if on("analyse") {
        bench_analyse(budget);
        bench_paper_ring(budget);
    }
    if on("convergence") && !quick {
        convergence();
    }
}
