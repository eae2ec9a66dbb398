//! The canonical single-degree-of-freedom gear-pair oscillator with backlash, and its
//! frequency continuation.
//!
//! Owns: the dimensionless equation of a gear pair's dynamic transmission error x (scaled by
//! the half backlash), in the form of Kahraman & Singh ("Non-linear dynamics of a spur gear
//! pair", J. Sound Vib. 142(1), 49–75, 1990) with constant mesh stiffness,
//!
//! x'' + 2ζ x' + g(x) = F_m + F_a cos(Ω τ),
//! g(x) = x − b for x > b, 0 for |x| ≤ b, x + b for x < −b,
//!
//! (τ = ω_n t, Ω the excitation frequency over the natural frequency, b the half backlash,
//! F_m the mean and F_a the alternating force over k b); its fixed-step time integration;
//! the continuation of a list of frequencies where each run starts from its predecessor's
//! end state; and the largest amplitude jump of a continuation (the jump-up or jump-down
//! frequency of the softening resonance with contact loss).
//!
//! # Method
//!
//! The scheme is the planetary solver's `rk4` (classical fourth-order Runge–Kutta on (x, x'),
//! fixed step, `solve::integrate`), written here for one coordinate because that stepper is
//! built on the planetary system's [`crate::solve::dynamics::Dynamics`]. A run takes an integer
//! number of steps per excitation period, so it ends at excitation phase 0 where the next run
//! starts, and the handover is that of the engine's chains (`solve::handover`): the state is
//! kept as (x, dx/dθ), θ = Ω τ, and the next run starts from (x, Ω' dx/dθ). The contact law is
//! continuous with a kink at x = ±b, so a step across a kink is only second-order accurate
//! locally; `docs/SOLVER.md` measures the effect on the jump frequencies (steps per period
//! 256 against 1024).

use thiserror::Error;

/// Parameters of the dimensionless gear-pair oscillator (all dimensionless: forces over the
/// mesh stiffness times the half backlash, lengths over the half backlash).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GearPairOscillator {
    /// Damping ratio ζ (1).
    pub damping_ratio: f64,
    /// Half backlash b (1; 1 when lengths are scaled by it).
    pub half_backlash: f64,
    /// Mean force F_m over k b (1).
    pub mean_force: f64,
    /// Alternating force amplitude F_a over k b (1).
    pub alternating_force: f64,
}

/// A state at excitation phase 0, in the phase-based form of the engine's handover.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PhaseState {
    /// Dynamic transmission error x over the half backlash (1).
    pub x: f64,
    /// Its derivative per excitation phase dx/dθ, θ = Ω τ (1/rad).
    pub dx_dtheta: f64,
}

/// The time grid of one run, in excitation periods.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SdofSettings {
    /// Fixed RK4 steps per excitation period.
    pub steps_per_period: usize,
    /// Periods discarded as transient.
    pub transient_periods: usize,
    /// Periods recorded.
    pub steady_periods: usize,
}

impl Default for SdofSettings {
    /// 256 steps per period; 100 transient periods (at ζ = 0.05 and Ω ≤ 1.2 a free vibration
    /// decays by exp(−2π ζ · 100 / Ω) ≤ 5e-12 of its start, so even the run right after a
    /// jump has settled); 20 recorded periods.
    fn default() -> Self {
        Self {
            steps_per_period: 256,
            transient_periods: 100,
            steady_periods: 20,
        }
    }
}

/// Bad input to the oscillator.
#[derive(Debug, Error, PartialEq)]
pub enum SdofError {
    /// A parameter outside its range.
    #[error("oscillator parameter {name} = {value} is outside its range ({rule})")]
    Parameter {
        /// Parameter name.
        name: &'static str,
        /// Its value.
        value: f64,
        /// The rule it breaks.
        rule: &'static str,
    },
}

