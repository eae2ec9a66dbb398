//! Acceptance oracles of the ring FE against published and closed-form solutions.

use super::section::{Block, Clamp, Section};
use super::*;
use crate::model::reference::published;
use std::f64::consts::PI;

/// A published ring-FE reference value.
fn reference(case: &str, quantity: &str) -> f64 {
    published()
        .ring_fe_value(case, quantity)
        .unwrap_or_else(|| panic!("published.toml has no ring_fe {case} {quantity}"))
}

/// Steel of the thick-ring example: 210 GPa, ν 0.3, 7850 kg/m³.
const STEEL: Elastic = Elastic {
    youngs_pa: 210e9,
    poisson: 0.3,
    density_kg_m3: 7850.0,
};

fn block(r_in_m: f64, r_out_m: f64, z_min_m: f64, z_max_m: f64) -> Block {
    Block {
        r_in_m,
        r_out_m,
        z_min_m,
        z_max_m,
    }
}

/// Frequencies (Hz) of the non-rigid modes of `family` at harmonic `m`, ascending.
fn freqs(modes: &FeModes, m: u32, family: Family) -> Vec<f64> {
    modes
        .modes
        .iter()
        .filter(|x| x.harmonic == m && x.family == family && x.class != ModeClass::RigidBody)
        .map(|x| x.freq_hz)
        .collect()
}

/// Hoppe's in-plane frequency of a free thin ring, Hz.
fn hoppe_hz(mat: &Elastic, r_m: f64, t_m: f64, m: u32) -> f64 {
    let m = f64::from(m);
    let i_over_a = t_m * t_m / 12.0;
    let w2 = mat.youngs_pa * i_over_a * m * m * (m * m - 1.0).powi(2)
        / (mat.density_kg_m3 * r_m.powi(4) * (m * m + 1.0));
    w2.sqrt() / (2.0 * PI)
}

/// Free thin ring, R/t = 30 (R = 0.3 m, t = 10 mm radial, 10 mm axial): the in-plane flexural
/// modes m = 2..7 against Hoppe within 1 %. The thin-ring formula neglects shear and rotary
/// inertia, O((m t/R)²) ≈ 0.6 % at m = 7 here, so 1 % covers theory, not the mesh (which is
/// converged to < 0.05 %).
#[test]
fn thin_free_ring_matches_hoppe() {
    let (r, t) = (0.3, 0.01);
    let s = Section {
        blocks: vec![block(r - t / 2.0, r + t / 2.0, 0.0, t)],
        clamps: vec![],
    };
    let opts = FeOptions {
        harmonic_max: 7,
        element_size_m: 0.005,
        min_divisions: 2,
        modes_per_harmonic: 4,
    };
    let modes = analyse(&s, &STEEL, &opts, &[]).unwrap();
    for m in 2..=7 {
        let fe = freqs(&modes, m, Family::Symmetric);
        let inplane = modes
            .modes
            .iter()
            .find(|x| {
                x.harmonic == m
                    && x.family == Family::Symmetric
                    && x.class == ModeClass::NodalDiameter
            })
            .unwrap();
        let h = hoppe_hz(&STEEL, r, t, m);
        let dev = inplane.freq_hz / h - 1.0;
        eprintln!(
            "m {m}: FE {:.3} Hoppe {h:.3} dev {:+.3} % ({fe:?})",
            inplane.freq_hz,
            100.0 * dev
        );
        assert!(dev.abs() < 0.01, "m = {m}: {} vs {h}", inplane.freq_hz);
    }
}

/// The lowest mode of harmonic `m` and `family` whose class is `class`.
fn first(modes: &FeModes, m: u32, family: Family, class: ModeClass) -> &FeMode {
    modes
        .modes
        .iter()
        .find(|x| x.harmonic == m && x.family == family && x.class == class)
        .unwrap_or_else(|| panic!("no {class:?} mode at m = {m} ({family:?})"))
}

