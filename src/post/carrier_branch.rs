//! Following one branch of the carrier-frame modes (`solve::coupled::carrier_shapes`) from
//! Ω_c = 0 to a sun speed by its shape, not by its rank in ascending frequency: the branch the
//! modal-force map's `carrier_speed_rpm` meets with l·f_mesh.
//!
//! Rule (mode tracking by the modal assurance criterion, Allemang & Brown, "A correlation
//! coefficient for modal vector analysis", Proceedings of the 1st International Modal Analysis
//! Conference, 1982; the way Campbell diagrams of rotors are sorted into branches): the start is
//! the map's mode, its mass-normalised shape φ_k of `MeanModes` as ũ = M^{1/2} φ_k, or the
//! M-orthonormal basis of its degenerate group of r modes. The carrier speed walks from 0 over a
//! grid of [`GRID_RPM`] sun-rpm steps (shared by every row of a map, each grid speed solved once)
//! and then to the target. At each step the r eigenpairs whose unit shapes ũ_j have the largest
//! projection ‖Qᴴ ũ_j‖² on the previous step's orthonormal basis Q are the branch (r = 1: the
//! mass-weighted MAC |ũ_prevᴴ ũ_j|² with the complex eigenvectors of the gyroscopic problem);
//! a step whose weakest chosen projection is below [`STEP_MAC`] is halved, down to
//! [`MAX_HALVINGS`] halvings. So two branches that cross at grid resolution keep their shapes
//! (the rank order would switch there), and a veering resolved by the halved steps is followed
//! through its continuous change of shape.
//!
//! Twins: the carrier frame turns a twin pair into forward and backward waves at about ±m Ω_c,
//! each with half of either start shape, so a degenerate group, together with its neighbours
//! within [`NEAR_REL`] in frequency (near-degenerate twins the loads split), is followed as one
//! subspace (the r best-projected eigenpairs, orthonormalised, at every step). At the target the
//! members are ranked by their modal force |uᴴ F_l|, u = M^{−1/2} ũ (for the undamped gyroscopic
//! system uᴴ is the left eigenvector of an imaginary eigenvalue, so uᴴ F_l is that member's
//! modal force), and the cluster's start modes by |φᵀ F_l|: the row takes the member at its own
//! rank, so the loaded combination of a split pair gets the member the harmonic drives hardest
//! and a degenerate group's row the most driven member.

use std::cell::RefCell;
use std::collections::HashMap;
use std::rc::Rc;

use crate::model::lumped::LumpedModel;
use crate::model::system::System;
use crate::solve::coupled::{CarrierShape, carrier_shapes};
use crate::solve::dynamics::Dynamics;
use crate::solve::mean_modes::MeanModes;
use crate::solve::modal::RIGID_BODY_HZ;
use crate::solve::modal_forces::{ComplexVector, Excitation, excitation_vectors};

/// Sun-speed step of the shared grid of carrier-frame solutions (rpm). At the paper set's
/// highest ring order m = 7 a step moves each member of a twin pair by m Δf_c ≈ 1.3 Hz
/// (f_c = f_sun z_s/(z_s + z_r)), below the spacing of all but the closest modes, which the
/// halved steps resolve.
pub const GRID_RPM: f64 = 50.0;

/// Weakest accepted projection of a chosen eigenpair on the previous step's basis: above 0.5
/// no other eigenpair can hold as much of the previous shape (nearly orthogonal modes), 0.8
/// leaves margin for the gyroscopic non-orthogonality of the displacement parts.
pub const STEP_MAC: f64 = 0.8;

/// Modes of the start closer than this relative frequency gap (chained) are followed as one
/// subspace: near-degenerate twins (the paper set's split pairs lie 0.002–0.3 % apart, distinct
/// neighbours ≥ 1 %), which the carrier frame turns into forward and backward waves at about
/// ±m Ω_c, each with half of either start shape.
pub const NEAR_REL: f64 = 5e-3;

