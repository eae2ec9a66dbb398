//! The axes of a sweep: the column and value types, and the checks that turn `[axes]`,
//! `[[zip]]` and `[random]` into the varied columns and the digits of the mixed-radix product
//! (each key a valid key path of the base system, varied once, its first value accepted by
//! the system's types).

use std::collections::HashMap;

use toml::{Table, Value};

use super::Ctx;
use super::base::raw_from_table;
use crate::source::SpecError;
use crate::sweep::keypath;
use crate::sweep::rng;
use crate::sweep::spec::{Distribution, Ordered, RawDistribution, RawRandom, RawSweep};

/// Type of an axis column.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum AxisType {
    /// int64.
    Int,
    /// float64.
    Float,
    /// string.
    Str,
    /// bool.
    Bool,
}

impl AxisType {
    /// Name used in schemas.
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Int => "int64",
            Self::Float => "float64",
            Self::Str => "string",
            Self::Bool => "bool",
        }
    }
}

/// One varied system key and its dataset column.
#[derive(Debug, Clone, PartialEq)]
pub struct AxisColumn {
    /// System key path (`operating.sun_speed_rpm`).
    pub key: String,
    /// Column name: the key path with `.` replaced by `__` (and `[i]` by `__i`).
    pub column: String,
    /// Column type.
    pub ty: AxisType,
    /// Unit read from the key's suffix (`_rpm` → `rpm`, `_n_per_m` → `N/m`), `1` otherwise.
    pub unit: &'static str,
}

/// The values of one axis.
#[derive(Debug, Clone, PartialEq)]
pub enum Values {
    /// Explicit values (already converted to the axis type, pairwise distinct).
    List(Vec<Value>),
    /// `from + i step`, i in 0..n, computed in floating point (distinct: the step is wider
    /// than the rounding of the values).
    Range {
        /// First value.
        from: f64,
        /// Step.
        step: f64,
        /// Count.
        n: u64,
    },
    /// `from + i step`, i in 0..n, computed in integers (from, to and step all integers; every
    /// value fits an i64).
    IntRange {
        /// First value.
        from: i64,
        /// Step (≠ 0).
        step: i64,
        /// Count.
        n: u64,
    },
}

impl Values {
    /// Number of values.
    pub fn len(&self) -> u64 {
        match self {
            Self::List(v) => v.len() as u64,
            Self::Range { n, .. } | Self::IntRange { n, .. } => *n,
        }
    }

    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The text of these values in the spec hash. A float range and an integer range whose
    /// ends are exact as floats keep the form of a range of two floats with an `int` flag, so
    /// the hash of a sweep with such ranges stays the hash its datasets were written with.
    pub fn hash_text(&self) -> String {
        match self {
            Self::List(v) => format!("List({v:?})"),
            Self::Range { from, step, n } => {
                format!("Range {{ from: {from:?}, step: {step:?}, n: {n}, int: false }}")
            }
            Self::IntRange { from, step, n } => {
                let (f, s) = (*from as f64, *step as f64);
                if f as i64 == *from && s as i64 == *step && f.abs() < 2f64.powi(53) {
                    format!("Range {{ from: {f:?}, step: {s:?}, n: {n}, int: true }}")
                } else {
                    format!("IntRange {{ from: {from}, step: {step}, n: {n} }}")
                }
            }
        }
    }

    /// Value `i` (< [`Values::len`]).
    pub fn get(&self, i: u64) -> Value {
        match self {
            Self::List(v) => v[i as usize].clone(),
            Self::Range { from, step, .. } => Value::Float(from + i as f64 * step),
            // In range by construction: from + (n − 1)·step lies between from and to.
            Self::IntRange { from, step, .. } => {
                Value::Integer((i128::from(*from) + i128::from(i) * i128::from(*step)) as i64)
            }
        }
    }
}