/// The thick ring of the method notes: R = 0.30 m, 30 mm radial × 88 mm axial, steel.
fn thick_ring() -> Section {
    Section {
        blocks: vec![block(0.285, 0.315, 0.0, 0.088)],
        clamps: vec![],
    }
}

/// Thick free ring (t/R = 0.1) against a 3-D solid model of the same ring: in-plane m = 2..7
/// within 0.5 % (both are solid models of one body; the 3-D mesh is converged to 0.15 %, the
/// axisymmetric one to 0.05 %), breathing within 0.5 %; and the documented drift of Hoppe's
/// thin-ring formula, which runs high by 0.3 % at m = 2 to ≈ 6 % at m = 7 (shear and rotary
/// inertia, O((m t/R)²)): checked as FE below Hoppe by 0–1 % at m = 2 and 4–8 % at m = 7.
#[test]
fn thick_free_ring_matches_3d_model_and_drifts_from_hoppe() {
    let opts = FeOptions {
        harmonic_max: 7,
        modes_per_harmonic: 4,
        ..FeOptions::default()
    };
    let modes = analyse(&thick_ring(), &STEEL, &opts, &[]).unwrap();
    for m in 2..=7 {
        let fe = first(&modes, m, Family::Symmetric, ModeClass::NodalDiameter).freq_hz;
        let ccx = reference("thick-ring-3d", &format!("in_plane_m{m}_hz"));
        let h = hoppe_hz(&STEEL, 0.3, 0.03, m);
        eprintln!(
            "m {m}: FE {fe:.2} 3-D {ccx:.2} ({:+.3} %) Hoppe {h:.2} ({:+.2} %)",
            100.0 * (fe / ccx - 1.0),
            100.0 * (fe / h - 1.0)
        );
        assert!((fe / ccx - 1.0).abs() < 0.005, "m = {m}: {fe} vs {ccx}");
        let drift = 1.0 - fe / h;
        match m {
            2 => assert!((0.0..0.01).contains(&drift), "m 2 drift {drift}"),
            7 => assert!((0.04..0.08).contains(&drift), "m 7 drift {drift}"),
            _ => {}
        }
    }
    // The deep section also has a lower m = 0 radial mode (the section rocking about its
    // centroid, u_r ∝ z); the breathing mode is the one with uniform u_r: among the
    // breathing-class modes the one nearest the 3-D value, which must lie within 0.5 %.
    let ccx = reference("thick-ring-3d", "breathing_hz");
    let br = modes
        .modes
        .iter()
        .filter(|x| x.class == ModeClass::Breathing)
        .map(|x| x.freq_hz)
        .min_by(|a, b| (a / ccx - 1.0).abs().total_cmp(&(b / ccx - 1.0).abs()))
        .unwrap();
    assert!((br / ccx - 1.0).abs() < 0.005, "breathing {br} vs {ccx}");
}

/// Out-of-plane frequency of a free thin ring (Love; Blevins): ω² = E I m²(m²−1)² /
/// (ρ A R⁴ (m² + E I / (G J))), Hz.
fn out_of_plane_hz(mat: &Elastic, r_m: f64, i_m4: f64, j_m4: f64, a_m2: f64, m: u32) -> f64 {
    let m = f64::from(m);
    let g = mat.youngs_pa / (2.0 * (1.0 + mat.poisson));
    let w2 = mat.youngs_pa * i_m4 * m * m * (m * m - 1.0).powi(2)
        / (mat.density_kg_m3 * a_m2 * r_m.powi(4) * (m * m + mat.youngs_pa * i_m4 / (g * j_m4)));
    w2.sqrt() / (2.0 * PI)
}

