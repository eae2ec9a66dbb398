//! Verification computations (docs/VALIDATION.md) that need more than one metric: the moving-load beat of
//! the rim displacement (the paper's Fig. 8), the linear frequency-domain check, and the modal
//! forces behind the selection rules (Parker 2000; Parker & Lin 2004; docs/REFERENCES.md).
//!
//! Owns the numbers; the tests (`tests/it/{physics,ring}.rs`) assert them against their sources
//! and `gearsweep validate` (`report::validation`) tabulates the same numbers in
//! docs/VALIDATION.md, so each check is computed in one place.

use std::f64::consts::PI;

use realfft::RealFftPlanner;

use crate::model::geometry;
use crate::model::lumped::{LumpedModel, MeshKind};
use crate::model::ring::RingModeType;
use crate::model::system::System;
use crate::post::metrics;
use crate::post::record::{RunOutput, Value};
use crate::post::run::RunError;
use crate::post::spectrum::amplitude_spectrum;
use crate::solve::dynamics;
use crate::solve::modal::{self, ModeClass};
use crate::solve::run::{Caches, Solved, equations, solve};

/// The beat signature of the rim radial displacement around the mesh frequency.
#[derive(Debug, Clone, PartialEq)]
pub struct Beat {
    /// Carrier orders (fixed-frame frequency / f_carrier) of the two largest spectral lines
    /// within ±20 orders of the mesh order z_r, ascending.
    pub top_orders: [f64; 2],
    /// Spectral bin width in carrier orders (1 / revolutions of the steady window).
    pub bin_orders: f64,
    /// Period of the dominant envelope oscillation, in mesh cycles.
    pub envelope_period_mesh_cycles: f64,
}

/// Beat of a flexible-ring run's rim displacement (the paper's Fig. 8): the
/// two largest lines near f_mesh, and the envelope period. The envelope is the magnitude of the
/// band-limited analytic signal (orders z_r ± 20), its period the inverse of the envelope
/// spectrum's largest non-zero line. Two travelling components at (z_r ± m) f_carrier beat with
/// period f_mesh/(2 m f_carrier) = z_r/(2m) mesh cycles.
pub fn rim_beat(s: &Solved, f_mesh: f64, f_carrier: f64, z_r: u32) -> Option<Beat> {
    let r = &s.response;
    if r.rim.len() < 16 {
        return None;
    }
    let revs = s.plan.revolutions as f64;
    let mesh_order = f64::from(z_r);
    let mut planner = RealFftPlanner::new();
    let (f, a) = amplitude_spectrum(&mut planner, &r.rim, r.dt, 2.0 * f_mesh);
    let order = |k: usize| f[k] / f_carrier;
    let mut near: Vec<usize> = (0..f.len())
        .filter(|&k| (order(k) - mesh_order).abs() <= 20.0)
        .collect();
    if near.len() < 2 {
        return None;
    }
    near.sort_by(|&i, &j| a[j].total_cmp(&a[i]));
    let mut top = [order(near[0]), order(near[1])];
    top.sort_by(f64::total_cmp);

    let n = r.rim.len();
    let fft = planner.plan_fft_forward(n);
    let mut x = r.rim.clone();
    let mut spec = fft.make_output_vec();
    fft.process(&mut x, &mut spec).ok()?;
    let band: Vec<usize> = (0..spec.len())
        .filter(|&k| ((k as f64 / revs) - mesh_order).abs() <= 20.0)
        .collect();
    let env: Vec<f64> = (0..n)
        .map(|i| {
            let (mut re, mut im) = (0.0, 0.0);
            for &k in &band {
                let ph = 2.0 * PI * (k * i) as f64 / n as f64;
                let (s, c) = ph.sin_cos();
                re += spec[k].re * c - spec[k].im * s;
                im += spec[k].re * s + spec[k].im * c;
            }
            (re * re + im * im).sqrt()
        })
        .collect();
    let (fe, ae) = amplitude_spectrum(&mut planner, &env, r.dt, f_mesh);
    let k = (1..fe.len()).max_by(|&i, &j| ae[i].total_cmp(&ae[j]))?;
    Some(Beat {
        top_orders: top,
        bin_orders: 1.0 / revs,
        envelope_period_mesh_cycles: f_mesh / fe[k],
    })
}

/// The linear check at one operating point: the amplitude of the first sun–planet mesh force at
/// f_mesh from the time integration and from the frequency-domain solution.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HarmonicCheck {
    /// Mesh frequency (Hz).
    pub f_mesh: f64,
    /// Time-domain amplitude (N): the spectral line at f_mesh of the steady window.
    pub time_domain: f64,
    /// Frequency-domain amplitude (N): (K − ω²M + iωC) X = F.
    pub frequency_domain: f64,
}

