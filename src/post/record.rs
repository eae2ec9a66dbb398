//! What one run yields, as plain data the sweep engine writes (columns: `schemas/runs.v2.json`).
//!
//! Owns: the metric column list ([`METRIC_COLUMNS`]: name, type, unit, meaning — the source of
//! `schemas/runs.v2.json`'s metric part), the value type of one metric, and the channel record
//! used for spectra and time series. The solver fills a [`RunOutput`]; the store turns it into
//! Arrow columns without knowing any physics.

/// Type of a column.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ColumnType {
    /// 64-bit float.
    F64,
    /// Signed 64-bit integer.
    I64,
    /// UTF-8 string.
    Str,
    /// Boolean.
    Bool,
    /// List of 64-bit floats (e.g. one value per planet).
    ListF64,
}

impl ColumnType {
    /// Name used in `schemas/*.json`.
    pub fn as_str(self) -> &'static str {
        match self {
            Self::F64 => "float64",
            Self::I64 => "int64",
            Self::Str => "string",
            Self::Bool => "bool",
            Self::ListF64 => "list<float64>",
        }
    }
}

/// One column: name, type, SI unit (or "1" for dimensionless, "" for none), meaning.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ColumnDef {
    /// Column name (snake_case; non-SI units only as a suffix that says so).
    pub name: &'static str,
    /// Type.
    pub ty: ColumnType,
    /// Unit.
    pub unit: &'static str,
    /// Meaning.
    pub description: &'static str,
}

/// One metric value. `Null` where a metric does not apply (e.g. rim displacement of a rigid
/// ring).
#[derive(Debug, Clone, PartialEq)]
pub enum Value {
    /// A float.
    F64(f64),
    /// An integer.
    I64(i64),
    /// A string.
    Str(String),
    /// A boolean.
    Bool(bool),
    /// A list of floats.
    ListF64(Vec<f64>),
    /// Not applicable.
    Null,
}

const fn col(
    name: &'static str,
    ty: ColumnType,
    unit: &'static str,
    description: &'static str,
) -> ColumnDef {
    ColumnDef {
        name,
        ty,
        unit,
        description,
    }
}

use ColumnType::{Bool, F64, I64, ListF64, Str};

/// The metric columns of one run, in order. [`RunOutput::metrics`] holds one value per column.
pub const METRIC_COLUMNS: &[ColumnDef] = &[
    col("sun_torque_nm", F64, "N m", "sun (input) torque"),
    col(
        "tooth_load_n_per_mm",
        F64,
        "N/mm",
        "nominal sun-planet tangential tooth load per face width F_t/b = T_s/(N r_s b)",
    ),
    col(
        "load_in_stiffness_range",
        Bool,
        "-",
        "whether the tooth load lies in the range of the mesh-stiffness model (docs/MESH_STIFFNESS.md)",
    ),
    col(
        "f_carrier_hz",
        F64,
        "Hz",
        "carrier rotation frequency, ring fixed",
    ),
    col("f_mesh_hz", F64, "Hz", "mesh frequency z_r f_carrier"),
    col(
        "rms_rel_acc_sun_m_s2",
        ListF64,
        "m/s^2",
        "RMS relative vibration acceleration along the sun-planet line of action, per planet (mean removed)",
    ),
    col(
        "rms_rel_acc_sun_mean_m_s2",
        F64,
        "m/s^2",
        "mean over planets of rms_rel_acc_sun_m_s2",
    ),
    col(
        "rms_rel_acc_sun_max_m_s2",
        F64,
        "m/s^2",
        "max over planets of rms_rel_acc_sun_m_s2",
    ),
    col(
        "rms_rel_acc_ring_m_s2",
        ListF64,
        "m/s^2",
        "RMS relative vibration acceleration along the ring-planet line of action, per planet (mean removed)",
    ),
    col(
        "rms_rel_acc_ring_mean_m_s2",
        F64,
        "m/s^2",
        "mean over planets of rms_rel_acc_ring_m_s2",
    ),
    col(
        "rms_rel_acc_ring_max_m_s2",
        F64,
        "m/s^2",
        "max over planets of rms_rel_acc_ring_m_s2",
    ),
    col(
        "dynamic_factor_sun",
        F64,
        "1",
        "max dynamic sun-planet mesh force / static mesh force T_s/(N r_b,s)",
    ),
    col(
        "dynamic_factor_ring",
        F64,
        "1",
        "max dynamic ring-planet mesh force / static ring-planet mesh force",
    ),
    col(
        "load_sharing_sun",
        ListF64,
        "1",
        "load-sharing coefficient N max_t(F_n)/max_t(sum F) of each planet's sun mesh",
    ),
    col(
        "load_sharing_sun_max",
        F64,
        "1",
        "max over planets of load_sharing_sun",
    ),
    col(
        "load_sharing_ring",
        ListF64,
        "1",
        "load-sharing coefficient of each planet's ring mesh",
    ),
    col(
        "load_sharing_ring_max",
        F64,
        "1",
        "max over planets of load_sharing_ring",
    ),
    col(
        "sun_force_mean_n",
        ListF64,
        "N",
        "mean sun-planet mesh force per planet",
    ),
    col(
        "sun_force_min_n",
        ListF64,
        "N",
        "min sun-planet mesh force per planet",
    ),
    col(
        "sun_force_max_n",
        ListF64,
        "N",
        "max sun-planet mesh force per planet",
    ),
    col(
        "ring_force_mean_n",
        ListF64,
        "N",
        "mean ring-planet mesh force per planet",
    ),
    col(
        "ring_force_min_n",
        ListF64,
        "N",
        "min ring-planet mesh force per planet",
    ),
    col(
        "ring_force_max_n",
        ListF64,
        "N",
        "max ring-planet mesh force per planet",
    ),
    col(
        "contact_loss_sun",
        F64,
        "1",
        "fraction of the steady window any sun-planet mesh is out of contact",
    ),
    col(
        "contact_loss_ring",
        F64,
        "1",
        "fraction of the steady window any ring-planet mesh is out of contact",
    ),
    col(
        "orbit",
        Str,
        "-",
        "kind of steady state from the mesh deflections once per mesh cycle: periodic, quasi-periodic, chaotic or unresolved (docs/SOLVER.md)",
    ),
    col(
        "orbit_period_cycles",
        I64,
        "mesh cycles",
        "period of a periodic steady state in mesh cycles (1 = mesh-periodic, k > 1 = subharmonic; 0 when not periodic)",
    ),
    col(
        "chaos_k",
        F64,
        "1",
        "0-1 test for chaos statistic K of an aperiodic steady state (near 1 chaotic, near 0 regular; null when periodic or unresolved)",
    ),
    col(
        "poincare_force_sun_n",
        ListF64,
        "N",
        "Poincare samples of planet 1's sun-planet mesh force: one per mesh cycle, the last 32 of the steady window (a bifurcation diagram against speed)",
    ),
    col(
        "poincare_force_ring_n",
        ListF64,
        "N",
        "Poincare samples of planet 1's ring-planet mesh force: one per mesh cycle, the last 32 of the steady window",
    ),
    col(
        "rim_disp_rms_m",
        F64,
        "m",
        "RMS of the rim radial displacement at the measuring angle (null for a rigid ring)",
    ),
    col(
        "rim_disp_p2p_m",
        F64,
        "m",
        "peak-to-peak rim radial displacement at the measuring angle (null for a rigid ring)",
    ),
    col(
        "rim_fluct_p2p_m",
        F64,
        "m",
        "peak-to-peak rim radial displacement after removing the quasi-static planet-pass part (null for a rigid ring)",
    ),
    col(
        "modal_rms_m",
        ListF64,
        "m",
        "RMS of each ring modal coordinate scaled to rim displacement (null for a rigid ring)",
    ),
    col(
        "dominant_frequency_hz",
        F64,
        "Hz",
        "frequency of the largest line of the ring-planet relative acceleration spectrum",
    ),
    col(
        "steady_duration_s",
        F64,
        "s",
        "length of the recorded steady window (an integer number of carrier revolutions)",
    ),
    col("transient_duration_s", F64, "s", "discarded transient"),
    col("steps", I64, "1", "time steps taken (transient + steady)"),
    col("iterations", I64, "1", "contact iterations in all"),
    col(
        "wall_time_s",
        F64,
        "s",
        "wall-clock time of the run (not reproducible; excluded from bit-identity checks)",
    ),
];

