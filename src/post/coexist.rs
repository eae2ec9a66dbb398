//! Coexisting steady states at one operating point: the same system run from several starts,
//! the orbits they reach, grouped into distinct orbits with their metrics.
//!
//! Owns: the starts of a probe, [`probe`] and its report ([`CoexistReport`]).
//!
//! # Method
//!
//! **Starts**, each a state at mesh phase 0 handed to the solver as a continuation chain hands
//! a predecessor's end state (`solve::handover`; the time grid and transient are the run's own):
//! * `rest`: the static equilibrium at rest, s_0 = (q_0, 0);
//! * `linear`: the linear periodic steady state at t = 0, s_1 = (q_1, v_1) (the LTI response
//!   with its Picard corrections, `solve::start::linear_start`, also where it loses contact);
//! * `perturbed-k`, k = 1..N: the linear state's dynamic part scaled up and jittered,
//!   s = s_0 + f_k (1 + J u_i)(s_1 − s_0) per coordinate i, f_k = 1 + (F − 1) k / N
//!   ([`PERTURBATION_MAX_FACTOR`] F = 4, [`PERTURBATION_JITTER`] J = 0.25), u_i uniform in
//!   [−1, 1] from a SplitMix64 stream of the seed. Scaling the dynamic part up is how a start
//!   reaches the basin of a large-amplitude (contact-loss) branch of a softening resonance; the
//!   jitter makes the starts differ in shape as well as in size.
//!
//! **Same orbit.** Each run's Poincaré samples are its mesh deflections once per mesh cycle
//! (as `post::orbit::of_response`, which also classifies it), scaled by the larger of the two
//! runs' largest peak-to-peak mesh deflection. Two periodic runs of the same period k reach
//! the same orbit when their last k samples agree within [`SAME_ORBIT_REL_TOL`] of that scale
//! for some cyclic shift (a period-k orbit may be entered at any of its k phases). Two
//! aperiodic runs (quasi-periodic, chaotic or unresolved: the 0–1 test's K of one attractor
//! over a steady window of a few hundred mesh cycles scatters across the threshold, measured
//! 0.36 and 0.73 for two starts of the N = 3 rigid paper system at 4 200 rpm with the same
//! RMS to 0.02 %) reach the same attractor when each channel's mean and standard deviation
//! over the samples agree within [`SAME_ATTRACTOR_REL_TOL`] of the scale (single points of an
//! aperiodic orbit never repeat); the group lists the kinds its runs were classified as. Runs are grouped in start order, each
//! joining the first group whose first run it matches.

use std::fmt;
use std::time::Instant;

use serde::Serialize;

use crate::model::system::System;
use crate::post::orbit::{self, Orbit, OrbitKind, OrbitOptions};
use crate::post::record::{OutputOptions, RunOutput};
use crate::post::run::{RunError, reduce};
use crate::rng::SplitMix64;
use crate::solve::dynamics::Dynamics;
use crate::solve::integrate;
use crate::solve::mean_modes::MeanModes;
use crate::solve::run::{Caches, Handover, Prepared, Solved, chain_start, prepare};
use crate::solve::start::{StartPlan, linear_start};

/// Largest factor on the linear state's dynamic part (the last perturbed start).
pub const PERTURBATION_MAX_FACTOR: f64 = 4.0;

/// Relative jitter of each coordinate's dynamic part in a perturbed start.
pub const PERTURBATION_JITTER: f64 = 0.25;

/// Poincaré samples of one periodic orbit agree within this share of the deflection scale
/// (the orbit classifier's default repetition tolerance, for the same reason: an unfinished
/// transient at the solver's default decay of 1e-3 still reads as the same orbit).
pub const SAME_ORBIT_REL_TOL: f64 = crate::post::orbit::DEFAULT_REL_TOL;

/// Means and standard deviations of one aperiodic attractor's Poincaré samples agree within
/// this share of the deflection scale (statistics over a finite window scatter more than the
/// points of a periodic orbit).
pub const SAME_ATTRACTOR_REL_TOL: f64 = 5e-2;