/// A random key.
#[derive(Debug, Clone, PartialEq)]
pub enum Dist {
    /// Uniform on [low, high).
    Uniform {
        /// Lower bound.
        low: f64,
        /// Upper bound.
        high: f64,
    },
    /// Normal truncated to mean ± tol.
    Normal {
        /// Mean.
        mean: f64,
        /// Standard deviation.
        std: f64,
        /// Truncation half-width.
        tol: f64,
    },
}

/// One digit of the mixed-radix product.
#[derive(Debug, Clone, PartialEq)]
pub enum Dim {
    /// A plain axis (one column) or a zip group (several columns, equal lengths).
    Grid {
        /// Indices into [`super::Plan::columns`].
        columns: Vec<usize>,
        /// Values per column.
        values: Vec<Values>,
    },
    /// Random samples: every key drawn per sample.
    Random {
        /// Seed.
        seed: u64,
        /// Number of samples.
        samples: u64,
        /// (column index, per-key stream, distribution).
        keys: Vec<(usize, u64, Dist)>,
    },
}

impl Dim {
    /// Radix of this digit.
    pub fn len(&self) -> u64 {
        match self {
            Self::Grid { values, .. } => values[0].len(),
            Self::Random { samples, .. } => *samples,
        }
    }

    /// Whether the digit has no value.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

/// Unit of a system key from its suffix (`_rpm` → `rpm`, `_n_per_m` → `N/m`), `1` otherwise.
pub fn unit_of(key: &str) -> &'static str {
    const SUFFIXES: &[(&str, &str)] = &[
        ("_n_per_m", "N/m"),
        ("_kg_m2", "kg m^2"),
        ("_kg_m3", "kg/m^3"),
        ("_rpm", "rpm"),
        ("_mm", "mm"),
        ("_um", "um"),
        ("_deg", "deg"),
        ("_kw", "kW"),
        ("_nm", "N m"),
        ("_gpa", "GPa"),
        ("_kg", "kg"),
    ];
    SUFFIXES
        .iter()
        .find(|(s, _)| key.ends_with(s))
        .map(|(_, u)| *u)
        .unwrap_or("1")
}

/// Column name of a key path: `.` → `__`, `[i]` → `__i`.
pub fn column_name(key: &str) -> String {
    key.replace(['.', '['], "__").replace(']', "")
}

fn num(v: &Value) -> Option<f64> {
    match v {
        Value::Integer(i) => Some(*i as f64),
        Value::Float(f) => Some(*f),
        _ => None,
    }
}

/// Type and convert a list of axis values.
fn list_values(cx: &Ctx, at: &str, list: &[Value]) -> Result<(Vec<Value>, AxisType), SpecError> {
    if list.is_empty() {
        return Err(cx.err(at, "an axis needs at least one value (empty list)"));
    }
    let kind = |v: &Value| match v {
        Value::Integer(_) => Some(AxisType::Int),
        Value::Float(_) => Some(AxisType::Float),
        Value::String(_) => Some(AxisType::Str),
        Value::Boolean(_) => Some(AxisType::Bool),
        _ => None,
    };
    let mut ty = None;
    for (i, v) in list.iter().enumerate() {
        let here = format!("{at}[{i}]");
        let k = kind(v).ok_or_else(|| {
            cx.err(
                &here,
                format!(
                    "wrong value type: axis values must be numbers, strings or booleans (got {})",
                    v.type_str()
                ),
            )
        })?;
        if let Value::Float(f) = v
            && !f.is_finite()
        {
            return Err(cx.err(
                &here,
                format!("axis values must be finite numbers (got {f})"),
            ));
        }
        ty = Some(match (ty, k) {
            (None, k) => k,
            (Some(a), b) if a == b => a,
            (Some(AxisType::Int | AxisType::Float), AxisType::Int | AxisType::Float) => {
                AxisType::Float
            }
            (Some(a), b) => {
                return Err(cx.err(
                    &here,
                    format!(
                        "wrong value type: all values of an axis must have one type ({} then {})",
                        a.as_str(),
                        b.as_str()
                    ),
                ));
            }
        });
    }
    let ty = ty.expect("non-empty");
    let values = list
        .iter()
        .map(|v| match (ty, v) {
            (AxisType::Float, Value::Integer(i)) => Value::Float(*i as f64),
            _ => v.clone(),
        })
        .collect();
    Ok((values, ty))
}