/// Free thin ring of square section (R/t = 30): the out-of-plane (axial) modes m = 2..4
/// against the Love/Blevins formula within 1 %, with the Saint-Venant torsion constant of a
/// square, J = 0.1406 a⁴ (Timoshenko & Goodier); the formula neglects shear and rotary
/// inertia, O((m t/R)²) < 0.2 % here, and the torsion constant is given to 4 digits.
#[test]
fn thin_free_ring_out_of_plane_matches_love() {
    let (r, t) = (0.3, 0.01);
    let s = Section {
        blocks: vec![block(r - t / 2.0, r + t / 2.0, 0.0, t)],
        clamps: vec![],
    };
    let opts = FeOptions {
        harmonic_max: 4,
        element_size_m: 0.005,
        min_divisions: 2,
        modes_per_harmonic: 4,
    };
    let modes = analyse(&s, &STEEL, &opts, &[]).unwrap();
    for m in 2..=4 {
        let fe = first(&modes, m, Family::Symmetric, ModeClass::Coupling).freq_hz;
        let f = out_of_plane_hz(&STEEL, r, t.powi(4) / 12.0, 0.1406 * t.powi(4), t * t, m);
        eprintln!(
            "m {m}: FE {fe:.3} Love {f:.3} ({:+.3} %)",
            100.0 * (fe / f - 1.0)
        );
        assert!((fe / f - 1.0).abs() < 0.01, "m = {m}: {fe} vs {f}");
    }
}

/// Rigid-body motions: a free body has exactly 2 zero modes per family at m = 1 (translation
/// and tilt), one radial–axial (axial translation) and one torsional (spin) at m = 0, none
/// at m ≥ 2; a clamp removes all of them.
#[test]
fn rigid_modes_of_a_free_body_and_none_when_clamped() {
    let mut s = thick_ring();
    let opts = FeOptions {
        harmonic_max: 3,
        element_size_m: 0.01,
        min_divisions: 2,
        modes_per_harmonic: 4,
    };
    let count = |modes: &FeModes, m: u32, family: Family| {
        modes
            .modes
            .iter()
            .filter(|x| x.harmonic == m && x.family == family && x.class == ModeClass::RigidBody)
            .count()
    };
    let free = analyse(&s, &STEEL, &opts, &[]).unwrap();
    assert_eq!(count(&free, 0, Family::RadialAxial), 1);
    assert_eq!(count(&free, 0, Family::Torsional), 1);
    assert_eq!(count(&free, 1, Family::Symmetric), 2);
    assert_eq!(count(&free, 1, Family::Antisymmetric), 2);
    for m in 2..=3 {
        assert_eq!(count(&free, m, Family::Symmetric), 0);
    }
    // The first elastic mode is far above the rigid ones (not a near-zero misclassified).
    assert!(
        free.modes
            .iter()
            .filter(|x| x.class != ModeClass::RigidBody)
            .all(|x| x.freq_hz > 100.0)
    );
    s.clamps.push(Clamp::AxialFace {
        z_m: 0.0,
        r_min_m: 0.285,
        r_max_m: 0.315,
    });
    let clamped = analyse(&s, &STEEL, &opts, &[]).unwrap();
    assert!(
        clamped
            .modes
            .iter()
            .all(|x| x.class != ModeClass::RigidBody && x.freq_hz > 1.0)
    );
}

