//! One run: solve it ([`crate::solve::run::solve`], the solver's front door) and reduce the
//! steady window to metrics, spectra and (optionally) time series.
//!
//! Owns: [`simulate`], the run function the sweep engine calls, and [`simulate_from`], the
//! same from a continuation chain predecessor's end state; [`RunError`]; the rim statistics
//! of a flexible-ring run.

use std::time::Instant;

use realfft::RealFftPlanner;

use crate::model::lumped::MeshKind;
use crate::model::system::{Kinematics, System};
use crate::post::metrics::{self, TypeStats};
use crate::post::orbit::{self, OrbitOptions};
use crate::post::record::{Channel, METRIC_COLUMNS, OutputOptions, RunOutput, Value};
use crate::post::spectrum::amplitude_spectrum;
use crate::solve::dynamics::SolveError;
use crate::solve::dynamics::ring_coupling::RingCoupling;
use crate::solve::inputs::InputError;
use crate::solve::integrate::{self, Response};
use crate::solve::run::{Caches, Handover, Solved, solve_from};

/// Spectra keep bins up to this multiple of the mesh frequency (and below Nyquist).
pub const SPECTRUM_MAX_MESH_HARMONIC: f64 = 3.2;

/// Errors of one run.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum RunError {
    /// The solver failed.
    #[error(transparent)]
    Solve(#[from] SolveError),
    /// The harmonic balance failed.
    #[error(transparent)]
    Balance(#[from] crate::solve::balance::BalanceError),
}

/// Rim metrics of a flexible-ring run (the paper's Table 5 and Figs. 8–10).
#[derive(Debug, Clone, PartialEq)]
pub struct RimStats {
    /// RMS of the radial rim displacement at the probe (m).
    pub rms: f64,
    /// Its peak-to-peak (m).
    pub p2p: f64,
    /// Peak-to-peak after removing the quasi-static planet-pass part (m).
    pub fluct_p2p: f64,
    /// RMS of each modal coordinate times its radial amplitude (m).
    pub modal_rms: Vec<f64>,
    /// The quasi-static planet-pass part at the probe (m), one per sample.
    pub quasi_static: Vec<f64>,
}

/// Rim statistics. The quasi-static part is the ring's static response to the mean ring–planet
/// forces carried round by the planets: q_k^qs(t) = −Σ_n F̄_rn G_kn(t) / K_k.
pub fn rim_stats(s: &Solved) -> Option<RimStats> {
    let d = &s.dynamics;
    let r = &s.response;
    let ring = d.ring()?;
    let nm = r.modes;
    let f_mean: Vec<(usize, f64)> = (0..r.meshes)
        .filter(|&j| r.kinds[j] == MeshKind::RingPlanet)
        .map(|j| (r.planets[j], metrics::mean(&r.column(&r.force, j))))
        .collect();
    // Quasi-static rim under the mean loads: Σ_k probe_k Σ_p −F̄_p G_kp(t) / K_kk. With
    // G_kp = Re((a_k − i b_k) e^{i m_k(θ_p − θ_o,k)}) and θ_p = ψ_p + Ω_c t (the gradients of
    // RingCoupling::gradients_from) it is a sum over the orders m of Re(Z_m e^{imΩ_c t}),
    // Z_m = −(Σ_{k of order m} w_k (a_k − i b_k) e^{−imθ_o,k}) (Σ_p F̄_p e^{imψ_p}), evaluated
    // per sample from the powers of the phasor e^{iΩ_c t} (advanced by e^{iΩ_c dt}, re-set
    // with sin_cos every 1024 samples).
    let weight: Vec<f64> = (0..nm)
        .map(|k| ring.probe(k) / d.k_lin()[(ring.first + k) * d.n() + ring.first + k])
        .collect();
    let z_m = quasi_static_phasors(ring, &weight, &f_mean);
    let qs = quasi_static_rim(ring, r, &z_m);
    let fl: Vec<f64> = r.rim.iter().zip(&qs).map(|(a, b)| a - b).collect();
    let p2p = |x: &[f64]| {
        x.iter().copied().fold(f64::NEG_INFINITY, f64::max)
            - x.iter().copied().fold(f64::INFINITY, f64::min)
    };
    let rms = (r.rim.iter().map(|v| v * v).sum::<f64>() / r.samples as f64).sqrt();
    let modal_rms = (0..nm)
        .map(|k| {
            let a = ring.modes[k].radial;
            ((0..r.samples)
                .map(|i| (a * r.modal[i * nm + k]).powi(2))
                .sum::<f64>()
                / r.samples as f64)
                .sqrt()
        })
        .collect();
    Some(RimStats {
        rms,
        p2p: p2p(&r.rim),
        fluct_p2p: p2p(&fl),
        modal_rms,
        quasi_static: qs,
    })
}

/// The complex product of two (re, im) pairs.
fn cmul(x: (f64, f64), y: (f64, f64)) -> (f64, f64) {
    (x.0 * y.0 - x.1 * y.1, x.0 * y.1 + x.1 * y.0)
}

/// The quasi-static phasors Z_m (m) of orders m = 0..=max_order from the modal weights
/// probe_k / K_kk (m/N) and the mean ring–planet forces (planet, F̄_p in N).
fn quasi_static_phasors(
    ring: &RingCoupling,
    weight: &[f64],
    f_mean: &[(usize, f64)],
) -> Vec<(f64, f64)> {
    (0..=ring.max_order)
        .map(|m| {
            let mut a = (0.0, 0.0);
            for (cf, &w) in ring.coef.iter().zip(weight).filter(|(cf, _)| cf.order == m) {
                let z = cmul((cf.a, -cf.b), (cf.cos_o, -cf.sin_o));
                a = (a.0 + w * z.0, a.1 + w * z.1);
            }
            let mut b = (0.0, 0.0);
            for &(p, f) in f_mean {
                let (sn, cs) = (m as f64 * ring.angles[p]).sin_cos();
                b = (b.0 + f * cs, b.1 + f * sn);
            }
            let z = cmul(a, b);
            (-z.0, -z.1)
        })
        .collect()
}

/// The quasi-static rim displacement (m) at each sample: Σ_m Re(Z_m e^{imΩ_c t}).
fn quasi_static_rim(ring: &RingCoupling, r: &Response, z_m: &[(f64, f64)]) -> Vec<f64> {
    let (sd, cd) = (ring.omega_c * r.dt).sin_cos();
    let mut z = (1.0, 0.0);
    let mut qs = vec![0.0; r.samples];
    for (i, w) in qs.iter_mut().enumerate() {
        if i % 1024 == 0 {
            let (sn, cs) = (ring.omega_c * (r.t0 + i as f64 * r.dt)).sin_cos();
            z = (cs, sn);
        }
        let mut p = (1.0, 0.0);
        let mut acc = z_m[0].0;
        for zm in &z_m[1..] {
            p = cmul(p, z);
            acc += zm.0 * p.0 - zm.1 * p.1;
        }
        *w = acc;
        z = cmul(z, (cd, sd));
    }
    qs
}

/// Simulate one run of `system` with the caches `caches` (a fresh [`Caches`] for a lone run):
/// solve it, then reduce the steady window to metrics, spectra and (if asked) time series.
pub fn simulate(
    system: &System,
    opts: &OutputOptions,
    caches: &Caches,
) -> Result<RunOutput, RunError> {
    simulate_from(system, opts, caches, None).map(|(o, _)| o)
}

/// What a run of a continuation chain hands on besides its output.
#[derive(Debug, Clone, PartialEq)]
pub struct Continued {
    /// Its end state ([`Handover`]), for its successor.
    pub end: Handover,
    /// Whether it started from the handover it was given (`false`: none was given, or it
    /// did not fit the system and the run started on its own).
    pub chained: bool,
    /// Relative state change from its start to its end ([`Handover::change`]), for a chained
    /// start.
    pub state_change: Option<f64>,
}

/// [`simulate`] from a continuation chain predecessor's end state `from`
/// ([`crate::solve::run::solve_from`]), returning the run's own end state with the output.
pub fn simulate_from(
    system: &System,
    opts: &OutputOptions,
    caches: &Caches,
    from: Option<&Handover>,
) -> Result<(RunOutput, Continued), RunError> {
    let start = Instant::now();
    let solved = solve_from(system, caches, from)?;
    let end = Handover::of_end(&solved.dynamics, &solved.response);
    let chained = solved.start.chained;
    let state_change = match from {
        Some(f) if chained => Some(end.change(f, &solved.dynamics)?),
        _ => None,
    };
    let continued = Continued {
        end,
        chained,
        state_change,
    };
    Ok((reduce(system, opts, &solved, start)?, continued))
}

/// The output of a solved run of `system`: metrics, spectra and (if asked) time series;
/// `started` is when the run began (for the wall-time metric).
pub fn reduce(
    system: &System,
    opts: &OutputOptions,
    solved: &Solved,
    started: Instant,
) -> Result<RunOutput, RunError> {
    let rim = rim_stats(solved);
    let (resp, plan) = (&solved.response, &solved.plan);
    let kin = system
        .kinematics()
        .ok_or(SolveError::from(InputError::NeedsGears("time integration")))?;
    let f_static = kin.static_mesh_force;
    let sun = metrics::type_stats(resp, MeshKind::SunPlanet, f_static);
    let ring = metrics::type_stats(resp, MeshKind::RingPlanet, f_static);
    let (spectra, dominant) = spectra(resp, &kin, rim.is_some());
    let timeseries = if opts.timeseries {
        timeseries(resp, &kin, rim.as_ref(), opts.timeseries_decimation.max(1))
    } else {
        Vec::new()
    };
    let wall = started.elapsed().as_secs_f64();
    let metrics = metric_values(
        system,
        &kin,
        &sun,
        &ring,
        rim.as_ref(),
        dominant,
        resp,
        plan,
        wall,
    );
    debug_assert_eq!(metrics.len(), METRIC_COLUMNS.len());
    Ok(RunOutput {
        metrics,
        spectra,
        timeseries,
    })
}

/// Amplitude spectra of planet 1's meshes (relative acceleration and force, sun and ring side)
/// and, for a flexible ring, of the rim displacement, up to [`SPECTRUM_MAX_MESH_HARMONIC`]
/// f_mesh; with the dominant frequency of the ring mesh's relative acceleration (Hz).
fn spectra(resp: &Response, kin: &Kinematics, rim: bool) -> (Vec<Channel>, f64) {
    let mut planner = RealFftPlanner::<f64>::new();
    let f_max = SPECTRUM_MAX_MESH_HARMONIC * kin.f_mesh;
    let mut spectra = Vec::new();
    let mut dominant = f64::NAN;
    for (name, kind, data, unit) in [
        ("rel_acc_sun", MeshKind::SunPlanet, &resp.rel_acc, "m/s^2"),
        ("rel_acc_ring", MeshKind::RingPlanet, &resp.rel_acc, "m/s^2"),
        ("force_sun", MeshKind::SunPlanet, &resp.force, "N"),
        ("force_ring", MeshKind::RingPlanet, &resp.force, "N"),
    ] {
        // Planet 1's meshes (spectra of the other planets differ by their phases only for
        // equally spaced planets; time series carry every mesh).
        let Some(j) = (0..resp.meshes).find(|&j| resp.kinds[j] == kind && resp.planets[j] == 0)
        else {
            continue;
        };
        let x = resp.column(data, j);
        let (f, a) = amplitude_spectrum(&mut planner, &x, resp.dt, f_max);
        if name == "rel_acc_ring" {
            dominant = f
                .iter()
                .zip(&a)
                .skip(1)
                .fold(
                    (f64::NAN, -1.0),
                    |best, (&fr, &am)| if am > best.1 { (fr, am) } else { best },
                )
                .0;
        }
        spectra.push(Channel {
            name: name.into(),
            planet: 0,
            unit,
            x_orders: f.iter().map(|v| v / kin.f_carrier).collect(),
            x: f,
            values: a,
        });
    }
    if rim {
        let (f, a) = amplitude_spectrum(&mut planner, &resp.rim, resp.dt, f_max);
        spectra.push(Channel {
            name: "rim_disp".into(),
            planet: -1,
            unit: "m",
            x_orders: f.iter().map(|v| v / kin.f_carrier).collect(),
            x: f,
            values: a,
        });
    }
    (spectra, dominant)
}

/// Time series of every mesh (force and deflection) and, for a flexible ring, of the rim
/// displacement and its quasi-static part, every `dec`-th sample.
fn timeseries(
    resp: &Response,
    kin: &Kinematics,
    rim: Option<&RimStats>,
    dec: usize,
) -> Vec<Channel> {
    let mut timeseries = Vec::new();
    let t: Vec<f64> = (0..resp.samples)
        .step_by(dec)
        .map(|i| resp.t0 + i as f64 * resp.dt)
        .collect();
    let revs: Vec<f64> = t.iter().map(|v| v * kin.f_carrier).collect();
    for j in 0..resp.meshes {
        let side = if resp.kinds[j] == MeshKind::SunPlanet {
            "sun"
        } else {
            "ring"
        };
        for (what, data, unit) in [("force", &resp.force, "N"), ("delta", &resp.delta, "m")] {
            let col = resp.column(data, j);
            timeseries.push(Channel {
                name: format!("{what}_{side}"),
                planet: resp.planets[j] as i64,
                unit,
                x: t.clone(),
                x_orders: revs.clone(),
                values: col.iter().step_by(dec).copied().collect(),
            });
        }
    }
    if let Some(rs) = rim {
        for (name, data) in [
            ("rim_disp", &resp.rim),
            ("rim_quasi_static", &rs.quasi_static),
        ] {
            timeseries.push(Channel {
                name: name.into(),
                planet: -1,
                unit: "m",
                x: t.clone(),
                x_orders: revs.clone(),
                values: data.iter().step_by(dec).copied().collect(),
            });
        }
    }
    timeseries
}

fn max(v: &[f64]) -> f64 {
    v.iter().copied().fold(f64::NEG_INFINITY, f64::max)
}

#[allow(clippy::too_many_arguments)]
fn metric_values(
    system: &System,
    kin: &Kinematics,
    sun: &TypeStats,
    ring: &TypeStats,
    rim: Option<&RimStats>,
    dominant: f64,
    resp: &Response,
    plan: &integrate::Plan,
    wall: f64,
) -> Vec<Value> {
    let mut out = Vec::with_capacity(METRIC_COLUMNS.len());
    let orbit = orbit::of_response(resp, plan.steps_per_mesh, &OrbitOptions::default());
    for c in METRIC_COLUMNS {
        let v = match c.name {
            "sun_torque_nm" => Value::F64(system.operating().sun_torque),
            "tooth_load_n_per_mm" => system
                .tooth_load()
                .map_or(Value::Null, |t| Value::F64(t.per_width_n_per_mm)),
            "load_in_stiffness_range" => Value::Bool(system.tooth_load_warning().is_none()),
            "f_carrier_hz" => Value::F64(kin.f_carrier),
            "f_mesh_hz" => Value::F64(kin.f_mesh),
            "rms_rel_acc_sun_m_s2" => Value::ListF64(sun.rms_rel_acc.clone()),
            "rms_rel_acc_sun_mean_m_s2" => Value::F64(metrics::mean(&sun.rms_rel_acc)),
            "rms_rel_acc_sun_max_m_s2" => Value::F64(max(&sun.rms_rel_acc)),
            "rms_rel_acc_ring_m_s2" => Value::ListF64(ring.rms_rel_acc.clone()),
            "rms_rel_acc_ring_mean_m_s2" => Value::F64(metrics::mean(&ring.rms_rel_acc)),
            "rms_rel_acc_ring_max_m_s2" => Value::F64(max(&ring.rms_rel_acc)),
            "dynamic_factor_sun" => Value::F64(sun.dynamic_factor),
            "dynamic_factor_ring" => Value::F64(ring.dynamic_factor),
            "load_sharing_sun" => Value::ListF64(sun.load_sharing.clone()),
            "load_sharing_sun_max" => Value::F64(max(&sun.load_sharing)),
            "load_sharing_ring" => Value::ListF64(ring.load_sharing.clone()),
            "load_sharing_ring_max" => Value::F64(max(&ring.load_sharing)),
            "sun_force_mean_n" => Value::ListF64(sun.force_mean.clone()),
            "sun_force_min_n" => Value::ListF64(sun.force_min.clone()),
            "sun_force_max_n" => Value::ListF64(sun.force_max.clone()),
            "ring_force_mean_n" => Value::ListF64(ring.force_mean.clone()),
            "ring_force_min_n" => Value::ListF64(ring.force_min.clone()),
            "ring_force_max_n" => Value::ListF64(ring.force_max.clone()),
            "contact_loss_sun" => Value::F64(sun.contact_loss),
            "contact_loss_ring" => Value::F64(ring.contact_loss),
            "orbit" => Value::Str(orbit.kind.as_str().to_string()),
            "orbit_period_cycles" => Value::I64(i64::from(orbit.period)),
            "chaos_k" => Some(orbit.chaos_k)
                .filter(|k| k.is_finite())
                .map_or(Value::Null, Value::F64),
            "poincare_force_sun_n" => Value::ListF64(orbit::poincare_force(
                resp,
                plan.steps_per_mesh,
                MeshKind::SunPlanet,
            )),
            "poincare_force_ring_n" => Value::ListF64(orbit::poincare_force(
                resp,
                plan.steps_per_mesh,
                MeshKind::RingPlanet,
            )),
            "rim_disp_rms_m" => rim.map_or(Value::Null, |r| Value::F64(r.rms)),
            "rim_disp_p2p_m" => rim.map_or(Value::Null, |r| Value::F64(r.p2p)),
            "rim_fluct_p2p_m" => rim.map_or(Value::Null, |r| Value::F64(r.fluct_p2p)),
            "modal_rms_m" => rim.map_or(Value::Null, |r| Value::ListF64(r.modal_rms.clone())),
            "dominant_frequency_hz" => Value::F64(dominant),
            "steady_duration_s" => Value::F64(resp.samples as f64 * resp.dt),
            "transient_duration_s" => Value::F64(plan.transient_steps as f64 * plan.dt),
            "steps" => Value::I64(resp.steps as i64),
            "iterations" => Value::I64(resp.iterations as i64),
            "wall_time_s" => Value::F64(wall),
            other => unreachable!("metric column `{other}` has no value"),
        };
        out.push(v);
    }
    out
}