/// Largest number of values of one range.
const MAX_RANGE_VALUES: u64 = 1_000_000_000_000_000;

fn range_values(cx: &Ctx, at: &str, t: &Table) -> Result<(Values, AxisType), SpecError> {
    for k in t.keys() {
        if !["from", "to", "step"].contains(&k.as_str()) {
            return Err(cx.err(
                &format!("{at}.{k}"),
                format!("unknown range key `{k}`, expected `from`, `to`, `step`"),
            ));
        }
    }
    let get = |k: &str| -> Result<&Value, SpecError> {
        let v = t.get(k).ok_or_else(|| {
            cx.err(
                at,
                format!("a range needs `from`, `to` and `step` (missing `{k}`)"),
            )
        })?;
        if num(v).is_none() {
            return Err(cx.err(
                &format!("{at}.{k}"),
                format!(
                    "wrong value type: `{k}` must be a number (got {})",
                    v.type_str()
                ),
            ));
        }
        Ok(v)
    };
    match (get("from")?, get("to")?, get("step")?) {
        (Value::Integer(from), Value::Integer(to), Value::Integer(step)) => {
            int_range(cx, at, *from, *to, *step)
        }
        (from, to, step) => {
            let f = |v: &Value| num(v).expect("checked a number");
            float_range(cx, at, f(from), f(to), f(step))
        }
    }
}

/// An integer range, counted in integers (no rounding: `from = 2^62, to = 2^62 + 7,
/// step = 1` has 8 values).
fn int_range(
    cx: &Ctx,
    at: &str,
    from: i64,
    to: i64,
    step: i64,
) -> Result<(Values, AxisType), SpecError> {
    if step == 0 {
        return Err(cx.err(&format!("{at}.step"), "step must not be zero"));
    }
    let span = i128::from(to) - i128::from(from);
    if span != 0 && span.signum() != i128::from(step.signum()) {
        return Err(cx.err(
            &format!("{at}.step"),
            format!("step {step} has the wrong sign for a range from {from} to {to}"),
        ));
    }
    let n = span / i128::from(step) + 1;
    if n > i128::from(MAX_RANGE_VALUES) {
        return Err(cx.err(
            at,
            format!("range has too many values ({n}, at most 10^15)"),
        ));
    }
    let n = n as u64;
    Ok((Values::IntRange { from, step, n }, AxisType::Int))
}

/// A float range: `from + i·step` for i in 0..n, `to` included when it falls on the step
/// (within 10⁻⁹ of a step). The step must be wider than the rounding of the values, so no
/// two values coincide.
fn float_range(
    cx: &Ctx,
    at: &str,
    from: f64,
    to: f64,
    step: f64,
) -> Result<(Values, AxisType), SpecError> {
    for (k, v) in [("from", from), ("to", to), ("step", step)] {
        if !v.is_finite() {
            return Err(cx.err(
                &format!("{at}.{k}"),
                format!("`{k}` must be a finite number (got {v})"),
            ));
        }
    }
    if step == 0.0 {
        return Err(cx.err(&format!("{at}.step"), "step must not be zero"));
    }
    if to != from && (to - from).signum() != step.signum() {
        return Err(cx.err(
            &format!("{at}.step"),
            format!("step {step} has the wrong sign for a range from {from} to {to}"),
        ));
    }
    // Four units in the last place of the largest value: below that, rounding can map two
    // neighbouring values onto one float.
    let largest = from.abs().max(to.abs());
    if step.abs() <= 4.0 * f64::EPSILON * largest {
        return Err(cx.err(
            &format!("{at}.step"),
            format!(
                "duplicate axis values: step {step} is below the floating-point resolution of values near {largest:e}, neighbouring values would coincide"
            ),
        ));
    }
    let span = (to - from) / step;
    let n = (span + 1e-9 * span.abs().max(1.0)).floor() + 1.0;
    if n.is_nan() || n < 1.0 {
        return Err(cx.err(at, "empty range"));
    }
    if n > MAX_RANGE_VALUES as f64 {
        return Err(cx.err(
            at,
            format!("range has too many values ({n:e}, at most 10^15)"),
        ));
    }
    let n = n as u64;
    Ok((Values::Range { from, step, n }, AxisType::Float))
}