/// Options of a probe.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CoexistOptions {
    /// Number of perturbed starts (besides rest and linear).
    pub perturbed: usize,
    /// Seed of the perturbations' jitter.
    pub seed: u64,
}

/// One distinct orbit and the starts that reached it.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct OrbitGroup {
    /// Starts that reached it, in start order.
    pub starts: Vec<String>,
    /// Orbit kind (`periodic`, `quasi-periodic`, `chaotic`, `unresolved`) of the first run.
    pub orbit: String,
    /// The distinct kinds the group's runs were classified as, in start order.
    pub orbit_kinds: Vec<String>,
    /// Period in mesh cycles (0 when not periodic).
    pub orbit_period_cycles: u32,
    /// The 0–1 test's K (None when not computed).
    pub chaos_k: Option<f64>,
    /// Largest RMS relative acceleration of the sun meshes (m/s²), first start's run.
    pub rms_rel_acc_sun_max_m_s2: Option<f64>,
    /// Largest RMS relative acceleration of the ring meshes (m/s²), first start's run.
    pub rms_rel_acc_ring_max_m_s2: Option<f64>,
    /// Share of time out of contact, sun meshes (1), first start's run.
    pub contact_loss_sun: Option<f64>,
    /// Share of time out of contact, ring meshes (1), first start's run.
    pub contact_loss_ring: Option<f64>,
    /// Largest relative difference of the ring RMS between the runs of the group (1).
    pub rms_ring_spread: f64,
}

/// What a probe found.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CoexistReport {
    /// System name.
    pub system: String,
    /// Planet count N.
    pub planets: usize,
    /// Sun speed (rpm).
    pub sun_speed_rpm: f64,
    /// Seed of the perturbations.
    pub seed: u64,
    /// Start names, in order.
    pub starts: Vec<String>,
    /// Transient discarded before each run's steady window (carrier revolutions).
    pub transient_revolutions: f64,
    /// The distinct orbits, in the order of the first start that reached each.
    pub orbits: Vec<OrbitGroup>,
}

/// One start's run, reduced to what grouping and the report need.
struct Reached {
    name: String,
    orbit: Orbit,
    samples: Vec<f64>,
    channels: usize,
    scale: f64,
    output: RunOutput,
}

/// The starts of a probe of `system`: (name, state at mesh phase 0).
pub fn starts(
    system: &System,
    caches: &Caches,
    opts: &CoexistOptions,
) -> Result<Vec<(String, Handover)>, RunError> {
    starts_of(&prepare(system, caches)?, opts)
}

/// [`starts`] from the prepared run `p` of the system.
fn starts_of(p: &Prepared, opts: &CoexistOptions) -> Result<Vec<(String, Handover)>, RunError> {
    let d = &p.dynamics;
    let wm = 2.0 * std::f64::consts::PI * d.f_mesh();
    let q0 = d.static_equilibrium()?;
    let lin = linear_start(d, &p.modes)?;
    let rest = Handover {
        q: q0.clone(),
        dq_dtheta: vec![0.0; q0.len()],
    };
    let linear = Handover {
        q: lin.q.clone(),
        dq_dtheta: lin.v.iter().map(|v| v / wm).collect(),
    };
    let mut out = vec![
        ("rest".to_string(), rest),
        ("linear".to_string(), linear.clone()),
    ];
    let mut jitter = SplitMix64::new(opts.seed);
    let n = opts.perturbed;
    for k in 1..=n {
        let f = 1.0 + (PERTURBATION_MAX_FACTOR - 1.0) * k as f64 / n as f64;
        let mut h = linear.clone();
        for (x, x0) in h.q.iter_mut().zip(&q0) {
            *x = x0 + f * (1.0 + PERTURBATION_JITTER * jitter.next_signed()) * (*x - x0);
        }
        for x in h.dq_dtheta.iter_mut() {
            *x *= f * (1.0 + PERTURBATION_JITTER * jitter.next_signed());
        }
        out.push((format!("perturbed-{k}"), h));
    }
    Ok(out)
}