/// Annular plate, clamped inside (r = b), free outside (r = a = 1 m), h/a = 0.002, steel:
/// λ² = ω a² √(ρh/D) of n = 0..3 nodal diameters and the first nodal circle against the exact
/// Kirchhoff solution within 1 % for b/a = 0.1, 0.3, 0.5, 0.7. The 3-D solid departs from
/// Kirchhoff by shear and rotary inertia, O((k h)²) with k the bending wavenumber: below
/// 0.1 % at h/a = 0.002 even for the nodal circle at b/a = 0.7; the mesh (two elements through
/// the thickness, 10 mm long) is converged to 0.2 %.
#[test]
fn annular_plate_clamped_free_matches_leissa() {
    let (a, h): (f64, f64) = (1.0, 0.002);
    let d = STEEL.youngs_pa * h.powi(3) / (12.0 * (1.0 - STEEL.poisson.powi(2)));
    let lambda2 = |f: f64| 2.0 * PI * f * a * a * (STEEL.density_kg_m3 * h / d).sqrt();
    for b in [0.1, 0.3, 0.5, 0.7] {
        let s = Section {
            blocks: vec![block(b, a, 0.0, h)],
            clamps: vec![Clamp::RadialFace {
                r_m: b,
                z_min_m: 0.0,
                z_max_m: h,
            }],
        };
        let opts = FeOptions {
            harmonic_max: 3,
            element_size_m: 0.01,
            min_divisions: 2,
            modes_per_harmonic: 3,
        };
        let modes = analyse(&s, &STEEL, &opts, &[]).unwrap();
        let mut got = Vec::new();
        for n in 0..=3u32 {
            let (fam, class) = if n == 0 {
                (Family::RadialAxial, ModeClass::NodalCircle)
            } else {
                (Family::Symmetric, ModeClass::Coupling)
            };
            got.push((
                format!("n{n}"),
                lambda2(first(&modes, n, fam, class).freq_hz),
            ));
        }
        let circles: Vec<f64> = modes
            .modes
            .iter()
            .filter(|x| x.harmonic == 0 && x.class == ModeClass::NodalCircle)
            .map(|x| lambda2(x.freq_hz))
            .collect();
        got.push(("n0s1".into(), circles[1]));
        for (q, fe) in got {
            let exact = reference("annular-plate-clamped-free", &format!("lambda2_b{b}_{q}"));
            eprintln!(
                "b/a {b} {q}: FE {fe:.4} exact {exact:.4} ({:+.3} %)",
                100.0 * (fe / exact - 1.0)
            );
            assert!(
                (fe / exact - 1.0).abs() < 0.01,
                "b/a {b} {q}: {fe} vs {exact}"
            );
        }
    }
}

/// Clamped–clamped cylinder (R 0.1 m, L 0.4 m, t 0.01 m; E 200 GPa, ν 0.3, ρ 7800): the
/// fundamental is the n = 2 mode at the published 1701 Hz within 2 % (the reference is a
/// shell model; a solid of t/R = 0.1 differs by transverse shear, about 1 %), and the first
/// torsional mode the exact shear wave c_s/(2L) and the published 3926 Hz within 0.5 %
/// (uniform twist is exact in both models; 0.5 % covers the 4-digit reference).
#[test]
fn clamped_cylinder_matches_published() {
    let mat = Elastic {
        youngs_pa: 200e9,
        poisson: 0.3,
        density_kg_m3: 7800.0,
    };
    let s = Section {
        blocks: vec![block(0.095, 0.105, 0.0, 0.4)],
        clamps: vec![
            Clamp::AxialFace {
                z_m: 0.0,
                r_min_m: 0.095,
                r_max_m: 0.105,
            },
            Clamp::AxialFace {
                z_m: 0.4,
                r_min_m: 0.095,
                r_max_m: 0.105,
            },
        ],
    };
    let opts = FeOptions {
        harmonic_max: 6,
        modes_per_harmonic: 3,
        ..FeOptions::default()
    };
    let modes = analyse(&s, &mat, &opts, &[]).unwrap();
    let fund = &modes.modes[0];
    let f_ref = reference("clamped-cylinder", "fundamental_n2_hz");
    eprintln!(
        "fundamental m {} {:.1} Hz vs {f_ref}",
        fund.harmonic, fund.freq_hz
    );
    assert_eq!(fund.harmonic, 2);
    assert!((fund.freq_hz / f_ref - 1.0).abs() < 0.02);
    let tor = first(&modes, 0, Family::Torsional, ModeClass::Torsion).freq_hz;
    let g = mat.youngs_pa / (2.0 * (1.0 + mat.poisson));
    let exact = (g / mat.density_kg_m3).sqrt() / (2.0 * 0.4);
    let t_ref = reference("clamped-cylinder", "torsion_hz");
    eprintln!("torsion {tor:.1} exact {exact:.1} published {t_ref}");
    assert!((tor / exact - 1.0).abs() < 1e-3);
    assert!((tor / t_ref - 1.0).abs() < 0.005);
}

