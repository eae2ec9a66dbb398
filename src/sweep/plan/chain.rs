//! Continuation chains: the `[continuation]` table validated into a [`ChainSpec`], and the
//! global index of a chained sweep.
//!
//! A chained sweep orders its runs chain by chain: global index g = c · L + p, with L the
//! number of values of the continuation axis, p the position in the chain (0 = its first run)
//! and c the chain, c = b · D + d for the line b of the other digits (their mixed-radix
//! index, last fastest) and the direction d (0 = up, 1 = down when the direction is `both`,
//! else D = 1). Up-chains take the axis values in ascending order, down-chains descending.
//! So a chain is a contiguous range of global indices, and whole chains go to shards and
//! batches.

use toml::Value;

use super::Ctx;
use super::axes::{AxisColumn, AxisType, Dim, Values};
use crate::source::SpecError;
use crate::sweep::spec::RawContinuation;

/// Default of `max_state_change`.
pub const DEFAULT_MAX_STATE_CHANGE: f64 = 0.5;

/// Direction of a chain along the continuation axis.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Direction {
    /// Ascending axis values (a run-up).
    Up,
    /// Descending axis values (a run-down).
    Down,
}

impl Direction {
    /// `up` or `down` (the `direction` column).
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Up => "up",
            Self::Down => "down",
        }
    }
}

/// The validated `[continuation]` of a plan.
#[derive(Debug, Clone, PartialEq)]
pub struct ChainSpec {
    /// Key path of the continuation axis.
    pub key: String,
    /// Its index in [`super::Plan::columns`].
    pub column: usize,
    /// Its digit in [`super::Plan::dims`].
    pub dim: usize,
    /// The chain directions of every line: `[Up]`, `[Down]` or `[Up, Down]`.
    pub directions: Vec<Direction>,
    /// The axis digits in ascending order of their values (an up-chain's order).
    pub ascending: Vec<u64>,
    /// Relative state change above which a run is warned about as too coarse a step.
    pub max_state_change: f64,
    /// The axis values' text (part of a chained run's id).
    pub values_text: String,
}

impl ChainSpec {
    /// Runs per chain (the number of values of the continuation axis).
    pub fn len(&self) -> u64 {
        self.ascending.len() as u64
    }

    /// Whether the chains are empty (never, for a validated plan).
    pub fn is_empty(&self) -> bool {
        self.ascending.is_empty()
    }

    /// The axis digit at `position` of a chain in direction `dir`.
    pub fn digit(&self, dir: Direction, position: u64) -> u64 {
        let n = self.len();
        match dir {
            Direction::Up => self.ascending[position as usize],
            Direction::Down => self.ascending[(n - 1 - position) as usize],
        }
    }

    /// The text of the chain layout in the spec hash.
    pub fn hash_text(&self) -> String {
        let d: Vec<&str> = self.directions.iter().map(|d| d.as_str()).collect();
        format!("continuation {} {:?}", self.key, d)
    }
}

/// Where a run sits in its chain.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ChainPos {
    /// Chain index (the `branch` column): global indices `chain·len .. (chain+1)·len`.
    pub chain: u64,
    /// Position in the chain (0 = first run, started like an independent run).
    pub position: u64,
    /// Runs in the chain.
    pub len: u64,
    /// Direction of the chain.
    pub direction: Direction,
}

impl ChainPos {
    /// Global index of the predecessor (`None` for the first run of a chain).
    pub fn predecessor(&self) -> Option<u64> {
        (self.position > 0).then(|| self.chain * self.len + self.position - 1)
    }
}

/// Validate `[continuation]` against the built axes: the axis is an `[axes]` axis (one column
/// of its own digit), numeric, with at least two values; the direction is `up`, `down` or
/// `both`; `max_state_change` is a positive number.
pub(super) fn build(
    cx: &Ctx,
    raw: &RawContinuation,
    columns: &[AxisColumn],
    dims: &[Dim],
) -> Result<ChainSpec, SpecError> {
    let (dim, column, values) = continuation_axis(cx, raw, columns, dims)?;
    let directions = directions(cx, raw)?;
    let max_state_change = max_state_change(cx, raw)?;
    let num = |v: &Value| match v {
        Value::Integer(i) => *i as f64,
        Value::Float(f) => *f,
        _ => f64::NAN,
    };
    let mut ascending: Vec<u64> = (0..values.len()).collect();
    ascending.sort_by(|&a, &b| num(&values.get(a)).total_cmp(&num(&values.get(b))));
    Ok(ChainSpec {
        key: raw.axis.clone(),
        column,
        dim,
        directions,
        ascending,
        max_state_change,
        values_text: values.hash_text(),
    })
}

/// The continuation axis as (digit, column, values): an `[axes]` axis of one column of its
/// own digit, numeric, with at least two values.
fn continuation_axis(
    cx: &Ctx,
    raw: &RawContinuation,
    columns: &[AxisColumn],
    dims: &[Dim],
) -> Result<(usize, usize, Values), SpecError> {
    let found = dims.iter().enumerate().find_map(|(i, d)| match d {
        Dim::Grid { columns: c, values } if c.len() == 1 && columns[c[0]].key == raw.axis => {
            Some((i, c[0], values[0].clone()))
        }
        _ => None,
    });
    let Some((dim, column, values)) = found else {
        let grid: Vec<&str> = dims
            .iter()
            .filter_map(|d| match d {
                Dim::Grid { columns: c, .. } if c.len() == 1 => Some(columns[c[0]].key.as_str()),
                _ => None,
            })
            .collect();
        return Err(cx.err(
            "continuation.axis",
            format!(
                "the continuation axis must be an [axes] axis of the sweep (`{}` is not; the [axes] axes are: {})",
                raw.axis,
                if grid.is_empty() {
                    "none".to_string()
                } else {
                    grid.join(", ")
                }
            ),
        ));
    };
    if !matches!(columns[column].ty, AxisType::Int | AxisType::Float) {
        return Err(cx.err(
            "continuation.axis",
            format!(
                "the continuation axis must be numeric (`{}` is a {} axis): a chain follows a branch through neighbouring values",
                raw.axis,
                columns[column].ty.as_str()
            ),
        ));
    }
    if values.len() < 2 {
        return Err(cx.err(
            "continuation.axis",
            format!(
                "a chain of one run: the continuation axis `{}` has {} value(s), a chain needs at least 2",
                raw.axis,
                values.len()
            ),
        ));
    }
    Ok((dim, column, values))
}

/// The chain directions of `direction`: `up`, `down` or `both`.
fn directions(cx: &Ctx, raw: &RawContinuation) -> Result<Vec<Direction>, SpecError> {
    match raw.direction.as_str() {
        "up" => Ok(vec![Direction::Up]),
        "down" => Ok(vec![Direction::Down]),
        "both" => Ok(vec![Direction::Up, Direction::Down]),
        other => Err(cx.err(
            "continuation.direction",
            format!("the direction must be one of `up`, `down`, `both` (got `{other}`)"),
        )),
    }
}

/// `max_state_change` (relative), [`DEFAULT_MAX_STATE_CHANGE`] if unset; a finite number > 0.
fn max_state_change(cx: &Ctx, raw: &RawContinuation) -> Result<f64, SpecError> {
    match raw.max_state_change {
        None => Ok(DEFAULT_MAX_STATE_CHANGE),
        Some(x) if x.is_finite() && x > 0.0 => Ok(x),
        Some(x) => Err(cx.err(
            "continuation.max_state_change",
            format!("must be a finite number > 0 (got {x})"),
        )),
    }
}