/// Run `system` from every start of [`starts`] and group the orbits reached.
pub fn probe(
    system: &System,
    caches: &Caches,
    opts: &CoexistOptions,
) -> Result<CoexistReport, RunError> {
    let mut reached = Vec::new();
    let mut transient_revolutions = 0.0;
    let z_r = system.gears().as_ref().map_or(1, |g| g.ring.teeth);
    // The equations, their modes and the run's own start are the same for every start: built
    // once, the equations handed from run to run.
    let p = prepare(system, caches)?;
    let starts = starts_of(&p, opts)?;
    let Prepared {
        mut dynamics,
        modes,
        start,
        ..
    } = p;
    for (name, h) in starts {
        let t0 = Instant::now();
        let solved = solve_settled(system, dynamics, &modes, &start, &h)?;
        let output = reduce(system, &OutputOptions::default(), &solved, t0)?;
        let per_rev = (solved.plan.steps_per_mesh * z_r as usize).max(1);
        transient_revolutions = solved.plan.transient_steps as f64 / per_rev as f64;
        reached.push(reach(name, &solved, output));
        dynamics = solved.dynamics;
    }
    let mut groups: Vec<Vec<usize>> = Vec::new();
    for i in 0..reached.len() {
        match groups
            .iter_mut()
            .find(|g| same_orbit(&reached[g[0]], &reached[i]))
        {
            Some(g) => g.push(i),
            None => groups.push(vec![i]),
        }
    }
    Ok(CoexistReport {
        system: system.name().to_string(),
        planets: system.planets().count,
        sun_speed_rpm: system.operating().sun_speed_rpm,
        seed: opts.seed,
        starts: reached.iter().map(|r| r.name.clone()).collect(),
        transient_revolutions,
        orbits: groups.iter().map(|g| group(&reached, g)).collect(),
    })
}

/// Solve `system` from `h` with the transient of a start of unknown offset: the slowest
/// damped mode decays by the solver's `transient_decay` (the step plan's rule for a start
/// without a per-mode estimate, capped at `solve::integrate::MAX_TRANSIENT_REVOLUTIONS`). A
/// chained start keeps the short transient of the run's own periodic start, which is right
/// for a neighbour's end state but not for a start that is far from every orbit.
///
/// `dynamics`, `modes` and `start` are the system's prepared run (`solve::run::prepare`); the
/// start's state is taken from `h` as a chain takes a predecessor's (`solve::run::chain_start`).
fn solve_settled(
    system: &System,
    dynamics: Dynamics,
    modes: &MeanModes,
    start: &StartPlan,
    h: &Handover,
) -> Result<Solved, RunError> {
    let mut start = start.clone();
    chain_start(&dynamics, &mut start, h);
    start.modes.clear();
    let z_r = system.gears().as_ref().map_or(1, |g| g.ring.teeth);
    let plan = integrate::plan(&dynamics, modes, &start, system.solver(), z_r)?;
    let response = integrate::integrate(&dynamics, &start, &plan, system.solver().scheme)?;
    Ok(Solved {
        response,
        plan,
        dynamics,
        start,
    })
}

/// The run `s` of start `name` reduced to its orbit and the Poincaré samples it was
/// classified on (sampled once, for the classification and the grouping).
fn reach(name: String, s: &Solved, output: RunOutput) -> Reached {
    let ms = orbit::mesh_samples(&s.response, s.plan.steps_per_mesh);
    let orbit = orbit::of_samples(&ms, &OrbitOptions::default());
    Reached {
        name,
        orbit,
        samples: ms.samples,
        channels: ms.channels,
        scale: ms.p2p_m,
        output,
    }
}