/// Normalisation at the mesh circle of a thin free ring: the breathing mode's mass is the
/// ring's mass 2π R A ρ, an in-plane m-ND mode's is the inextensional ρ A π R (1 + 1/m²) with
/// T = V/U = −1/m, within 1 % (thin-ring kinematics, O((t/R)²) with R/t = 30; the probe sits
/// on the centroid circle).
#[test]
fn modal_mass_at_the_mesh_circle_is_the_thin_ring_mass() {
    let (r, t) = (0.3, 0.01);
    let s = Section {
        blocks: vec![block(r - t / 2.0, r + t / 2.0, 0.0, t)],
        clamps: vec![],
    };
    let opts = FeOptions {
        harmonic_max: 3,
        element_size_m: 0.005,
        min_divisions: 2,
        modes_per_harmonic: 3,
    };
    let probe = Point {
        r_m: r,
        z_m: t / 2.0,
    };
    let modes = analyse(&s, &STEEL, &opts, &[probe]).unwrap();
    let rho_a = STEEL.density_kg_m3 * t * t;
    let br = first(&modes, 0, Family::RadialAxial, ModeClass::Breathing);
    let mass = br.modal_mass_kg.unwrap();
    assert!(
        (mass / (2.0 * PI * r * rho_a) - 1.0).abs() < 0.01,
        "breathing {mass}"
    );
    for m in 2..=3 {
        for family in [Family::Symmetric, Family::Antisymmetric] {
            let md = first(&modes, m, family, ModeClass::NodalDiameter);
            let f = md.ring_mode_fields().unwrap();
            let mf = f64::from(m);
            let expect = rho_a * PI * r * (1.0 + 1.0 / (mf * mf));
            assert!(
                (f.modal_mass_kg / expect - 1.0).abs() < 0.01,
                "m {m}: {}",
                f.modal_mass_kg
            );
            assert!(
                (f.tangential * mf + 1.0).abs() < 0.01,
                "m {m}: T = {}",
                f.tangential
            );
            assert_eq!(
                f.orientation == Orientation::Sin,
                family == Family::Antisymmetric
            );
            // Unit 3-D modal mass: the energy split sums to 1.
            assert!((md.energy_split.iter().sum::<f64>() - 1.0).abs() < 1e-12);
        }
    }
    // A torsional mode has no radial amplitude at the mesh circle: flagged, not divided.
    let tor = first(&modes, 0, Family::Torsional, ModeClass::Torsion);
    assert_eq!(tor.modal_mass_kg, None);
    assert_eq!(tor.ring_mode_fields(), None);
}

/// Bad input is a typed error, not a panic or a huge allocation.
#[test]
fn bad_input_is_a_typed_error() {
    let opts = FeOptions::default();
    let empty = Section::default();
    assert_eq!(
        analyse(&empty, &STEEL, &opts, &[]),
        Err(RingFeError::NoBlocks)
    );
    let thin = Section {
        blocks: vec![block(0.3, 0.3, 0.0, 0.01)],
        clamps: vec![],
    };
    assert_eq!(
        analyse(&thin, &STEEL, &opts, &[]),
        Err(RingFeError::DegenerateBlock { index: 0 })
    );
    let overlap = Section {
        blocks: vec![block(0.3, 0.32, 0.0, 0.01), block(0.31, 0.33, 0.005, 0.02)],
        clamps: vec![],
    };
    assert_eq!(
        analyse(&overlap, &STEEL, &opts, &[]),
        Err(RingFeError::Overlap {
            first: 0,
            second: 1
        })
    );
    let mut ring = thick_ring();
    ring.clamps.push(Clamp::AxialFace {
        z_m: 0.5,
        r_min_m: 0.2,
        r_max_m: 0.4,
    });
    assert_eq!(
        analyse(&ring, &STEEL, &opts, &[]),
        Err(RingFeError::ClampOffSection { index: 0 })
    );
    let ring = thick_ring();
    let outside = Point { r_m: 0.1, z_m: 0.0 };
    assert!(matches!(
        analyse(&ring, &STEEL, &opts, &[outside]),
        Err(RingFeError::ProbeOutside { index: 0, .. })
    ));
    let tiny = FeOptions {
        element_size_m: 1e-6,
        ..opts
    };
    assert!(matches!(
        analyse(&ring, &STEEL, &tiny, &[]),
        Err(RingFeError::TooManyElements { .. })
    ));
    let soft = Elastic {
        poisson: 0.5,
        ..STEEL
    };
    assert_eq!(
        analyse(&ring, &soft, &opts, &[]),
        Err(RingFeError::Material)
    );
}