/// Linear time-invariant check: `sys` must have constant mesh stiffness (e.g.
/// `mesh.time_varying = "iso"`) and a harmonic transmission error at f_mesh on the sun meshes
/// only (`errors.sun_mesh.amplitude_um = [A]`). The steady response is then the
/// frequency-domain solution (K − ω²M + iωC) X = F at ω = 2π f_mesh of the resonance map's own
/// excitation ([`crate::solve::modal_forces::mesh_response`]: F = −Σ_j (k_j + iω c_j) E_j g_j,
/// E_j = A e^{−i 2π γ_j}), and the first sun mesh's force amplitude is |k + iωc| |δ_0| with δ_0
/// its complex deflection; the time integration must give the same spectral line.
pub fn harmonic_response(sys: &System, caches: &Caches) -> Result<HarmonicCheck, RunError> {
    let Solved {
        response: r,
        dynamics: d,
        ..
    } = solve(sys, caches)?;
    let modes = crate::solve::mean_modes::MeanModes::of(&d).map_err(RunError::from)?;
    let exc = crate::solve::modal_forces::Excitation::new(&d, &modes, 1).map_err(RunError::from)?;
    let lin = crate::solve::modal_forces::mesh_response(&d, &modes, &exc, d.f_mesh())
        .map_err(RunError::from)?;
    let (dr, di) = lin.amplitude_m[0][0];
    let m0 = &d.meshes()[0];
    let km = d.cycles()[m0.cycle].mean();
    let w = 2.0 * PI * d.f_mesh();
    let want = dr.hypot(di) * km.hypot(w * m0.c);
    let f = r.column(&r.force, 0);
    let mut planner = RealFftPlanner::new();
    let (freq, spec) = amplitude_spectrum(&mut planner, &f, r.dt, 1.5 * d.f_mesh());
    let got = freq
        .iter()
        .position(|&v| (v - d.f_mesh()).abs() < 1e-6 * d.f_mesh())
        .map_or(f64::NAN, |k| spec[k]);
    Ok(HarmonicCheck {
        f_mesh: d.f_mesh(),
        time_domain: got,
        frequency_domain: want,
    })
}

/// The harmonic balance against the time integration at one speed: per mesh type the mean
/// RMS relative acceleration (m/s²) and the contact-loss share (1) of each, and the largest
/// relative difference of a single mesh's RMS relative acceleration.
#[derive(Debug, Clone, PartialEq)]
pub struct BalanceCheck {
    /// Sun speed (rpm).
    pub speed_rpm: f64,
    /// Mean RMS relative acceleration of the (sun, ring) meshes: balance.
    pub balance_rms: [f64; 2],
    /// The same from the time integration.
    pub integration_rms: [f64; 2],
    /// Contact-loss share of the (sun, ring) meshes: balance.
    pub balance_loss: [f64; 2],
    /// The same from the time integration.
    pub integration_loss: [f64; 2],
    /// Largest |balance/integration − 1| of a single mesh's RMS relative acceleration.
    pub worst_mesh: f64,
}

/// [`BalanceCheck`] of `sys`: its periodic orbit by [`crate::solve::balance::periodic_orbit`]
/// (default settings, from the static equilibrium) against its time integration
/// ([`solve`]): two solutions of the same equations, the one in the frequency domain with the
/// mesh law evaluated by the alternating frequency–time scheme, the other step by step.
pub fn balance_against_integration(
    sys: &System,
    caches: &Caches,
) -> Result<BalanceCheck, RunError> {
    let Solved {
        response: r,
        dynamics: d,
        ..
    } = solve(sys, caches)?;
    let o = crate::solve::balance::periodic_orbit(&d, &Default::default(), None)?;
    let sim: Vec<f64> = (0..r.meshes)
        .map(|j| metrics::rms_ac(&r.column(&r.rel_acc, j)))
        .collect();
    let kinds = [MeshKind::SunPlanet, MeshKind::RingPlanet];
    let mean = |v: &[f64], k: MeshKind| {
        let x: Vec<f64> = (0..r.meshes)
            .filter(|&j| r.kinds[j] == k)
            .map(|j| v[j])
            .collect();
        metrics::mean(&x)
    };
    let worst = sim
        .iter()
        .zip(&o.rms_rel_acc_m_s2)
        .map(|(s, b)| (b / s - 1.0).abs())
        .fold(0.0, f64::max);
    Ok(BalanceCheck {
        speed_rpm: d.speed_rpm(),
        balance_rms: kinds.map(|k| mean(&o.rms_rel_acc_m_s2, k)),
        integration_rms: kinds.map(|k| mean(&sim, k)),
        balance_loss: [o.contact_loss_sun, o.contact_loss_ring],
        integration_loss: kinds.map(|k| metrics::type_stats(&r, k, 1.0).contact_loss),
        worst_mesh: worst,
    })
}