/// Halvings of a step whose projection stays below [`STEP_MAC`] (a step of 50/2⁶ ≈ 0.8 rpm).
pub const MAX_HALVINGS: u32 = 6;

/// Most fixed-point iterations of [`CarrierSpeed::fixed_point`] (the carrier-frame frequencies
/// change by a few m f_c over a resonance's shift, so the iteration contracts by a few per cent
/// a step).
pub const CARRIER_ITERATIONS: usize = 12;

/// The fixed point has converged when a step moves the speed by less than this share (below
/// 0.001 rpm, a tenth of the printed resolution, up to 10 000 rpm).
pub const CARRIER_CONVERGED: f64 = 1e-7;

/// A branch at one sun speed.
#[derive(Debug, Clone, PartialEq)]
pub struct Followed {
    /// Carrier-frame frequency of the branch (Hz).
    pub frequency_hz: f64,
    /// Its index among the carrier-frame modes at that speed, ascending in frequency (0-based).
    pub rank: usize,
    /// Its projection on the start basis (the map's mode or group at Ω_c = 0), 0..=1.
    pub start_mac: f64,
    /// The weakest step projection met on the way (0..=1).
    pub weakest_step_mac: f64,
}

/// What the branch following needs: the equations, the lumped speed terms, the rates, the
/// start shapes and excitation vectors, and the solved grid speeds.
pub struct CarrierSpeed<'a> {
    d: &'a Dynamics,
    modes: &'a MeanModes,
    lumped: LumpedModel,
    gyroscopic: bool,
    omega_built: f64,
    /// Carrier speed per sun rpm (rad/s per rpm).
    omega_per_rpm: f64,
    /// Mesh frequency per sun rpm (Hz per rpm).
    mesh_per_rpm: f64,
    /// Excitation vectors F_l, l = 1, 2, … (`solve::modal_forces::excitation_vectors`).
    forces: Vec<ComplexVector>,
    /// Carrier-frame eigenpairs by sun speed (the bits of the rpm): the grid speeds and the
    /// halved steps, which every fixed-point step of a row walks again.
    solved: RefCell<HashMap<u64, Rc<Vec<CarrierShape>>>>,
}

/// An orthonormal complex basis (mass-scaled shapes).
type Basis = Vec<Vec<(f64, f64)>>;

impl<'a> CarrierSpeed<'a> {
    /// The branch data of `d` (modes `modes`, mesh excitation `exc`), `mesh_per_rpm` the mesh
    /// frequency per sun rpm (Hz/rpm).
    pub fn new(
        sys: &System,
        d: &'a Dynamics,
        modes: &'a MeanModes,
        exc: &Excitation,
        mesh_per_rpm: f64,
    ) -> Self {
        let k = sys.kinematics();
        let gyroscopic = sys.solver().gyroscopic;
        let omega = k.map_or(0.0, |k| k.omega_carrier);
        Self {
            d,
            modes,
            lumped: LumpedModel::new(sys),
            gyroscopic,
            omega_built: if gyroscopic { omega } else { 0.0 },
            omega_per_rpm: omega / sys.operating().sun_speed_rpm,
            mesh_per_rpm,
            forces: excitation_vectors(d, exc),
            solved: RefCell::new(HashMap::new()),
        }
    }

    /// The carrier-frame eigenpairs at sun speed `rpm`, solved once.
    fn solve(&self, rpm: f64) -> Option<Rc<Vec<CarrierShape>>> {
        if let Some(s) = self.solved.borrow().get(&rpm.to_bits()) {
            return Some(Rc::clone(s));
        }
        let omega_c = self.omega_per_rpm * rpm;
        let s = carrier_shapes(
            self.d,
            &self.lumped,
            self.gyroscopic,
            self.omega_built,
            omega_c,
        )
        .ok()
        .map(Rc::new)?;
        self.solved
            .borrow_mut()
            .insert(rpm.to_bits(), Rc::clone(&s));
        Some(s)
    }