/// The L-ring of the bench (rim 25 mm × 88 mm, axial web, bolted radial flange).
fn l_ring() -> Section {
    Section {
        blocks: vec![
            block(0.295, 0.320, 0.0, 0.088),
            block(0.310, 0.320, 0.088, 0.126),
            block(0.310, 0.360, 0.126, 0.138),
        ],
        clamps: vec![Clamp::AxialFace {
            z_m: 0.138,
            r_min_m: 0.320,
            r_max_m: 0.360,
        }],
    }
}

/// The default refinement is converged: every L-ring mode below 3 kHz (harmonics 0..=10)
/// within 0.5 % of a mesh of half the element size (quadratic elements converge as h⁴ in
/// frequency, so the finer mesh is within 0.05 % of the limit), and the mesh-circle modal
/// mass of the in-plane modes within 5 % (the acceptance bound on mesh-point displacements).
#[test]
fn default_mesh_is_converged_on_an_l_ring() {
    let probes = [Point {
        r_m: 0.3078,
        z_m: 0.044,
    }];
    let coarse = analyse(&l_ring(), &STEEL, &FeOptions::default(), &probes).unwrap();
    let fine_opts = FeOptions {
        element_size_m: 0.5 * FeOptions::default().element_size_m,
        ..FeOptions::default()
    };
    let fine = analyse(&l_ring(), &STEEL, &fine_opts, &probes).unwrap();
    let mut checked = 0;
    for f in fine.modes.iter().filter(|x| x.freq_hz < 3000.0) {
        let same = |x: &&FeMode| x.harmonic == f.harmonic && x.family == f.family;
        let rank = fine
            .modes
            .iter()
            .filter(same)
            .take_while(|x| x.freq_hz < f.freq_hz)
            .count();
        let c = coarse.modes.iter().filter(same).nth(rank).unwrap();
        let dev = c.freq_hz / f.freq_hz - 1.0;
        eprintln!(
            "m {} {:?} {:?}: {:.2} vs {:.2} ({:+.3} %)",
            f.harmonic,
            f.family,
            f.class,
            c.freq_hz,
            f.freq_hz,
            100.0 * dev
        );
        assert!(dev.abs() < 0.005, "{f:?}");
        if let (Some(a), Some(b), ModeClass::NodalDiameter) =
            (c.modal_mass_kg, f.modal_mass_kg, f.class)
        {
            assert!((a / b - 1.0).abs() < 0.05, "mass {a} vs {b}");
        }
        checked += 1;
    }
    assert!(checked >= 10, "{checked} modes below 3 kHz");
}

/// A tube r = `ri`..`ro` (m), z = 0..`l` (m), clamped over its face at z = 0.
fn clamped_tube(ri: f64, ro: f64, l: f64) -> Section {
    Section {
        blocks: vec![block(ri, ro, 0.0, l)],
        clamps: vec![Clamp::AxialFace {
            z_m: 0.0,
            r_min_m: ri,
            r_max_m: ro,
        }],
    }
}