/// Summary of a selection-rule check: relative modal forces of the combinations the rule forbids
/// (must be round-off) and of those it allows (must not vanish).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Selection {
    /// Combinations examined.
    pub cases: usize,
    /// Largest relative modal force among the forbidden ones.
    pub max_forbidden: f64,
    /// Largest relative modal force among the allowed ones.
    pub max_allowed: f64,
    /// Forbidden combinations examined.
    pub forbidden_cases: usize,
}

impl Selection {
    fn new() -> Self {
        Self {
            cases: 0,
            max_forbidden: 0.0,
            max_allowed: 0.0,
            forbidden_cases: 0,
        }
    }

    fn add(&mut self, allowed: bool, value: f64) {
        self.cases += 1;
        if allowed {
            self.max_allowed = self.max_allowed.max(value);
        } else {
            self.forbidden_cases += 1;
            self.max_forbidden = self.max_forbidden.max(value);
        }
    }
}

/// Rigid-ring selection rule (Parker 2000) on the lumped model of `sys` with
/// N equally spaced planets and tooth-count phases of (z_s, z_r): the l-th mesh harmonic's modal
/// force |φᵀ F_l| / (|F_l| |φ|), F_l = Σ_n e^{i 2π l γ_n} g_n over the sun (or ring) meshes, on
/// every mode, l = 1..=l_max. Allowed class for k = (l z_s) mod N: k = 0 rotational, k = 1 or
/// N − 1 translational, otherwise planet modes.
pub fn rigid_selection(
    sys: &System,
    z_s: u32,
    z_r: u32,
    l_max: u32,
) -> Result<Selection, modal::ModalError> {
    let n = sys.planets().count;
    let model = LumpedModel::new(sys);
    let res = modal::analyse(&model, 0.0)?;
    let angles = geometry::equal_angles(n);
    let (gs, gr) = geometry::tooth_count_phases(&angles, z_s, z_r);
    let mut out = Selection::new();
    for l in 1..=l_max {
        let k = (l * z_s) as usize % n;
        let allowed = if k == 0 {
            ModeClass::Rotational
        } else if k == 1 || k == n - 1 {
            ModeClass::Translational
        } else {
            ModeClass::Planet
        };
        for (kind, phases) in [(MeshKind::SunPlanet, &gs), (MeshKind::RingPlanet, &gr)] {
            let dim = model.len();
            let (mut fr, mut fi) = (vec![0.0; dim], vec![0.0; dim]);
            for m in model.meshes.iter().filter(|m| m.kind == kind) {
                let ph = 2.0 * PI * f64::from(l) * phases[m.planet];
                for &(i, g) in &m.g {
                    fr[i] += g * ph.cos();
                    fi[i] += g * ph.sin();
                }
            }
            let fnorm = fr.iter().chain(&fi).map(|v| v * v).sum::<f64>().sqrt();
            for g in &res.groups {
                for &mi in &g.modes {
                    let phi = &res.modes[mi].shape;
                    let pn = phi.iter().map(|v| v * v).sum::<f64>().sqrt();
                    let re: f64 = phi.iter().zip(&fr).map(|(a, b)| a * b).sum();
                    let im: f64 = phi.iter().zip(&fi).map(|(a, b)| a * b).sum();
                    out.add(
                        g.class == allowed,
                        (re * re + im * im).sqrt() / (fnorm * pn),
                    );
                }
            }
        }
    }
    Ok(out)
}