    /// The start of branch `mode` (group of `multiplicity`) under harmonic `l`: the
    /// M-orthonormal basis of its cluster (the group with its neighbours within [`NEAR_REL`]
    /// in frequency, chained) and the row's position among the cluster's modes by modal force
    /// |φᵀ F_l| (the group as one, with its subspace's force), largest first.
    fn start(&self, mode: usize, multiplicity: usize, l: u32) -> (Basis, usize) {
        let f = &self.modes.natural_hz;
        let near = |a: usize, b: usize| {
            f[a] >= RIGID_BODY_HZ && (f[b] - f[a]).abs() <= NEAR_REL * f[b].abs()
        };
        let (mut lo, mut hi) = (mode, (mode + multiplicity.max(1)).min(f.len()));
        while lo > 0 && near(lo - 1, lo) {
            lo -= 1;
        }
        while hi < f.len() && near(hi, hi - 1) {
            hi += 1;
        }
        let force = |k: usize| match self.forces.get((l as usize).wrapping_sub(1)) {
            Some((fr, fi)) => {
                let phi = &self.modes.shapes[k];
                let re: f64 = phi.iter().zip(fr).map(|(p, v)| p * v).sum();
                let im: f64 = phi.iter().zip(fi).map(|(p, v)| p * v).sum();
                re * re + im * im
            }
            None => 0.0,
        };
        let own: f64 = (mode..mode + multiplicity.max(1))
            .map(force)
            .sum::<f64>()
            .sqrt();
        let position = (lo..hi)
            .filter(|&k| !(mode..mode + multiplicity.max(1)).contains(&k))
            .filter(|&k| force(k).sqrt() > own)
            .count();
        let sqrt_m: Vec<f64> = self.d.mass().iter().map(|m| m.sqrt()).collect();
        let shapes: Vec<Vec<(f64, f64)>> = (lo..hi)
            .map(|k| {
                let phi = &self.modes.shapes[k];
                phi.iter().zip(&sqrt_m).map(|(p, s)| (p * s, 0.0)).collect()
            })
            .collect();
        (orthonormal(&shapes), position)
    }

    /// Branch `mode` (0-based index of `MeanModes`, `multiplicity` modes in its group) at sun
    /// speed `rpm`, the member driven hardest by harmonic `l` if the group splits. None if an
    /// analysis fails.
    pub fn follow(&self, mode: usize, multiplicity: usize, l: u32, rpm: f64) -> Option<Followed> {
        let (start, position) = self.start(mode, multiplicity, l);
        let r = start.len().max(1);
        let mut basis = start.clone();
        let mut weakest = 1.0_f64;
        let mut at = 0.0;
        let mut prev = self.solve(0.0)?;
        let (chosen, s) = choose(&basis, &prev, r);
        weakest = weakest.min(s);
        basis = orthonormal(
            &chosen
                .iter()
                .map(|&j| prev[j].shape.clone())
                .collect::<Vec<_>>(),
        );
        let last = (rpm / GRID_RPM).ceil().max(1.0) as usize;
        let mut chosen = chosen;
        for i in 1..=last {
            let to = if i == last { rpm } else { i as f64 * GRID_RPM };
            let next = self.solve(to)?;
            let (c, b, s) = self.advance(&basis, at, to, &next, r, 0)?;
            (chosen, basis, weakest, at, prev) = (c, b, weakest.min(s), to, next);
        }
        let best = self.driven(&prev, &chosen, l, position);
        Some(Followed {
            frequency_hz: prev[best].frequency_hz,
            rank: best,
            start_mac: projection(&start, &prev[best].shape),
            weakest_step_mac: weakest,
        })
    }