fn axis_values(cx: &Ctx, at: &str, v: &Value) -> Result<(Values, AxisType), SpecError> {
    match v {
        Value::Array(a) => {
            let (vals, ty) = list_values(cx, at, a)?;
            Ok((Values::List(vals), ty))
        }
        Value::Table(t) => range_values(cx, at, t),
        other => Err(cx.err(
            at,
            format!(
                "wrong value type: an axis is a list of values or a range {{ from, to, step }} (got {})",
                other.type_str()
            ),
        )),
    }
}

/// Identity of a list value for the duplicate check (`0.0` and `-0.0` are one value).
fn value_key(v: &Value) -> String {
    match v {
        Value::Float(f) if *f == 0.0 => "f0".into(),
        Value::Float(f) => format!("f{}", f.to_bits()),
        Value::Integer(i) => format!("i{i}"),
        Value::String(s) => format!("s{s}"),
        other => format!("o{other}"),
    }
}

/// The first repeated tuple of zipped columns (one column for a plain axis): `(i, j)` with
/// i < j and tuple j equal to tuple i. Ranges never repeat a value, so a group with a range
/// column has distinct tuples.
fn first_duplicate(columns: &[&Values]) -> Option<(u64, u64)> {
    let lists: Vec<&Vec<Value>> = columns
        .iter()
        .map(|c| match c {
            Values::List(v) => Some(v),
            _ => None,
        })
        .collect::<Option<_>>()?;
    let n = lists.first()?.len();
    let mut seen: HashMap<String, u64> = HashMap::with_capacity(n);
    for j in 0..n {
        let key: Vec<String> = lists.iter().map(|l| value_key(&l[j])).collect();
        if let Some(i) = seen.insert(key.join("\u{1f}"), j as u64) {
            return Some((i, j as u64));
        }
    }
    None
}

/// The varied columns and the digits of the product, in product order.
pub(super) struct Axes {
    /// Varied columns.
    pub(super) columns: Vec<AxisColumn>,
    /// Digits, first slowest.
    pub(super) dims: Vec<Dim>,
}

/// Check and type the axes of `raw` against the base system table `base`: `[axes]` in file
/// order, then each `[[zip]]` group, then `[random]`.
pub(super) fn build(cx: &Ctx, raw: &RawSweep, base: &Table) -> Result<Axes, SpecError> {
    let mut b = Builder {
        cx,
        base,
        seen: HashMap::new(),
        columns: Vec::new(),
        dims: Vec::new(),
    };
    for (key, v) in &raw.axes.0 {
        b.grid_axis(key, v)?;
    }
    for (g, group) in raw.zip.iter().enumerate() {
        b.zip_group(g, group)?;
    }
    if let Some(r) = &raw.random {
        b.random(r)?;
    }
    Ok(Axes {
        columns: b.columns,
        dims: b.dims,
    })
}

/// Accumulates columns and digits; remembers which keys are varied where.
struct Builder<'a> {
    cx: &'a Ctx<'a>,
    base: &'a Table,
    /// Key path → where it is varied (`axes.…`, `zip[g].…`, `random.axes.…`).
    seen: HashMap<String, String>,
    columns: Vec<AxisColumn>,
    dims: Vec<Dim>,
}

