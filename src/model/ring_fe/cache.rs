//! The modal analyses and static solutions of ring sections, computed once per distinct input.
//!
//! A [`RingFeCache`] is a value its owner passes down (a sweep plan holds one for all its
//! runs, a lone system a fresh one); it is never a static. The key is the content of the
//! input: the bit patterns of every block and clamp coordinate, of the material, of the
//! refinement options and of the probe points, so two system files that spell one geometry
//! differently (a default written out, a length in other keys) share their analysis, and any
//! change of a length, however small, is a new analysis. Concurrent callers of one key wait
//! for the first one's result; different keys are analysed in parallel.
//!
//! The cache counts what it computed ([`RingFeCache::analyses`], [`RingFeCache::seconds`]),
//! so a test can check that a sweep of n ring designs costs at most n modal analyses and the
//! plan can price them.

use std::collections::HashMap;
use std::sync::atomic::{AtomicU64, AtomicUsize, Ordering};
use std::sync::{Arc, Mutex, OnceLock, PoisonError};
use std::time::Instant;

use super::section::{Clamp, Section};
use super::statics::{self, SupportStiffness, Surface};
use super::{Elastic, FeModes, FeOptions, Point, RingFeError, analyse};

/// Content key of an analysis: the bit patterns of all its inputs, with a tag per part.
pub type Key = Vec<u64>;

/// The content key of the analysis of `section` of material `mat` with `opts`, read at
/// `probes`.
pub fn key(section: &Section, mat: &Elastic, opts: &FeOptions, probes: &[Point]) -> Key {
    let mut k = Vec::with_capacity(8 + 4 * section.blocks.len() + 4 * section.clamps.len());
    k.push(section.blocks.len() as u64);
    for b in &section.blocks {
        k.extend([b.r_in_m, b.r_out_m, b.z_min_m, b.z_max_m].map(f64::to_bits));
    }
    k.push(section.clamps.len() as u64);
    for c in &section.clamps {
        let (tag, a, b, d) = match *c {
            Clamp::AxialFace {
                z_m,
                r_min_m,
                r_max_m,
            } => (1, z_m, r_min_m, r_max_m),
            Clamp::RadialFace {
                r_m,
                z_min_m,
                z_max_m,
            } => (2, r_m, z_min_m, z_max_m),
        };
        k.push(tag);
        k.extend([a, b, d].map(f64::to_bits));
    }
    k.extend([mat.youngs_pa, mat.poisson, mat.density_kg_m3].map(f64::to_bits));
    k.extend([
        u64::from(opts.harmonic_max),
        opts.element_size_m.to_bits(),
        opts.min_divisions as u64,
        opts.modes_per_harmonic as u64,
    ]);
    k.push(probes.len() as u64);
    for p in probes {
        k.extend([p.r_m, p.z_m].map(f64::to_bits));
    }
    k
}

/// One cached result, computed by the first caller that asks for its key.
type Cell<T> = Arc<OnceLock<Result<Arc<T>, RingFeError>>>;

/// Modal analyses and static support stiffnesses of ring sections, each computed once per
/// content key (module docs).
#[derive(Debug, Default)]
pub struct RingFeCache {
    /// Modal analyses by key.
    modes: Mutex<HashMap<Key, Cell<FeModes>>>,
    /// Static support stiffnesses by key.
    statics: Mutex<HashMap<Key, Cell<SupportStiffness>>>,
    /// Modal analyses computed.
    analyses: AtomicUsize,
    /// Static solutions computed.
    static_solves: AtomicUsize,
    /// Wall time of the modal analyses computed, ns.
    nanos: AtomicU64,
}

/// The cell of `key` in `map`, inserted empty when absent (the lock is held only for that).
fn cell<T>(map: &Mutex<HashMap<Key, Cell<T>>>, key: Key) -> Cell<T> {
    let mut m = map.lock().unwrap_or_else(PoisonError::into_inner);
    Arc::clone(m.entry(key).or_default())
}

impl RingFeCache {
    /// An empty cache.
    pub fn new() -> Self {
        Self::default()
    }

    /// The modes of [`analyse`]`(section, mat, opts, probes)`, computed on the first call with
    /// this content and shared afterwards (an error is cached too: the same input fails the
    /// same way).
    pub fn modes(
        &self,
        section: &Section,
        mat: &Elastic,
        opts: &FeOptions,
        probes: &[Point],
    ) -> Result<Arc<FeModes>, RingFeError> {
        let c = cell(&self.modes, key(section, mat, opts, probes));
        c.get_or_init(|| {
            let t = Instant::now();
            let r = analyse(section, mat, opts, probes).map(Arc::new);
            self.analyses.fetch_add(1, Ordering::SeqCst);
            let ns = u64::try_from(t.elapsed().as_nanos()).unwrap_or(u64::MAX);
            self.nanos.fetch_add(ns, Ordering::SeqCst);
            r
        })
        .clone()
    }

    /// The static support stiffness of `section` for loads on `surface`
    /// ([`statics::support_stiffness`]), computed once per content.
    pub fn support_stiffness(
        &self,
        section: &Section,
        mat: &Elastic,
        opts: &FeOptions,
        surface: &Surface,
    ) -> Result<Arc<SupportStiffness>, RingFeError> {
        let ends = [
            Point {
                r_m: surface.r_m,
                z_m: surface.z_min_m,
            },
            Point {
                r_m: surface.r_m,
                z_m: surface.z_max_m,
            },
        ];
        let c = cell(&self.statics, key(section, mat, opts, &ends));
        c.get_or_init(|| {
            self.static_solves.fetch_add(1, Ordering::SeqCst);
            statics::support_stiffness(section, mat, opts, surface).map(Arc::new)
        })
        .clone()
    }

    /// Modal analyses computed so far.
    pub fn analyses(&self) -> usize {
        self.analyses.load(Ordering::SeqCst)
    }

    /// Static solutions computed so far.
    pub fn static_solves(&self) -> usize {
        self.static_solves.load(Ordering::SeqCst)
    }

    /// Wall time of the modal analyses computed so far, s.
    pub fn seconds(&self) -> f64 {
        self.nanos.load(Ordering::SeqCst) as f64 * 1e-9
    }
}