    /// The sun speed n where l·f_mesh(n) meets branch `mode` (group of `multiplicity`),
    /// by n ← f(n)/(l f_mesh per rpm) from `rpm`, and the branch there. None if an analysis
    /// fails.
    pub fn fixed_point(
        &self,
        mode: usize,
        multiplicity: usize,
        l: u32,
        rpm: f64,
    ) -> Option<(f64, Followed)> {
        let mut n = rpm;
        let mut b = self.follow(mode, multiplicity, l, n)?;
        for _ in 0..CARRIER_ITERATIONS {
            let next = b.frequency_hz / (f64::from(l) * self.mesh_per_rpm);
            let done = (next - n).abs() <= CARRIER_CONVERGED * n.abs();
            n = next;
            if done {
                break;
            }
            b = self.follow(mode, multiplicity, l, n)?;
        }
        Some((n, b))
    }

    /// One step from sun speed `from` (basis `basis`) to `to` (eigenpairs `next`): the chosen
    /// eigenpairs, their basis and the weakest step projection, halving the step while that is
    /// below [`STEP_MAC`].
    fn advance(
        &self,
        basis: &Basis,
        from: f64,
        to: f64,
        next: &[CarrierShape],
        r: usize,
        depth: u32,
    ) -> Option<(Vec<usize>, Basis, f64)> {
        let (chosen, s) = choose(basis, next, r);
        if s >= STEP_MAC || depth >= MAX_HALVINGS {
            let b = orthonormal(
                &chosen
                    .iter()
                    .map(|&j| next[j].shape.clone())
                    .collect::<Vec<_>>(),
            );
            return Some((chosen, b, s));
        }
        let mid = 0.5 * (from + to);
        let half = self.solve(mid)?;
        let (_, b, s1) = self.advance(basis, from, mid, &half, r, depth + 1)?;
        let (c, b, s2) = self.advance(&b, mid, to, next, r, depth + 1)?;
        Some((c, b, s1.min(s2)))
    }

    /// Of the chosen eigenpairs, the one at `position` in descending modal force |uᴴ F_l|,
    /// u = M^{−1/2} ũ (the first if `l` has no excitation vector).
    fn driven(&self, shapes: &[CarrierShape], chosen: &[usize], l: u32, position: usize) -> usize {
        let Some((fr, fi)) = self.forces.get((l as usize).wrapping_sub(1)) else {
            return chosen[0];
        };
        let mass = self.d.mass();
        let force = |j: usize| {
            let (mut re, mut im) = (0.0, 0.0);
            for (i, &(a, b)) in shapes[j].shape.iter().enumerate() {
                let s = 1.0 / mass[i].sqrt();
                // conj(a + ib)(fr + i fi)
                re += s * (a * fr[i] + b * fi[i]);
                im += s * (a * fi[i] - b * fr[i]);
            }
            re.hypot(im)
        };
        let mut by_force = chosen.to_vec();
        by_force.sort_by(|&x, &y| force(y).total_cmp(&force(x)));
        by_force[position.min(by_force.len() - 1)]
    }
}

/// ‖Qᴴ u‖² / ‖u‖² for an orthonormal basis Q.
fn projection(basis: &Basis, u: &[(f64, f64)]) -> f64 {
    let norm2: f64 = u.iter().map(|&(a, b)| a * a + b * b).sum();
    let p: f64 = basis
        .iter()
        .map(|q| {
            let (re, im) = dot(q, u);
            re * re + im * im
        })
        .sum();
    p / norm2.max(f64::MIN_POSITIVE)
}

/// aᴴ b.
fn dot(a: &[(f64, f64)], b: &[(f64, f64)]) -> (f64, f64) {
    a.iter()
        .zip(b)
        .fold((0.0, 0.0), |(re, im), (&(ar, ai), &(br, bi))| {
            (re + ar * br + ai * bi, im + ar * bi - ai * br)
        })
}

/// The `r` eigenpairs of `shapes` best projected on `basis` (ascending index) and the weakest
/// of their projections.
fn choose(basis: &Basis, shapes: &[CarrierShape], r: usize) -> (Vec<usize>, f64) {
    let mut score: Vec<(usize, f64)> = shapes
        .iter()
        .enumerate()
        .map(|(j, s)| (j, projection(basis, &s.shape)))
        .collect();
    score.sort_by(|a, b| b.1.total_cmp(&a.1));
    score.truncate(r);
    let weakest = score.iter().map(|s| s.1).fold(1.0, f64::min);
    let mut chosen: Vec<usize> = score.into_iter().map(|s| s.0).collect();
    chosen.sort_unstable();
    (chosen, weakest)
}