/// What one run recorded over its steady window.
#[derive(Debug, Clone, PartialEq)]
pub struct SdofRun {
    /// Excitation frequency Ω over the natural frequency (1).
    pub frequency_ratio: f64,
    /// Half the peak-to-peak of x over the steady window (1).
    pub amplitude: f64,
    /// Mean of x over the steady window (1).
    pub mean: f64,
    /// Fraction of the steady window's samples with |x| ≤ b (teeth apart, 1).
    pub contact_loss_fraction: f64,
    /// Fraction of the steady window's samples with x < −b (back-side contact, 1).
    pub back_contact_fraction: f64,
    /// Poincaré samples (x, dx/dθ) at excitation phase 0, one pair per recorded period.
    pub poincare: Vec<f64>,
    /// State at the end of the run (excitation phase 0).
    pub end: PhaseState,
}

/// A jump between two neighbouring frequencies of a continuation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Jump {
    /// Frequency ratio of the last run before the jump (1).
    pub before: f64,
    /// Frequency ratio of the first run after the jump (1).
    pub after: f64,
    /// Amplitude before the jump (1).
    pub amplitude_before: f64,
    /// Amplitude after the jump (1).
    pub amplitude_after: f64,
}

impl Jump {
    /// The jump frequency: the midpoint of the pair (exact to half the continuation step).
    pub fn frequency_ratio(&self) -> f64 {
        0.5 * (self.before + self.after)
    }
}

impl GearPairOscillator {
    /// Check the parameters: ζ > 0, b ≥ 0, F_a ≥ 0, all finite.
    pub fn check(&self) -> Result<(), SdofError> {
        let bad = |name, value, rule| Err(SdofError::Parameter { name, value, rule });
        let all = [
            ("damping_ratio", self.damping_ratio),
            ("half_backlash", self.half_backlash),
            ("mean_force", self.mean_force),
            ("alternating_force", self.alternating_force),
        ];
        if let Some(&(name, value)) = all.iter().find(|(_, v)| !v.is_finite()) {
            return bad(name, value, "finite");
        }
        if self.damping_ratio <= 0.0 {
            return bad("damping_ratio", self.damping_ratio, "> 0");
        }
        if self.half_backlash < 0.0 {
            return bad("half_backlash", self.half_backlash, ">= 0");
        }
        if self.alternating_force < 0.0 {
            return bad("alternating_force", self.alternating_force, ">= 0");
        }
        Ok(())
    }

    /// The restoring force g(x) of the backlash law (1).
    #[inline]
    pub fn restoring(&self, x: f64) -> f64 {
        let b = self.half_backlash;
        if x > b {
            x - b
        } else if x < -b {
            x + b
        } else {
            0.0
        }
    }

    /// The static equilibrium under the mean force, at rest (x' = 0).
    pub fn rest(&self) -> PhaseState {
        let b = self.half_backlash;
        let x = if self.mean_force >= 0.0 {
            self.mean_force + b
        } else {
            self.mean_force - b
        };
        PhaseState { x, dx_dtheta: 0.0 }
    }

    /// The external force F_m + F_a cos(Ω τ) at time `tau`.
    #[inline]
    fn forcing(&self, omega: f64, tau: f64) -> f64 {
        self.mean_force + self.alternating_force * (omega * tau).cos()
    }

    /// The acceleration x'' of (1) under the external force `force` (from [`Self::forcing`]).
    #[inline]
    fn accel(&self, force: f64, x: f64, v: f64) -> f64 {
        force - 2.0 * self.damping_ratio * v - self.restoring(x)
    }

