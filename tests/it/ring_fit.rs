//! The paper's ring reconstructed: the shipped fitted structure against Table 2, the
//! `ring-fit` command on real files, and the ring structure's rigid limit.

use gearsweep::model::lumped::Dofs;
use gearsweep::model::reference::published;
use gearsweep::model::ring::{Orientation, fe_inputs, mesh_surface};
use gearsweep::model::ring_fe::{FeOptions, RingFeCache, statics};
use gearsweep::model::ring_fit::{compare, targets};
use gearsweep::model::system::System;
use gearsweep::post::record::OutputOptions;
use gearsweep::post::run::simulate;
use gearsweep::solve::dynamics::Dynamics;
use gearsweep::solve::run::Caches;

use crate::common::*;

/// The shipped fitted system with `sets` applied.
fn fitted(sets: &[(&str, &str)]) -> System {
    let path = system("paper-l-ring-fitted.toml");
    let text = std::fs::read_to_string(&path).unwrap();
    let sets: Vec<(String, String)> = sets
        .iter()
        .map(|(k, v)| (k.to_string(), v.to_string()))
        .collect();
    System::from_toml_str_with_sets("paper-l-ring-fitted.toml", &text, &sets, &|_| {
        Err("no files".into())
    })
    .unwrap()
}

/// The fitted ring against Table 2 on an FE refinement.
fn fitted_comparison(opts: &FeOptions) -> gearsweep::model::ring_fit::Comparison {
    let sys = fitted(&[]);
    let st = sys.ring_body().structure.as_ref().unwrap();
    let (elastic, probes) = fe_inputs(st, sys.material());
    let fe = RingFeCache::new()
        .modes(&st.section, &elastic, opts, &probes)
        .unwrap();
    compare(&fe, &targets(&published().paper.table2.modes).unwrap())
}

/// The reconstruction (docs/RING.md §7.2): the shipped rim, web and flange held on one bolt
/// circle meet the acceptance on the default refinement: RMS deviation over Table 2's 20
/// modes ≤ 2 % (1.54 % reached), Table 2's order of families and doublet/single pattern, and
/// no mode off by more than 5 % (coupling type 2, −4.49 %, the largest); the twelve in-plane
/// nodal-diameter modes (1–12) within 2.5 % (3ND, −2.18 %, the largest).
#[test]
fn fitted_paper_ring_against_table2() {
    let c = fitted_comparison(&FeOptions::default());
    assert!(c.rms <= 0.02, "RMS deviation {:.4}", c.rms);
    assert!(
        c.pattern_matches(),
        "{:?} against {:?}",
        c.pattern_fe,
        c.pattern_paper
    );
    for (i, r) in c.residuals.iter().enumerate() {
        let d = r.deviation.unwrap();
        let bound = if i < 12 { 0.025 } else { 0.05 };
        assert!(d.abs() < bound, "order {}: {d:+.4}", r.target.order);
    }
}

/// The fit is no artefact of the 5 mm mesh: with 2.5 mm elements (every interval of the
/// section cut twice as fine) the same structure stays within 2 % RMS with Table 2's pattern,
/// and no frequency moves by more than 1 % (measured: docs/RING.md §7.2).
#[test]
fn fitted_paper_ring_on_a_finer_mesh() {
    let coarse = fitted_comparison(&FeOptions::default());
    let fine = fitted_comparison(&FeOptions {
        element_size_m: 0.0025,
        ..FeOptions::default()
    });
    let mut largest: f64 = 0.0;
    for (a, b) in coarse.residuals.iter().zip(&fine.residuals) {
        let (fa, fb) = (a.fe_hz.unwrap(), b.fe_hz.unwrap());
        largest = largest.max(((fb - fa) / fa).abs());
    }
    eprintln!(
        "finer mesh: RMS {:.5}, largest change {largest:.5}",
        fine.rms
    );
    assert!(fine.rms <= 0.02, "RMS deviation {:.4}", fine.rms);
    assert!(fine.pattern_matches(), "{:?}", fine.pattern_fe);
    assert!(largest < 0.01, "largest change {largest:.4}");
}

