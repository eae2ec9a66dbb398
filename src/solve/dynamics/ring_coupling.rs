//! The flexible ring's modes coupled to the ring–planet meshes through the moving contact
//! points (modal synthesis): the gradients G_kn(t) and their rates, by de Moivre's recurrence
//! on the hot path.

use crate::solve::inputs::RingModeDyn;

/// Coupling of the ring modes to the ring–planet meshes through the moving contact points
/// θ_n(t) = ψ_n + Ω_c t (modal synthesis, docs/RING.md). The ring displacement at the contact point projected on
/// the line of action (Lin & Parker's ring gradient (−sin ψ_rn, cos ψ_rn) at ψ_rn = ψ_n + α_r)
/// is −w sin α_r + v cos α_r. A mode of order m ≥ 1 has the shape w = R cos φ, v = T sin φ,
/// φ = m(θ − θ_o), so it enters δ_rn with
/// G_kn(t) = −sin α_r R_k cos(m(θ_n − θ_o)) + cos α_r T_k sin(m(θ_n − θ_o)).
/// A mode of order 0 has the uniform shape w = R, v = T (`RingMode::shape_at`): a breathing
/// R and a twist T of the rim, so G_k = −sin α_r R_k + cos α_r T_k at every planet and
/// dG_k/dt = 0 (the terms m Ω_c of the turning contact points vanish). Its sign is the lumped
/// ring's: a rigid rotation θ of the ring (Lin & Parker's u_r = r_b θ, gradient +1 in δ_rn)
/// moves the rim at the pitch radius r by v = r θ, and cos α_r v = r_b θ = u_r, so a twist
/// T > 0 (the sense of a positive θ) lengthens δ_rn as a positive u_r does. The mesh force
/// loads the mode with −F_rn G_kn (virtual work: the same gradient).
#[derive(Debug, Clone, PartialEq)]
pub struct RingCoupling {
    /// Index of the first modal DOF.
    pub first: usize,
    /// Modes.
    pub modes: Vec<RingModeDyn>,
    /// Carrier speed Ω_c (rad/s).
    pub omega_c: f64,
    /// sin α_r, cos α_r.
    pub sin_ar: f64,
    /// cos α_r.
    pub cos_ar: f64,
    /// Planet angles ψ_n (rad).
    pub angles: Vec<f64>,
    /// Probe angle of the rim displacement (rad, fixed frame).
    pub measure_angle: f64,
    /// Per-mode constants of [`RingCoupling::gradient`] for the hot path, one per mode.
    pub coef: Vec<RingModeCoef>,
    /// Highest circumferential order of the modes.
    pub max_order: usize,
}

/// Constants of one mode's gradient: with φ = m(θ − θ_o),
/// G = A cos φ + B sin φ and dG/dt = m Ω_c (B cos φ − A sin φ), A = −sin α_r R, B = cos α_r T
/// for m ≥ 1, and A = −sin α_r R + cos α_r T, B = 0 for m = 0 (φ = 0: G = A, dG/dt = 0;
/// [`RingCoupling`]); cos φ and sin φ follow from cos mθ, sin mθ by the angle-difference
/// identities with the stored cos mθ_o, sin mθ_o. Every consumer reads G as
/// Re((A − iB) e^{iφ}), which the m = 0 constants keep.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RingModeCoef {
    /// Circumferential order m.
    pub order: usize,
    /// cos(m θ_o).
    pub cos_o: f64,
    /// sin(m θ_o).
    pub sin_o: f64,
    /// A = −sin α_r R (m ≥ 1); −sin α_r R + cos α_r T (m = 0).
    pub a: f64,
    /// B = cos α_r T (m ≥ 1); 0 (m = 0).
    pub b: f64,
    /// m Ω_c (rad/s).
    pub m_omega: f64,
}

impl RingCoupling {
    /// G_kn(t) and its time derivative.
    #[inline]
    pub fn gradient(&self, k: usize, planet: usize, t: f64) -> (f64, f64) {
        let md = &self.modes[k];
        if md.order == 0 {
            return (-self.sin_ar * md.radial + self.cos_ar * md.tangential, 0.0);
        }
        let m = f64::from(md.order);
        let th = self.angles[planet] + self.omega_c * t;
        let (s, c) = (m * (th - md.theta_o)).sin_cos();
        let g = -self.sin_ar * md.radial * c + self.cos_ar * md.tangential * s;
        let dg = m * self.omega_c * (self.sin_ar * md.radial * s + self.cos_ar * md.tangential * c);
        (g, dg)
    }