/// A thin tube (R = 0.1 m mean, t = 5 mm, L = 2 m) clamped on its end face z = 0, loaded over
/// its whole inner surface, as a cantilever. Torsion (uniform torque per length, twist
/// averaged over the length): k_θ = 3 G J / L with J = π(r_o⁴ − r_i⁴)/2, exact for a circular
/// tube in St Venant torsion (the load on the inner surface instead of spread through the wall
/// adds a through-thickness shear of the thin wall). Bending (uniform
/// lateral load, deflection averaged over the length): δ = F L³/(20 E I) + F L/(3 κ G A)
/// (Timoshenko beam; κ = 0.5 for a thin tube, Cowper 1966, J. Appl. Mech. 33:335; the shear
/// term is 4 % of δ here). Tolerance 2 %: beam theory against the solid (Poisson's effect at
/// the clamp and the surface load's through-thickness shear), not the mesh.
#[test]
fn static_support_stiffness_of_a_clamped_tube_is_the_cantilevers() {
    let (rm, t, l) = (0.1, 0.005, 2.0);
    let (ri, ro) = (rm - t / 2.0, rm + t / 2.0);
    let s = clamped_tube(ri, ro, l);
    let opts = FeOptions {
        element_size_m: 0.01,
        ..FeOptions::default()
    };
    let surface = statics::Surface {
        r_m: ri,
        z_min_m: 0.0,
        z_max_m: l,
    };
    let k = statics::support_stiffness(&s, &STEEL, &opts, &surface).unwrap();
    let g = STEEL.youngs_pa / (2.0 * (1.0 + STEEL.poisson));
    let j = PI * (ro.powi(4) - ri.powi(4)) / 2.0;
    let kt = 3.0 * g * j / l;
    let dev_t = k.torsional_n_m_per_rad / kt - 1.0;
    assert!(dev_t.abs() < 0.02, "torsion {dev_t:+.4}");
    let i = PI * (ro.powi(4) - ri.powi(4)) / 4.0;
    let a = PI * (ro * ro - ri * ri);
    let delta = l.powi(3) / (20.0 * STEEL.youngs_pa * i) + l / (3.0 * 0.5 * g * a);
    let dev_r = k.radial_n_per_m * delta - 1.0;
    assert!(dev_r.abs() < 0.02, "bending {dev_r:+.4}");
    // A free body has no static stiffness.
    let free = Section {
        clamps: vec![],
        ..s
    };
    assert_eq!(
        statics::support_stiffness(&free, &STEEL, &opts, &surface),
        Err(RingFeError::Free)
    );
}