/// One channel of a spectrum or time series.
#[derive(Debug, Clone, PartialEq)]
pub struct Channel {
    /// Channel name, e.g. `rel_acc_sun`, `force_ring`, `rim_disp`.
    pub name: String,
    /// Planet index (0-based) for per-planet channels, −1 otherwise.
    pub planet: i64,
    /// SI unit of `values`.
    pub unit: &'static str,
    /// Abscissa: frequency (Hz) for spectra, time (s) for time series.
    pub x: Vec<f64>,
    /// Abscissa in carrier orders (f / f_carrier) for spectra, carrier revolutions for series.
    pub x_orders: Vec<f64>,
    /// One-sided amplitudes (spectra) or samples (series).
    pub values: Vec<f64>,
}

/// Everything one run yields.
#[derive(Debug, Clone, PartialEq)]
pub struct RunOutput {
    /// One value per [`METRIC_COLUMNS`] entry, in order.
    pub metrics: Vec<Value>,
    /// Spectra, one per channel.
    pub spectra: Vec<Channel>,
    /// Time series (empty unless requested).
    pub timeseries: Vec<Channel>,
}

impl RunOutput {
    /// The value of metric `name`, if such a column exists.
    pub fn metric(&self, name: &str) -> Option<&Value> {
        METRIC_COLUMNS
            .iter()
            .position(|c| c.name == name)
            .and_then(|i| self.metrics.get(i))
    }

    /// A float metric (NaN when null or absent).
    pub fn f64(&self, name: &str) -> f64 {
        match self.metric(name) {
            Some(Value::F64(v)) => *v,
            Some(Value::I64(v)) => *v as f64,
            _ => f64::NAN,
        }
    }
}

/// Output choices that do not change the physics (and so not the run identity).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct OutputOptions {
    /// Record time series.
    pub timeseries: bool,
    /// Keep every k-th sample of a time series (≥ 1; 0 means 1).
    pub timeseries_decimation: usize,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn column_names_are_unique_snake_case() {
        let mut names: Vec<&str> = METRIC_COLUMNS.iter().map(|c| c.name).collect();
        assert!(names.iter().all(|n| {
            n.chars()
                .all(|c| c.is_ascii_lowercase() || c.is_ascii_digit() || c == '_')
        }));
        names.sort_unstable();
        names.dedup();
        assert_eq!(names.len(), METRIC_COLUMNS.len());
    }
}