impl Builder<'_> {
    /// `key` is a key path and not varied yet.
    fn claim(&mut self, key: &str, at: &str) -> Result<(), SpecError> {
        keypath::parse(key).map_err(|e| self.cx.err(at, e.to_string()))?;
        if let Some(prev) = self.seen.insert(key.to_string(), at.to_string()) {
            return Err(self.cx.err(
                at,
                format!("duplicate axis `{key}` (already varied at `{prev}`)"),
            ));
        }
        Ok(())
    }

    /// The base system with `key` set to `first` still deserialises as a system.
    fn check_applies(&self, key: &str, at: &str, first: Value) -> Result<(), SpecError> {
        let mut t = self.base.clone();
        keypath::set(&mut t, key, first).map_err(|e| {
            self.cx
                .err(at, format!("axis is not a system parameter: {e}"))
        })?;
        raw_from_table(&t).map_err(|(k, r)| {
            self.cx.err(
                at,
                format!(
                    "axis `{key}` is not a system parameter or has the wrong type: {r} (at `{k}`)"
                ),
            )
        })?;
        Ok(())
    }

    /// Append the column of `key`; returns its index.
    fn push_column(&mut self, key: &str, ty: AxisType) -> usize {
        self.columns.push(AxisColumn {
            key: key.to_string(),
            column: column_name(key),
            ty,
            unit: unit_of(key),
        });
        self.columns.len() - 1
    }

    /// One `[axes]` entry: a digit of one column.
    fn grid_axis(&mut self, key: &str, v: &Value) -> Result<(), SpecError> {
        let at = format!("axes.{key}");
        self.claim(key, &at)?;
        let (values, ty) = axis_values(self.cx, &at, v)?;
        if let Some((i, j)) = first_duplicate(&[&values]) {
            return Err(self.cx.err(
                &format!("{at}[{j}]"),
                format!(
                    "duplicate axis value: value {j} of axis `{key}` equals value {i} ({}); each value of an axis must be distinct, or its runs repeat",
                    values.get(j)
                ),
            ));
        }
        self.check_applies(key, &at, values.get(0))?;
        let c = self.push_column(key, ty);
        self.dims.push(Dim::Grid {
            columns: vec![c],
            values: vec![values],
        });
        Ok(())
    }

    /// One `[[zip]]` group: a digit of several columns of equal lengths.
    fn zip_group(&mut self, g: usize, group: &Ordered<Value>) -> Result<(), SpecError> {
        let gat = format!("zip[{g}]");
        if group.0.is_empty() {
            return Err(self.cx.err(&gat, "a [[zip]] group needs at least one axis"));
        }
        let mut cols = Vec::new();
        let mut vals: Vec<Values> = Vec::new();
        for (key, v) in &group.0 {
            let at = format!("zip[{g}].{key}");
            self.claim(key, &at)?;
            let (values, ty) = axis_values(self.cx, &at, v)?;
            if let Some(first) = vals.first()
                && first.len() != values.len()
            {
                return Err(self.cx.err(
                    &at,
                    format!(
                        "zipped axes must have equal lengths (`{}` has {}, `{key}` has {})",
                        group.0[0].0,
                        first.len(),
                        values.len()
                    ),
                ));
            }
            self.check_applies(key, &at, values.get(0))?;
            cols.push(self.push_column(key, ty));
            vals.push(values);
        }
        if let Some((i, j)) = first_duplicate(&vals.iter().collect::<Vec<_>>()) {
            let first = &group.0[0].0;
            return Err(self.cx.err(
                &format!("zip[{g}].{first}[{j}]"),
                format!(
                    "duplicate zipped values: entry {j} of [[zip]] group {g} equals entry {i} in every axis; each entry must be distinct, or its runs repeat"
                ),
            ));
        }
        self.dims.push(Dim::Grid {
            columns: cols,
            values: vals,
        });
        Ok(())
    }

    /// `[random]`: one digit of `samples` draws of every key.
    fn random(&mut self, r: &RawRandom) -> Result<(), SpecError> {
        let cx = self.cx;
        if r.seed < 0 {
            return Err(cx.err(
                "random.seed",
                format!("must be an integer ≥ 0 (got {})", r.seed),
            ));
        }
        if r.samples < 1 {
            return Err(cx.err(
                "random.samples",
                format!("must be an integer ≥ 1 (got {})", r.samples),
            ));
        }
        if r.axes.0.is_empty() {
            return Err(cx.err(
                "random.axes",
                "[random] needs at least one key in [random.axes]",
            ));
        }
        let seed = r.seed as u64;
        let mut keys = Vec::new();
        for (key, d) in &r.axes.0 {
            let at = format!("random.axes.{key}");
            self.claim(key, &at)?;
            let dist = distribution(cx, &at, d)?;
            let st = rng::stream(seed, key);
            let first = draw(&dist, st, 0);
            self.check_applies(key, &at, Value::Float(first))?;
            keys.push((self.push_column(key, AxisType::Float), st, dist));
        }
        self.dims.push(Dim::Random {
            seed,
            samples: r.samples as u64,
            keys,
        });
        Ok(())
    }
}