/// `gearsweep ring-fit … --max-iterations 0 --json` on the shipped file fits the keys it
/// writes by default and reports the shipped structure as it is (start = fitted), one residual
/// per Table 2 mode; a key that is not written in the file is a bad input (exit 2).
#[test]
fn ring_fit_command_reports_the_residuals_of_a_system() {
    let path = system("paper-l-ring-fitted.toml");
    let p = path.to_str().unwrap();
    let v = run_json(&["ring-fit", p, "--max-iterations", "0", "--json"]);
    let rows = v["fitted"]["residuals"].as_array().unwrap();
    assert_eq!(rows.len(), 20);
    assert_eq!(v["start"]["rms"], v["fitted"]["rms"]);
    for k in v["keys"].as_array().unwrap() {
        assert_eq!(k["start_mm"], k["fitted_mm"]);
    }
    let keys: Vec<&str> = v["keys"]
        .as_array()
        .unwrap()
        .iter()
        .map(|k| k["key"].as_str().unwrap())
        .collect();
    assert_eq!(
        keys,
        [
            "rim_thickness_mm",
            "web.thickness_mm",
            "web.length_mm",
            "flange.thickness_mm",
            "flange.length_mm"
        ],
        "the default keys the file writes"
    );
    let rms = v["fitted"]["rms"].as_f64().unwrap();
    assert!(rms <= 0.02, "{rms}");
    let out = run(&[
        "ring-fit",
        p,
        "--key",
        "web.inset_mm",
        "--max-iterations",
        "0",
    ]);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("ring.structure.web.inset_mm"), "{err}");
}

/// Metrics the rigid-limit comparisons read.
const METRICS: [&str; 5] = [
    "rms_rel_acc_sun_mean_m_s2",
    "rms_rel_acc_ring_mean_m_s2",
    "dynamic_factor_sun",
    "dynamic_factor_ring",
    "load_sharing_sun_max",
];

/// The rigid limit of the ring structure (docs/RING.md §7.3, §7.6): `ring.stiffness_scale`
/// stands for the structure's E (modal stiffnesses and the default static supports alike).
/// The modal ring's body rests on the static stiffness less the quasi-static compliance of the
/// coupled m = 1 modes (and of the m = 0 torsion modes:
/// `fitted_ring_twist_at_the_meshes_is_split_between_support_and_torsion_modes`), so its m = 1
/// compliance at the mesh circle (support plus modes, here summed from the coupled `RingMode`s,
/// not from the FE) is the static one to round-off (bound 1e-9). The rigid ring rests on the
/// structure as the N meshes see it (the next test). With the structure 10³× stiffer
/// the coupled run's metrics equal the rigid ring's within 0.5 % (measured at most 0.042 %, the
/// ring's RMS acceleration); on the m = 1 and m = 0 static supports alone (the rigid ring
/// blind to the m = 3 and m = 6 shapes the three meshes load in phase) the ring's RMS
/// acceleration is more than 1 % away (measured −3.4 %). With no ring mode coupled
/// (`ring.max_frequency_hz` below every mode) the coupled run is the rigid run (measured
/// within 7e-5: the modal path's start and step differ in the last digits; bound 1e-3). Both
/// runs of a pair use the same time step.
#[test]
fn stiff_structure_ring_is_the_rigid_ring_on_its_supports_at_the_meshes() {
    let step = ("solver.steps_per_mesh_cycle", "1200");
    let run = |s: &System| simulate(s, &OutputOptions::default(), &Caches::new()).unwrap();
    let modal = ("ring.model", "\"modal\"");
    let stiff = ("ring.stiffness_scale", "1e3");
    let rigid = fitted(&[step, stiff]);
    let k = rigid.ring_body().support.unwrap();
    let flex = fitted(&[modal, step, stiff]);
    let static_c = 1.0 / (1e3 * k.radial_n_per_m);
    let modes_c: f64 = flex
        .ring_model()
        .as_ref()
        .unwrap()
        .modes
        .iter()
        .filter(|md| md.order == 1 && md.orientation == Orientation::Cos)
        .map(|md| {
            let w = 2.0 * std::f64::consts::PI * md.frequency_hz;
            0.25 * (md.radial - md.tangential).powi(2) / (md.modal_mass * w * w)
        })
        .sum();
    assert!(modes_c > 0.0);
    let total_c = 1.0 / flex.lumped().k_ring + modes_c;
    assert!(rel(total_c, static_c) < 1e-9, "{total_c} vs {static_c}");
    let a = run(&rigid);
    let b = run(&flex);
    for m in METRICS {
        let (x, y) = (a.f64(m), b.f64(m));
        assert!(
            rel(y, x) < 5e-3,
            "{m}: rigid {x} vs 1e3× stiff structure {y}"
        );
    }
    let r_b = rigid.lumped().ring.radius;
    let kr = format!("{:e}", 1e3 * k.radial_n_per_m);
    let ku = format!("{:e}", 1e3 * k.torsional_on_radius(r_b));
    let blind = run(&fitted(&[
        step,
        stiff,
        ("supports.ring_bearing_n_per_m", &kr),
        ("supports.ring_torsional_n_per_m", &ku),
    ]));
    let m = "rms_rel_acc_ring_mean_m_s2";
    assert!(rel(b.f64(m), blind.f64(m)) > 1e-2, "{m}");
    let scale = ("ring.stiffness_scale", "100");
    let top = ("ring.max_frequency_hz", "1.0");
    let a100 = run(&fitted(&[top, step, scale]));
    let none = run(&fitted(&[modal, top, step, scale]));
    for m in METRICS {
        assert!(rel(none.f64(m), a100.f64(m)) < 1e-3, "{m}");
    }
}