/// Elastic-ring selection rule (Parker & Lin 2004) for the modal ring of `sys`: the Fourier
/// coefficient, at carrier order l z_r + s m, of the l-th harmonic's load on ring mode k,
/// Q(t) = Σ_n e^{i 2π l τ_n(t)} G_kn(t) over one carrier revolution (4096 samples), relative to
/// N (|R_k| + |T_k|). Allowed: (l z_r + s m) ≡ 0 (mod N) with tooth-count phasing, m ≡ 0 (mod N)
/// in phase. l = 0..=l_max, s = ±1, every mode of the table.
pub fn elastic_selection(
    sys: &System,
    z_r: u32,
    l_max: u32,
    caches: &Caches,
) -> Result<Selection, RunError> {
    let d = equations(sys, caches)?;
    let mut out = Selection::new();
    let Some(ring) = d.ring() else {
        return Ok(out);
    };
    let Some(kin) = sys.kinematics() else {
        return Ok(out);
    };
    let n = sys.planets().count as i64;
    let in_phase = sys.planets().phasing == crate::model::raw::Phasing::InPhase;
    let zr = i64::from(z_r);
    let samples = 4096usize;
    let t_rev = 1.0 / kin.f_carrier;
    let ring_meshes: Vec<&dynamics::mesh::MeshDyn> = d
        .meshes()
        .iter()
        .filter(|m| m.kind == MeshKind::RingPlanet)
        .collect();
    for l in 0..=i64::from(l_max) {
        for (k, md) in ring.modes.iter().enumerate() {
            let m = i64::from(md.order);
            for sign in [1i64, -1] {
                let order = l * zr + sign * m;
                let (mut re, mut im) = (0.0, 0.0);
                for i in 0..samples {
                    let t = i as f64 * t_rev / samples as f64;
                    for mesh in &ring_meshes {
                        let tau = d.f_mesh() * t - mesh.lag;
                        let g = ring.gradient(k, mesh.planet, t).0;
                        let ph = 2.0 * PI * (l as f64) * tau - 2.0 * PI * order as f64 * t / t_rev;
                        re += g * ph.cos();
                        im += g * ph.sin();
                    }
                }
                let scale = n as f64 * (md.radial.abs() + md.tangential.abs()) * samples as f64;
                let allowed = if in_phase {
                    m % n == 0
                } else {
                    order.rem_euclid(n) == 0
                };
                out.add(allowed, (re * re + im * im).sqrt() / scale);
            }
        }
    }
    Ok(out)
}