/// The distribution of one random key at `at` (only its family's parameters, each finite).
fn distribution(cx: &Ctx, at: &str, d: &RawDistribution) -> Result<Dist, SpecError> {
    let fin = |name: &str, v: Option<f64>| -> Result<f64, SpecError> {
        let v = v.ok_or_else(|| {
            cx.err(
                at,
                format!("distribution {:?} needs `{name}`", d.distribution),
            )
        })?;
        if !v.is_finite() {
            return Err(cx.err(
                &format!("{at}.{name}"),
                format!("`{name}` must be a finite number (got {v})"),
            ));
        }
        Ok(v)
    };
    let unused = |names: &[(&str, Option<f64>)]| -> Result<(), SpecError> {
        for (n, v) in names {
            if v.is_some() {
                return Err(cx.err(
                    &format!("{at}.{n}"),
                    format!("`{n}` does not apply to this distribution"),
                ));
            }
        }
        Ok(())
    };
    match d.distribution {
        Distribution::Uniform => {
            unused(&[("mean", d.mean), ("std", d.std), ("tolerance", d.tolerance)])?;
            let low = fin("low", d.low)?;
            let high = fin("high", d.high)?;
            if low >= high {
                return Err(cx.err(
                    &format!("{at}.high"),
                    format!("needs low < high (got {low}, {high})"),
                ));
            }
            Ok(Dist::Uniform { low, high })
        }
        Distribution::Normal => {
            unused(&[("low", d.low), ("high", d.high)])?;
            let mean = fin("mean", d.mean)?;
            let std = fin("std", d.std)?;
            if std <= 0.0 {
                return Err(cx.err(&format!("{at}.std"), format!("must be > 0 (got {std})")));
            }
            let tol = match d.tolerance {
                None => 3.0 * std,
                Some(t) if t.is_finite() && t >= 0.01 * std => t,
                Some(t) => {
                    return Err(cx.err(
                        &format!("{at}.tolerance"),
                        format!("must be a finite number ≥ 0.01 std (got {t})"),
                    ));
                }
            };
            Ok(Dist::Normal { mean, std, tol })
        }
    }
}

/// Draw `sample` of distribution `d` on counter stream `stream`.
pub(super) fn draw(d: &Dist, stream: u64, sample: u64) -> f64 {
    match d {
        Dist::Uniform { low, high } => low + (high - low) * rng::uniform01(stream, sample, 0),
        Dist::Normal { mean, std, tol } => rng::truncated_normal(stream, sample, *mean, *std, *tol),
    }
}