/// The rigid ring on a structure whose modes come from it (docs/RING.md §7.3, "What N meshes
/// see"): its supports are the static ones (m = 1 translation, m = 0 twist) with the other
/// modes' quasi-static compliance at the N meshes added in the rigid ring's patterns. With N
/// equally spaced planets that is the closed form of the harmonics the meshes alias onto the
/// rigid ring: m ≡ 0 (mod N) onto the rotation u (the m = 0 torsion modes left out: k_θ holds
/// them), m ≡ ±1 (mod N) onto the translations (m = 1 left out: k_r holds it), each twin pair
/// ((sin α_r R)² + (cos α_r T)²)/(M ω²) and an m = 0 mode (−sin α_r R + cos α_r T)²/(M ω²)
/// (bound 1e-9 against the general pattern sums the code takes: round-off of sums over 33
/// modes). On the rotation the rigid ring is then the modal ring taken quasi-statically, to
/// the same bound (the torsion modes hold on u what the modal body gave up). With N = 3 under
/// the rated torque the meshes share the load alike, which loads the rotation only, so the two
/// models' static equilibria agree in every DOF but the ring's own (measured 3.7e-15 of the
/// largest displacement; bound 1e-9: two static solves of round-off size apart), while the
/// rigid ring on the static supports alone is more than 1 % away in the sun's twist. (A net
/// force would see the translations differ: there the modal ring's m = 1 modes enter the
/// meshes with (sin α_r R)² + (cos α_r T)² where its body gave up ((R − T)/2)², §7.3.)
#[test]
fn rigid_ring_on_a_structure_is_its_modal_ring_taken_quasi_statically_at_the_meshes() {
    let modal = ("ring.model", "\"modal\"");
    for n in ["3", "4", "5"] {
        let count = ("planets.count", n);
        let equal = ("planets.enforce_assembly", "false");
        let rigid = fitted(&[count, equal]);
        let flex = fitted(&[count, equal, modal]);
        let n: u32 = n.parse().unwrap();
        let (sa, ca) = flex.lumped().alpha_r.sin_cos();
        let (mut rot, mut torsion, mut tr) = (0.0, 0.0, 0.0);
        for md in &flex.ring_model().as_ref().unwrap().modes {
            let k = md.modal_stiffness();
            let (r, t) = (md.radial, md.tangential);
            let pair = 0.5 * ((sa * r).powi(2) + (ca * t).powi(2)) / k;
            match md.order {
                0 if r == 0.0 => torsion += (ca * t).powi(2) / k,
                0 => rot += (sa * r).powi(2) / k,
                m if m % n == 0 => rot += pair,
                1 => {}
                m if m % n == 1 || m % n == n - 1 => tr += pair,
                _ => {}
            }
        }
        let (lr, lf) = (rigid.lumped(), flex.lumped());
        let k = rigid.ring_body().support.unwrap();
        let ku_static = k.torsional_on_radius(lr.ring.radius);
        assert!(
            rel(1.0 / lr.ku_ring, 1.0 / ku_static + rot) < 1e-9,
            "N = {n} u"
        );
        assert!(
            rel(1.0 / lr.k_ring, 1.0 / k.radial_n_per_m + tr) < 1e-9,
            "N = {n} x, y"
        );
        let quasi_static = 1.0 / lf.ku_ring + torsion + rot;
        assert!(
            rel(1.0 / lr.ku_ring, quasi_static) < 1e-9,
            "N = {n} u, modal"
        );
        eprintln!(
            "N = {n}: rigid supports {:.4e} N/m radial, {:.4e} N/m on u; static {:.4e}, {:.4e}",
            lr.k_ring, lr.ku_ring, k.radial_n_per_m, ku_static
        );
        if n == 3 {
            let qr = equations(&rigid).static_equilibrium().unwrap();
            let qf = equations(&flex).static_equilibrium().unwrap();
            let lumped = Dofs { planets: 3 }.len();
            let big = qr.iter().fold(0.0f64, |a, v| a.max(v.abs()));
            let dofs = (0..lumped).filter(|i| !(Dofs::RING..Dofs::RING + 3).contains(i));
            let worst = dofs.map(|i| (qr[i] - qf[i]).abs()).fold(0.0, f64::max) / big;
            eprintln!("N = 3 static equilibrium: largest difference {worst:.2e} of the largest");
            assert!(worst < 1e-9, "{worst}");
            let blind = fitted(&[
                (
                    "supports.ring_bearing_n_per_m",
                    &format!("{:e}", k.radial_n_per_m),
                ),
                ("supports.ring_torsional_n_per_m", &format!("{ku_static:e}")),
            ]);
            let qb = equations(&blind).static_equilibrium().unwrap();
            let u = Dofs::SUN + 2;
            assert!(rel(qb[u], qf[u]) > 1e-2, "sun twist {} vs {}", qb[u], qf[u]);
        }
    }
}