/// Whether runs `a` and `b` reached the same orbit (the rule is in the module documentation).
fn same_orbit(a: &Reached, b: &Reached) -> bool {
    let periodic = |r: &Reached| r.orbit.kind == OrbitKind::Periodic;
    if periodic(a) != periodic(b) || a.orbit.period != b.orbit.period || a.channels != b.channels {
        return false;
    }
    let m = a.channels;
    let scale = a.scale.max(b.scale);
    if scale == 0.0 {
        return true;
    }
    let (na, nb) = (a.samples.len() / m, b.samples.len() / m);
    if a.orbit.kind == OrbitKind::Periodic {
        let k = a.orbit.period.max(1) as usize;
        if na < k || nb < k {
            return false;
        }
        let row = |s: &[f64], n: usize, r: usize| s[(n - k + r) * m..(n - k + r + 1) * m].to_vec();
        return (0..k).any(|shift| {
            (0..k).all(|r| {
                let (x, y) = (row(&a.samples, na, r), row(&b.samples, nb, (r + shift) % k));
                x.iter()
                    .zip(&y)
                    .all(|(p, q)| (p - q).abs() <= SAME_ORBIT_REL_TOL * scale)
            })
        });
    }
    let stats = |s: &[f64], n: usize, j: usize| {
        let col: Vec<f64> = (0..n).map(|i| s[i * m + j]).collect();
        let mean = col.iter().sum::<f64>() / n.max(1) as f64;
        let var = col.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / n.max(1) as f64;
        (mean, var.sqrt())
    };
    (0..m).all(|j| {
        let ((ma, sa), (mb, sb)) = (stats(&a.samples, na, j), stats(&b.samples, nb, j));
        (ma - mb).abs() <= SAME_ATTRACTOR_REL_TOL * scale
            && (sa - sb).abs() <= SAME_ATTRACTOR_REL_TOL * scale
    })
}

/// A metric of a run's output by its runs-table column name, as a float.
fn metric(out: &RunOutput, name: &str) -> Option<f64> {
    Some(out.f64(name)).filter(|x| x.is_finite())
}

fn group(reached: &[Reached], members: &[usize]) -> OrbitGroup {
    let first = &reached[members[0]];
    let ring = |r: &Reached| metric(&r.output, "rms_rel_acc_ring_max_m_s2").unwrap_or(f64::NAN);
    let r0 = ring(first);
    let spread = members
        .iter()
        .map(|&i| ((ring(&reached[i]) - r0) / r0).abs())
        .fold(0.0, f64::max);
    let mut kinds: Vec<String> = Vec::new();
    for &i in members {
        let k = reached[i].orbit.kind.as_str().to_string();
        if !kinds.contains(&k) {
            kinds.push(k);
        }
    }
    OrbitGroup {
        starts: members.iter().map(|&i| reached[i].name.clone()).collect(),
        orbit_kinds: kinds,
        orbit: first.orbit.kind.as_str().to_string(),
        orbit_period_cycles: first.orbit.period,
        chaos_k: Some(first.orbit.chaos_k).filter(|k| k.is_finite()),
        rms_rel_acc_sun_max_m_s2: metric(&first.output, "rms_rel_acc_sun_max_m_s2"),
        rms_rel_acc_ring_max_m_s2: metric(&first.output, "rms_rel_acc_ring_max_m_s2"),
        contact_loss_sun: metric(&first.output, "contact_loss_sun"),
        contact_loss_ring: metric(&first.output, "contact_loss_ring"),
        rms_ring_spread: if spread.is_finite() { spread } else { 0.0 },
    }
}

impl fmt::Display for CoexistReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let opt = |x: Option<f64>| x.map_or("-".to_string(), |v| format!("{v:.6e}"));
        writeln!(
            f,
            "{}: N = {}, {} rpm, {} starts (seed {}, transient {:.2} carrier revolutions): \
             {} distinct orbit(s)",
            self.system,
            self.planets,
            self.sun_speed_rpm,
            self.starts.len(),
            self.seed,
            self.transient_revolutions,
            self.orbits.len()
        )?;
        for (i, o) in self.orbits.iter().enumerate() {
            writeln!(
                f,
                "orbit {}: {} ({}) period {} chaos_k {}; rms rel acc sun {} m/s^2, ring {} m/s^2; \
                 contact loss sun {}, ring {}; starts: {}",
                i + 1,
                o.orbit,
                o.orbit_kinds.join("/"),
                o.orbit_period_cycles,
                opt(o.chaos_k),
                opt(o.rms_rel_acc_sun_max_m_s2),
                opt(o.rms_rel_acc_ring_max_m_s2),
                opt(o.contact_loss_sun),
                opt(o.contact_loss_ring),
                o.starts.join(", ")
            )?;
        }
        Ok(())
    }
}