/// Gram–Schmidt orthonormalisation (complex), dropping vectors dependent to 1e-12.
fn orthonormal(vectors: &[Vec<(f64, f64)>]) -> Basis {
    let mut out: Basis = Vec::new();
    for v in vectors {
        let mut w = v.clone();
        for q in &out {
            let (re, im) = dot(q, &w);
            for (wi, &(qr, qi)) in w.iter_mut().zip(q) {
                wi.0 -= re * qr - im * qi;
                wi.1 -= re * qi + im * qr;
            }
        }
        let norm = w.iter().map(|&(a, b)| a * a + b * b).sum::<f64>().sqrt();
        if norm > 1e-12 {
            out.push(w.iter().map(|&(a, b)| (a / norm, b / norm)).collect());
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::samples;
    use crate::solve::inputs::Caches;
    use crate::solve::modal_forces::modal_forces;

    /// The old rule: branch k is the k-th carrier-frame mode in ascending frequency, by the
    /// same fixed point (3 steps, as it was).
    fn rank_speed(c: &CarrierSpeed<'_>, mode: usize, l: u32, rpm: f64) -> f64 {
        let mut n = rpm;
        for _ in 0..3 {
            let f = c.solve(n).unwrap()[mode].frequency_hz;
            n = f / (f64::from(l) * c.mesh_per_rpm);
        }
        n
    }

    /// N = 3, flexible ring: mode 30 (2186.83 Hz, l = 1, t = 0 speed 3543.47 rpm) is crossed
    /// on the way to its resonance by the branch of the split twin pair 28/29 (3483–3485 Hz at
    /// Ω_c = 0), which the carrier frame lifts by ≈ +m f_c. Followed by shape, mode 30 keeps
    /// its start shape (projection > 0.9: the start modes are M-orthonormal, so above 0.5 no
    /// other start mode can hold as much, and the margin to 0.9 covers the gyroscopic
    /// non-orthogonality) while at that speed it is no longer the 30th in ascending order, and
    /// the 30th (what rank order follows) has less than half of mode 30's shape; the rank rule's
    /// speed lies more than 1 % away (the verification tolerance), so rank tracking fails here.
    #[test]
    fn shape_tracking_keeps_the_branch_that_rank_order_switches() {
        let sys =
            samples::paper_l_ring_with(&[("planets.count", "3"), ("ring.model", "\"modal\"")]);
        let d = crate::solve::run::equations(&sys, &Caches::new()).unwrap();
        let modes = MeanModes::of(&d).unwrap();
        let k = sys.kinematics().unwrap();
        let per_rpm = k.f_mesh / k.f_sun / 60.0;
        let exc = Excitation::new(&d, &modes, 1).unwrap();
        let c = CarrierSpeed::new(&sys, &d, &modes, &exc, per_rpm);
        let mode = 29;
        let f = modal_forces(&d, &modes, &exc);
        let row = f.iter().find(|f| f.mode == mode).unwrap();
        assert_eq!(row.multiplicity, 1);
        let rpm = row.frequency_hz / per_rpm;
        assert!((rpm - 3543.47).abs() < 0.1, "{rpm}");
        let (n, b) = c.fixed_point(mode, 1, 1, rpm).unwrap();
        assert!(b.start_mac > 0.9, "{b:?}");
        assert!(b.weakest_step_mac >= STEP_MAC, "{b:?}");
        assert_ne!(b.rank, mode, "{b:?}");
        let at = c.solve(n).unwrap();
        let (start, _) = c.start(mode, 1, 1);
        assert!(projection(&start, &at[mode].shape) < 0.5);
        let rank = rank_speed(&c, mode, 1, rpm);
        assert!(((rank - n) / n).abs() > 0.01, "shape {n} rank {rank}");
    }
}