/// The equations of motion of `s` (the run's inputs, assembled).
fn equations(s: &System) -> Dynamics {
    let caches = gearsweep::solve::inputs::Caches::new();
    let (sun, ring) = gearsweep::solve::inputs::cycle_tables(s, &caches).unwrap();
    let modes = gearsweep::solve::inputs::ring_modes(s);
    gearsweep::solve::assemble::assemble(s, sun, ring, modes.as_deref()).unwrap()
}

/// The m = 0 torsional split (docs/RING.md §7.3). The modal ring's body rests on the static
/// torsional stiffness less the coupled torsion modes' compliance, taken from the FE with the
/// static solution's surface averages: support plus modes is the static compliance to 1e-9.
/// Against the rigid ring on that static torsional support (the m = 0 solution alone), under
/// the rated torque the torsion modes carry their share of the static twist the ring
/// meshes see (the body's u_r plus Σ G_k q_k at the static equilibrium; the code that coupled
/// no m = 0 twist had them carry none). A torsion mode enters the meshes with the tangential
/// amplitude a rigid tooth on the twisting body carries to its pitch point, V̄ R_pitch / R, so
/// cos α_r T = r_b θ is the lumped ring's u and the modes hold on u exactly what the support
/// gave up: the parameters' static compliance on u, 1/k_u,modal + Σ G_k²/(M_k ω_k²), is the
/// rigid ring's 1/k_u to 1e-9 (round-off of two subtractions), and so is the static twist at
/// the meshes (measured 1.0e-14: the N = 3 equally spaced meshes put no net force on the
/// translations, so nothing else loads the twist; 1e-9 leaves room for the static solve's
/// round-off). The code that took T at the mesh point (mid-width
/// of the inner surface R) with lever cos α_r gave 1.0674 (the factors (R cos α_r / r_b)² =
/// 1.0565 and (V_probe / V̄)² = 1.0106, both printed).
#[test]
fn fitted_ring_twist_at_the_meshes_is_split_between_support_and_torsion_modes() {
    let modal = ("ring.model", "\"modal\"");
    let flex = fitted(&[modal]);
    let body = flex.ring_body();
    let (k, held) = (body.support.unwrap(), body.modal_support.unwrap());
    let st = body.structure.as_ref().unwrap();
    let (elastic, _) = fe_inputs(st, flex.material());
    let surface = mesh_surface(st);
    let fe = body.fe_modes.as_ref().unwrap();
    let coupled: Vec<_> = fe.modes.iter().filter(|f| f.freq_hz <= 3000.0).collect();
    let opts = FeOptions::default();
    let fe_c = |modes: &[&gearsweep::model::ring_fe::FeMode]| {
        statics::modal_torsional_compliance(
            &st.section,
            &elastic,
            &opts,
            &surface,
            modes.iter().copied(),
        )
        .unwrap()
    };
    let c = fe_c(&coupled);
    let c_static = 1.0 / k.torsional_n_m_per_rad;
    let total = 1.0 / held.torsional_n_m_per_rad + c;
    assert!(rel(total, c_static) < 1e-9, "{total} vs {c_static}");
    let share = c / c_static;
    let r_b = flex.lumped().ring.radius;
    assert!(rel(flex.lumped().ku_ring, held.torsional_on_radius(r_b)) < 1e-12);
    // The rigid ring on the m = 0 static solution alone (its default adds the m = 3 and 6
    // shapes the three meshes load in phase: the test above).
    let ku_static = format!("{:e}", k.torsional_on_radius(r_b));
    let rigid = fitted(&[("supports.ring_torsional_n_per_m", &ku_static)]);
    let ku_rigid = rigid.lumped().ku_ring;
    assert!(rel(ku_rigid, k.torsional_on_radius(r_b)) < 1e-12);
    let u = Dofs::RING + 2;
    let twist_rigid = equations(&rigid).static_equilibrium().unwrap()[u];
    let d = equations(&flex);
    let q = d.static_equilibrium().unwrap();
    let r = d.ring().unwrap();
    let torsion: Vec<usize> = (0..r.modes.len())
        .filter(|&j| r.modes[j].order == 0 && r.modes[j].radial.abs() < 1e-6)
        .collect();
    assert_eq!(torsion.len(), 1, "one torsion mode below 3 kHz");
    let twist_modes: f64 = torsion
        .iter()
        .map(|&j| r.gradient(j, 0, 0.0).0 * q[r.first + j])
        .sum();
    let twist_flex = q[u] + twist_modes;
    let c_modes: f64 = torsion
        .iter()
        .map(|&j| {
            let md = &r.modes[j];
            r.gradient(j, 0, 0.0).0.powi(2) / (md.mass * md.omega * md.omega)
        })
        .sum();
    let ratio = (1.0 / flex.lumped().ku_ring + c_modes) * ku_rigid;
    // The two factors the mesh-point lever had (one torsion mode).
    let f = coupled
        .iter()
        .find(|f| f.family == gearsweep::model::ring_fe::Family::Torsional)
        .unwrap();
    let v_bar =
        (fe_c(&[f]) * (2.0 * std::f64::consts::PI * f.freq_hz * surface.r_m).powi(2)).sqrt();
    let lever = (surface.r_m * r.cos_ar / r_b).powi(2);
    let point = (f.at_probes[0][1] / v_bar).powi(2);
    let twist_ratio = twist_flex / twist_rigid;
    eprintln!(
        "k_θ {:.6e} N·m/rad, modal {:.6e}; torsion share {share:.5}; twist rigid \
         {twist_rigid:.6e} m, modal {twist_flex:.6e} m (modes {twist_modes:.6e}); ratio \
         {twist_ratio:.12} (−1: {:.3e}; parameters {ratio:.12}); mesh-point lever² {lever:.5}, \
         (V_probe/V̄)² {point:.5}",
        k.torsional_n_m_per_rad,
        held.torsional_n_m_per_rad,
        twist_ratio - 1.0,
    );
    assert!(share > 0.1 && share < 1.0, "{share}");
    assert!(
        twist_modes / twist_flex > 0.5 * share,
        "{twist_modes} of {twist_flex}"
    );
    assert!(rel(c_modes, c * r_b * r_b) < 1e-9, "{c_modes}");
    assert!(rel(ratio, 1.0) < 1e-9, "{ratio}");
    assert!(
        rel(twist_ratio, 1.0) < 1e-9,
        "{twist_flex} vs {twist_rigid}"
    );
}