    /// The per-mode constants of [`RingCoupling::gradient`] for `modes` ([`RingModeCoef`]).
    pub fn coefficients(
        modes: &[RingModeDyn],
        sin_ar: f64,
        cos_ar: f64,
        omega_c: f64,
    ) -> Vec<RingModeCoef> {
        modes
            .iter()
            .map(|md| {
                let m = f64::from(md.order);
                let (so, co) = (m * md.theta_o).sin_cos();
                let (a, b) = if md.order == 0 {
                    (-sin_ar * md.radial + cos_ar * md.tangential, 0.0)
                } else {
                    (-sin_ar * md.radial, cos_ar * md.tangential)
                };
                RingModeCoef {
                    order: md.order as usize,
                    cos_o: co,
                    sin_o: so,
                    a,
                    b,
                    m_omega: m * omega_c,
                }
            })
            .collect()
    }

    /// G_kn(t) and dG_kn/dt of every mode k for planet `planet` into `g` and `dg` (one entry
    /// per mode), the same values as [`RingCoupling::gradient`] with one `sin_cos` per planet:
    /// cos mθ and sin mθ for m = 0..=max_order come from de Moivre's recurrence
    /// (cos(m+1)θ + i sin(m+1)θ) = (cos mθ + i sin mθ)(cos θ + i sin θ) (Abramowitz & Stegun
    /// 1964, 4.3.16–17 applied repeatedly), whose round-off grows like m ε (m ≤ 20 here).
    /// `cs` is scratch of at least 2 (max_order + 1) entries.
    #[inline]
    pub fn gradients_into(
        &self,
        planet: usize,
        t: f64,
        g: &mut [f64],
        dg: &mut [f64],
        cs: &mut [f64],
    ) {
        let th = self.angles[planet] + self.omega_c * t;
        let (s1, c1) = th.sin_cos();
        self.gradients_from(c1, s1, g, dg, cs);
    }

    /// [`RingCoupling::gradients_into`] from (cos θ_n, sin θ_n) of the planet's angle
    /// θ_n = ψ_n + Ω_c t.
    #[inline]
    pub fn gradients_from(&self, c1: f64, s1: f64, g: &mut [f64], dg: &mut [f64], cs: &mut [f64]) {
        let (cm, sm) = cs.split_at_mut(self.max_order + 1);
        Self::powers(c1, s1, cm, sm);
        for (k, cf) in self.coef.iter().enumerate() {
            let (cp, sp) = Self::phase(cf, cm, sm);
            g[k] = cf.a * cp + cf.b * sp;
            dg[k] = cf.m_omega * (cf.b * cp - cf.a * sp);
        }
    }

    /// cos mθ, sin mθ for m = 0..len by de Moivre's recurrence.
    #[inline]
    pub(super) fn powers(c1: f64, s1: f64, cm: &mut [f64], sm: &mut [f64]) {
        cm[0] = 1.0;
        sm[0] = 0.0;
        for m in 1..cm.len() {
            cm[m] = cm[m - 1] * c1 - sm[m - 1] * s1;
            sm[m] = sm[m - 1] * c1 + cm[m - 1] * s1;
        }
    }

    /// cos(mθ − mθ_o), sin(mθ − mθ_o) of one mode from the powers.
    #[inline]
    fn phase(cf: &RingModeCoef, cm: &[f64], sm: &[f64]) -> (f64, f64) {
        let (c, s) = (cm[cf.order], sm[cf.order]);
        (c * cf.cos_o + s * cf.sin_o, s * cf.cos_o - c * cf.sin_o)
    }

    /// Radial rim displacement of mode k per unit modal coordinate at the probe angle.
    pub fn probe(&self, k: usize) -> f64 {
        let md = &self.modes[k];
        md.radial * (f64::from(md.order) * (self.measure_angle - md.theta_o)).cos()
    }
}