/// The clamped m = 0 torsional set has no rigid motion, so its static compliance is the modal
/// expansion over all its modes (statics module docs): on a tube small enough for the dense
/// eigensolver to return every mode of both m = 0 sets (2 × 5 elements), Σ V̄_k²/(ω_k² R²) of
/// the surface averages equals 1/k_θ of the static solution to 1e-9 (round-off of some 50
/// eigenpairs), whether summed by `modal_torsional_compliance` or from the per-mode averages of
/// `torsion_surface_tangential` (`None` for every mode but the torsion modes). The
/// lowest torsion mode alone holds part of it; the support less that part plus the part is
/// 1/k_θ again (1e-12), and a part as large as 1/k_θ is refused.
#[test]
fn torsion_modes_sum_to_the_static_torsional_compliance() {
    let (ri, ro, l) = (0.1, 0.105, 0.1);
    let s = clamped_tube(ri, ro, l);
    let opts = FeOptions {
        element_size_m: 0.02,
        harmonic_max: 0,
        modes_per_harmonic: 1000,
        ..FeOptions::default()
    };
    let surface = statics::Surface {
        r_m: ri,
        z_min_m: 0.0,
        z_max_m: l,
    };
    let probe = Point {
        r_m: ri,
        z_m: 0.5 * l,
    };
    let fe = analyse(&s, &STEEL, &opts, &[probe]).unwrap();
    let torsion: Vec<&FeMode> = fe
        .modes
        .iter()
        .filter(|f| f.family == Family::Torsional)
        .collect();
    // Every torsional equation gives a mode: one V per unclamped node, half the radial–axial
    // set's (U, W) count, which is `dof` (the larger set at m = 0).
    assert_eq!(
        torsion.len(),
        fe.dof / 2,
        "torsion modes of {} equations",
        fe.dof
    );
    let k = statics::support_stiffness(&s, &STEEL, &opts, &surface).unwrap();
    let all =
        statics::modal_torsional_compliance(&s, &STEEL, &opts, &surface, fe.modes.iter()).unwrap();
    let c_static = 1.0 / k.torsional_n_m_per_rad;
    assert!((all / c_static - 1.0).abs() < 1e-9, "{all} vs {c_static}");
    // The per-mode surface averages are the same V̄_k: Some for the torsion modes only, and
    // their modal sum is 1/k_θ again.
    let v_bar =
        statics::torsion_surface_tangential(&s, &STEEL, &opts, &surface, &fe.modes).unwrap();
    let from_v: f64 = fe
        .modes
        .iter()
        .zip(&v_bar)
        .map(|(f, v)| {
            assert_eq!(v.is_some(), f.family == Family::Torsional, "{:?}", f.family);
            let w = 2.0 * PI * f.freq_hz * ri;
            v.map_or(0.0, |v| v * v / (w * w))
        })
        .sum();
    assert!(
        (from_v / c_static - 1.0).abs() < 1e-9,
        "{from_v} vs {c_static}"
    );
    let lowest = torsion
        .iter()
        .copied()
        .min_by(|a, b| a.freq_hz.total_cmp(&b.freq_hz));
    let part = statics::modal_torsional_compliance(&s, &STEEL, &opts, &surface, lowest).unwrap();
    assert!(part > 0.0 && part < c_static, "{part} of {c_static}");
    let held = k.less_torsional_compliance(part).unwrap();
    assert_eq!(held.radial_n_per_m, k.radial_n_per_m);
    let total = 1.0 / held.torsional_n_m_per_rad + part;
    assert!(
        (total / c_static - 1.0).abs() < 1e-12,
        "{total} vs {c_static}"
    );
    assert_eq!(k.less_torsional_compliance(c_static), None);
}

/// The cache analyses each distinct input once and shares it: the same section twice is one
/// analysis, a section 1 µm thicker is another.
#[test]
fn the_cache_analyses_each_distinct_section_once() {
    let section = |t: f64| Section {
        blocks: vec![block(0.3, 0.3 + t, 0.0, 0.02)],
        clamps: vec![Clamp::RadialFace {
            r_m: 0.3 + t,
            z_min_m: 0.0,
            z_max_m: 0.02,
        }],
    };
    let opts = FeOptions {
        harmonic_max: 2,
        modes_per_harmonic: 2,
        element_size_m: 0.01,
        ..FeOptions::default()
    };
    let probe = [Point {
        r_m: 0.3,
        z_m: 0.01,
    }];
    let cache = RingFeCache::new();
    let a = cache.modes(&section(0.01), &STEEL, &opts, &probe).unwrap();
    let b = cache.modes(&section(0.01), &STEEL, &opts, &probe).unwrap();
    assert!(std::sync::Arc::ptr_eq(&a, &b));
    assert_eq!(cache.analyses(), 1);
    let c = cache
        .modes(&section(0.010001), &STEEL, &opts, &probe)
        .unwrap();
    assert_eq!(cache.analyses(), 2);
    assert_ne!(a.modes[0].freq_hz, c.modes[0].freq_hz);
    assert_eq!(*a, analyse(&section(0.01), &STEEL, &opts, &probe).unwrap());
}