    /// One run at frequency ratio `omega` from `start`.
    pub fn run(
        &self,
        omega: f64,
        start: PhaseState,
        s: &SdofSettings,
    ) -> Result<SdofRun, SdofError> {
        self.check()?;
        if !(omega.is_finite() && omega > 0.0) {
            return Err(SdofError::Parameter {
                name: "frequency_ratio",
                value: omega,
                rule: "finite and > 0",
            });
        }
        let spp = s.steps_per_period.max(1);
        let h = 2.0 * std::f64::consts::PI / omega / spp as f64;
        let (mut x, mut v) = (start.x, omega * start.dx_dtheta);
        let mut rec = Window::default();
        for period in 0..s.transient_periods + s.steady_periods {
            let steady = period >= s.transient_periods;
            if steady {
                rec.poincare.extend_from_slice(&[x, v / omega]);
            }
            for i in 0..spp {
                if steady {
                    rec.add(x, self.half_backlash);
                }
                // τ restarts each period: the forcing is periodic in it, so the phase is exact.
                let tau = i as f64 * h;
                (x, v) = self.rk4_step(omega, tau, h, x, v);
            }
        }
        Ok(rec.finish(
            omega,
            PhaseState {
                x,
                dx_dtheta: v / omega,
            },
        ))
    }

    /// One classical RK4 step of length `h` from (x, v) at time `tau`; the two midpoint
    /// stages share one evaluation of the forcing.
    fn rk4_step(&self, omega: f64, tau: f64, h: f64, x: f64, v: f64) -> (f64, f64) {
        let f_mid = self.forcing(omega, tau + 0.5 * h);
        let a1 = self.accel(self.forcing(omega, tau), x, v);
        let (x2, v2) = (x + 0.5 * h * v, v + 0.5 * h * a1);
        let a2 = self.accel(f_mid, x2, v2);
        let (x3, v3) = (x + 0.5 * h * v2, v + 0.5 * h * a2);
        let a3 = self.accel(f_mid, x3, v3);
        let (x4, v4) = (x + h * v3, v + h * a3);
        let a4 = self.accel(self.forcing(omega, tau + h), x4, v4);
        (
            x + h / 6.0 * (v + 2.0 * v2 + 2.0 * v3 + v4),
            v + h / 6.0 * (a1 + 2.0 * a2 + 2.0 * a3 + a4),
        )
    }

    /// A continuation over `frequency_ratios` in the given order: the first run from `start`,
    /// each later one from its predecessor's end state.
    pub fn continuation(
        &self,
        frequency_ratios: &[f64],
        start: PhaseState,
        s: &SdofSettings,
    ) -> Result<Vec<SdofRun>, SdofError> {
        let mut state = start;
        let mut runs = Vec::with_capacity(frequency_ratios.len());
        for &omega in frequency_ratios {
            let r = self.run(omega, state, s)?;
            state = r.end;
            runs.push(r);
        }
        Ok(runs)
    }
}

/// The largest amplitude change between neighbouring runs of a continuation (None for fewer
/// than two runs).
pub fn largest_jump(runs: &[SdofRun]) -> Option<Jump> {
    runs.windows(2)
        .max_by(|a, b| {
            let da = (a[1].amplitude - a[0].amplitude).abs();
            let db = (b[1].amplitude - b[0].amplitude).abs();
            da.total_cmp(&db)
        })
        .map(|w| Jump {
            before: w[0].frequency_ratio,
            after: w[1].frequency_ratio,
            amplitude_before: w[0].amplitude,
            amplitude_after: w[1].amplitude,
        })
}

/// Running statistics of the steady window.
#[derive(Default)]
struct Window {
    n: usize,
    sum: f64,
    min: f64,
    max: f64,
    apart: usize,
    back: usize,
    poincare: Vec<f64>,
}

impl Window {
    fn add(&mut self, x: f64, b: f64) {
        if self.n == 0 {
            (self.min, self.max) = (x, x);
        }
        self.n += 1;
        self.sum += x;
        self.min = self.min.min(x);
        self.max = self.max.max(x);
        self.apart += usize::from(x.abs() <= b);
        self.back += usize::from(x < -b);
    }

    fn finish(self, omega: f64, end: PhaseState) -> SdofRun {
        let n = self.n.max(1) as f64;
        SdofRun {
            frequency_ratio: omega,
            amplitude: 0.5 * (self.max - self.min),
            mean: self.sum / n,
            contact_loss_fraction: self.apart as f64 / n,
            back_contact_fraction: self.back as f64 / n,
            poincare: self.poincare,
            end,
        }
    }
}