/// RMS of the modal coordinates of the nodal-diameter pair of order m (root of the sum of the
/// twins' squared modal RMS) of a flexible-ring run: the Table 5 pattern check
/// (the paper's Table 5). NaN for a rigid-ring run.
pub fn nd_pair_rms(sys: &System, out: &RunOutput, m: u32) -> f64 {
    let Some(Value::ListF64(modal)) = out.metric("modal_rms_m") else {
        return f64::NAN;
    };
    let Some(model) = sys.ring_model().as_ref() else {
        return f64::NAN;
    };
    model
        .modes
        .iter()
        .zip(modal)
        .filter(|(md, _)| md.order == m && md.kind == RingModeType::NodalDiameter)
        .map(|(_, v)| v * v)
        .sum::<f64>()
        .sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::samples;

    /// The balance of `sys` at `rpm` against its integration, within `rel` on every mesh's RMS
    /// relative acceleration and 0.03 on the contact-loss shares; returns the check.
    fn agree(sys: &System, rel: f64) -> BalanceCheck {
        let c = balance_against_integration(sys, &Caches::new()).unwrap();
        assert!(c.worst_mesh < rel, "{c:?}");
        for k in 0..2 {
            assert!(
                (c.balance_loss[k] - c.integration_loss[k]).abs() < 0.03,
                "{c:?}"
            );
        }
        c
    }

    /// Paper set, N = 3, rigid ring, fixed torque: at 1128 rpm every mesh keeps contact (the
    /// linear time-periodic case), at 2780 and 5612 rpm the ring meshes lose contact for 12 %
    /// and 34 % of the cycle. Measured: every mesh's RMS relative acceleration within 0.06 %,
    /// 0.15 % and 0.18 %; ring contact-loss shares 0.1230 / 0.1250 and 0.3438 / 0.3438
    /// (balance / integration). Bounds: 0.6 % (the integration's own step error at the default
    /// step, docs/VALIDATION.md §9) and 0.03 of the cycle (the balance samples 512 instants,
    /// the integration its steady window).
    #[test]
    fn rigid_balance_is_the_integration_with_and_without_contact_loss() {
        for (rpm, loss) in [(1128.0, 0.0), (2780.0, 0.12), (5612.0, 0.34)] {
            let speed = format!("{rpm}");
            let sys = samples::paper_l_ring_with(&[
                ("ring.model", "\"rigid\""),
                ("operating.sun_speed_rpm", &speed),
            ]);
            let c = agree(&sys, 0.006);
            assert!(
                (c.integration_loss[1] - loss).abs() < 0.03,
                "{rpm} rpm: {c:?}"
            );
        }
    }

    /// Paper set, N = 3, rigid ring, fixed torque: the l = 1 resonance of the rotational mode
    /// at 3463.5 Hz (5612 rpm) softens as the ring meshes open, and its periodic orbit, the
    /// balance continued downward from 6500 rpm in 1 % steps, rises monotonically with the
    /// contact loss (measured 1.70e4 m/s² at 6500 rpm, 3.12e4 at 4712 rpm, 3.19e4 at 4619 rpm,
    /// ring meshes open 51–52 % of the cycle). The integration from its own start follows that
    /// branch down to 4683 rpm (mean ring-mesh RMS 3.14e4 m/s²) and below it settles on the
    /// other orbit of the coexistence band (docs/SOLVER.md; 1.43e4 m/s² at 4637 rpm), so its
    /// peak (4705.6 rpm, −16 % from the linear speed) is where the run's start leaves the
    /// resonant branch, not a maximum of the periodic orbit. Bounds: on the branch the two
    /// within 2 % (8 harmonics, the integration's step error), below it the integration under
    /// 60 % of the balance (the two orbits differ by a factor of 2.2).
    #[test]
    fn the_softened_branch_continues_below_the_simulated_jump() {
        let settings = crate::solve::balance::BalanceSettings {
            harmonics: 8,
            samples: 256,
            tolerance: 1e-7,
            max_iterations: 30,
        };
        let caches = Caches::new();
        let ring_mean = |v: &[f64], d: &crate::solve::dynamics::Dynamics| {
            let x: Vec<f64> = (0..v.len())
                .filter(|&j| d.meshes()[j].kind == MeshKind::RingPlanet)
                .map(|j| v[j])
                .collect();
            metrics::mean(&x)
        };
        let mut guess: Option<Vec<f64>> = None;
        let mut rpm = 6500.0f64;
        let mut at = Vec::new();
        while rpm > 4600.0 {
            let speed = format!("{rpm}");
            let sys = samples::paper_l_ring_with(&[
                ("ring.model", "\"rigid\""),
                ("operating.sun_speed_rpm", &speed),
            ]);
            let d = crate::solve::run::equations(&sys, &caches).unwrap();
            let o = crate::solve::balance::periodic_orbit(&d, &settings, guess.as_deref())
                .unwrap_or_else(|e| panic!("{rpm} rpm: {e}"));
            at.push((
                rpm,
                ring_mean(&o.rms_rel_acc_m_s2, &d),
                o.contact_loss_ring,
                sys,
            ));
            guess = Some(o.coefficients);
            rpm *= 0.99;
        }
        assert!(at.windows(2).all(|w| w[1].1 > w[0].1), "monotonic branch");
        let integrate = |sys: &System| {
            let Solved {
                response: r,
                dynamics: d,
                ..
            } = solve(sys, &caches).unwrap();
            let sim: Vec<f64> = (0..r.meshes)
                .map(|j| metrics::rms_ac(&r.column(&r.rel_acc, j)))
                .collect();
            ring_mean(&sim, &d)
        };
        let on = at.iter().find(|a| a.0 < 4750.0).unwrap();
        let below = at.last().unwrap();
        assert!(on.2 > 0.45 && below.2 > 0.45, "{} {}", on.2, below.2);
        let (sim_on, sim_below) = (integrate(&on.3), integrate(&below.3));
        assert!(
            (sim_on / on.1 - 1.0).abs() < 0.02,
            "{} rpm: {sim_on} against {}",
            on.0,
            on.1
        );
        assert!(
            sim_below < 0.6 * below.1,
            "{} rpm: {sim_below} against {}",
            below.0,
            below.1
        );
    }

    /// The fitted paper ring (built-in FE modes in exact twins) with its modal ring, N = 3: the
    /// carrier-frame balance against the integration of the fixed-frame equations with moving
    /// contact points, two formulations of one model. At 1128 rpm every mesh keeps contact,
    /// at 6000 rpm the sun and ring meshes open for about 10 % and 13 % of the cycle.
    /// Measured: within 0.24 % and 0.22 %; contact-loss shares 0.092 / 0.099 (sun) and
    /// 0.125 / 0.129 (ring), balance / integration. Bounds as for the rigid ring.
    #[test]
    fn carrier_frame_balance_is_the_flexible_ring_integration() {
        for rpm in [1128.0, 6000.0] {
            let sets = vec![
                ("operating.sun_speed_rpm".to_string(), format!("{rpm}")),
                ("ring.model".to_string(), "\"modal\"".to_string()),
            ];
            let sys = System::from_toml_str_with_sets(
                "paper-l-ring-fitted.toml",
                samples::PAPER_L_RING_FITTED_TOML,
                &sets,
                &samples::embedded,
            )
            .unwrap();
            let c = agree(&sys, 0.006);
            if rpm > 5000.0 {
                assert!(c.integration_loss.iter().all(|&l| l > 0.05), "{c:?}");
            }
        }
    }
}
