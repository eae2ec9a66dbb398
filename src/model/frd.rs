//! CalculiX modal results as ring modes: the ASCII `.frd` parser, the `[ring.calculix]`
//! settings and the harmonic content of each mode on the mesh circle (`docs/RING.md`,
//! "CalculiX import").
//!
//! Owns: [`parse_frd`] (node block and `DISP` blocks of a `*FREQUENCY` step),
//! [`CalculixSettings`] (mesh circle, node tolerance, units) and [`circle_modes`], which picks
//! the nodes of the mesh circle and takes per mode the discrete Fourier transform of
//! (u_r, u_θ, u_z) round it. No file I/O: the caller passes the text.
//!
//! **Frame.** The CalculiX model's gear axis is its z axis through the origin; θ is measured
//! from +x towards +y, u_r outwards, u_θ in +θ. Eigenvectors are mass-normalised (φᵀMφ = 1 in
//! the model's units), as CalculiX writes them.

use std::f64::consts::PI;

use crate::model::check;
use crate::model::gearset::GearSet;
use crate::model::raw::{CalculixUnits, RawCalculix};
use crate::model::ring_structure::RingStructure;
use crate::source::{SourceMap, SpecError};

/// One mode of a `.frd`: its frequency and the displacement of every node it lists.
#[derive(Debug, Clone, PartialEq)]
pub struct FrdMode {
    /// Natural frequency, Hz (the value of the result block's `100CL` header).
    pub freq_hz: f64,
    /// (node id, (u_x, u_y, u_z)) in the model's length unit per unit modal coordinate.
    pub disp: Vec<(u32, [f64; 3])>,
}

/// The content of a `.frd` that the import reads.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct FrdResult {
    /// (node id, (x, y, z)) in the model's length unit.
    pub nodes: Vec<(u32, [f64; 3])>,
    /// The `DISP` blocks in file order.
    pub modes: Vec<FrdMode>,
}

/// An error at 1-based `line` of `file`.
fn err(file: &str, line: usize, rule: impl Into<String>) -> SpecError {
    SpecError {
        file: file.to_string(),
        line: Some(line),
        key: String::new(),
        rule: rule.into(),
    }
}

/// The node id and three numbers of a ` -1` record (I10 then three equal-width fields; the
/// fields may touch, `1.0E+00-2.0E-01`).
fn record(file: &str, line: usize, s: &str) -> Result<(u32, [f64; 3]), SpecError> {
    let bad = |what: &str| {
        err(
            file,
            line,
            format!("a ` -1` record must be ` -1`, a node id (10 columns) and 3 numbers: {what}"),
        )
    };
    let id_text = s.get(3..13).ok_or_else(|| bad("the line is too short"))?;
    let id: u32 = id_text
        .trim()
        .parse()
        .map_err(|_| bad(&format!("node id `{}`", id_text.trim())))?;
    let rest = s[13..].trim_end();
    if rest.len() < 3 || !rest.is_char_boundary(rest.len()) {
        return Err(bad("no values"));
    }
    let w = rest.len() / 3;
    let mut v = [0.0; 3];
    for (k, x) in v.iter_mut().enumerate() {
        let f = rest.get(k * w..(k + 1) * w).ok_or_else(|| bad("values"))?;
        *x = f
            .trim()
            .parse::<f64>()
            .ok()
            .filter(|x| x.is_finite())
            .ok_or_else(|| bad(&format!("value `{}`", f.trim())))?;
    }
    Ok((id, v))
}

/// The frequency (Hz) of a `  100CL` result header: the 12-column field after the set label,
/// else the third blank-separated token.
fn header_value(file: &str, line: usize, s: &str) -> Result<f64, SpecError> {
    let fixed = s.get(12..24).and_then(|f| f.trim().parse::<f64>().ok());
    let token = || {
        s.split_whitespace()
            .nth(2)
            .and_then(|t| t.parse::<f64>().ok())
    };
    fixed
        .or_else(token)
        .filter(|f| f.is_finite())
        .ok_or_else(|| {
            err(
                file,
                line,
                "a `100CL` header must carry the mode's frequency",
            )
        })
}

/// Block of a `.frd` being read.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Block {
    /// Outside any block the import reads.
    None,
    /// The `2C` node block.
    Nodes,
    /// A result block whose `-4` line is still to come.
    Result,
    /// The `DISP` result block.
    Disp,
    /// Another result block (stresses, …).
    Other,
}

/// Parse an ASCII `.frd` (CalculiX's result file, `*NODE FILE` / `U` of a `*FREQUENCY` step);
/// `file` labels the messages. Every error names the file and the 1-based line.
pub fn parse_frd(file: &str, text: &str) -> Result<FrdResult, SpecError> {
    let mut out = FrdResult::default();
    let mut block = Block::None;
    let mut current: Option<FrdMode> = None;
    let mut last = 0;
    for (i, s) in text.lines().enumerate() {
        let line = i + 1;
        last = line;
        if s.starts_with("    2C") {
            block = Block::Nodes;
        } else if s.starts_with("  100C") {
            current = Some(FrdMode {
                freq_hz: header_value(file, line, s)?,
                disp: Vec::new(),
            });
            block = Block::Result;
        } else if s.starts_with(" -4") && block == Block::Result {
            let name = s.get(3..).unwrap_or("").split_whitespace().next();
            block = if name == Some("DISP") {
                Block::Disp
            } else {
                Block::Other
            };
        } else if s.starts_with(" -1") && block == Block::Nodes {
            out.nodes.push(record(file, line, s)?);
        } else if s.starts_with(" -1") && block == Block::Disp {
            let r = record(file, line, s)?;
            if let Some(m) = current.as_mut() {
                m.disp.push(r);
            }
        } else if s.starts_with(" -3") {
            if block == Block::Disp {
                out.modes.extend(current.take());
            }
            block = Block::None;
        }
    }
    if block == Block::Disp || block == Block::Nodes {
        return Err(err(
            file,
            last,
            "the file ends inside a block (no ` -3` line)",
        ));
    }
    if out.nodes.is_empty() {
        return Err(err(
            file,
            1,
            "no node block (`    2C`): not a CalculiX .frd",
        ));
    }
    if out.modes.is_empty() {
        return Err(err(
            file,
            last,
            "no displacement results (`-4  DISP`): run a *FREQUENCY step with *NODE FILE, U",
        ));
    }
    Ok(out)
}

/// Validated `[ring.calculix]`, SI.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CalculixSettings {
    /// Radius of the mesh circle, m.
    pub mesh_circle_radius_m: f64,
    /// Axial position of the mesh circle, m.
    pub mesh_circle_z_m: f64,
    /// Node pick tolerance, m.
    pub tolerance_m: f64,
    /// Metres per model length unit.
    pub length_m: f64,
    /// Kilograms per model mass unit.
    pub mass_kg: f64,
    /// Modes above this frequency are left out (Hz; infinite: none).
    pub max_frequency_hz: f64,
}

impl CalculixSettings {
    /// Validate `[ring.calculix]` (absent: every default). The mesh circle defaults to the
    /// structure's mesh point, else the ring's root circle at half the face width.
    pub fn from_raw(
        map: &SourceMap,
        raw: Option<&RawCalculix>,
        gears: Option<&GearSet>,
        structure: Option<&RingStructure>,
    ) -> Result<Self, SpecError> {
        let r = raw.cloned().unwrap_or_default();
        let key = |k: &str| format!("ring.calculix.{k}");
        let radius = match (r.mesh_circle_radius_mm, structure, gears) {
            (Some(v), _, _) => check::pos(map, &key("mesh_circle_radius_mm"), v)? * 1e-3,
            (None, Some(s), _) => s.mesh_point.r_m,
            (None, None, Some(g)) => g.ring.root,
            (None, None, None) => {
                return Err(map.error(
                    key("mesh_circle_radius_mm"),
                    "needed without [gears] or [ring.structure]",
                ));
            }
        };
        let z = match (r.mesh_circle_z_mm, structure, gears) {
            (Some(v), _, _) if v.is_finite() => v * 1e-3,
            (Some(v), _, _) => {
                return Err(map.error(key("mesh_circle_z_mm"), format!("must be finite (got {v})")));
            }
            (None, Some(s), _) => s.mesh_point.z_m,
            (None, None, Some(g)) => 0.5 * g.face_width,
            (None, None, None) => {
                return Err(map.error(
                    key("mesh_circle_z_mm"),
                    "needed without [gears] or [ring.structure]",
                ));
            }
        };
        let tol = check::pos(map, &key("tolerance_mm"), r.tolerance_mm.unwrap_or(0.5))? * 1e-3;
        let fmax = check::opt_pos(map, &key("max_frequency_hz"), r.max_frequency_hz)?;
        let (length_m, mass_kg) = match r.units.unwrap_or(CalculixUnits::Si) {
            CalculixUnits::Si => (1.0, 1.0),
            CalculixUnits::MmTS => (1e-3, 1e3),
        };
        Ok(Self {
            mesh_circle_radius_m: radius,
            mesh_circle_z_m: z,
            tolerance_m: tol,
            length_m,
            mass_kg,
            max_frequency_hz: fmax.unwrap_or(f64::INFINITY),
        })
    }
}

/// Fourier coefficients (cos, sin) of one displacement component round the mesh circle.
pub type Coefficients = (f64, f64);

/// One mode seen on the mesh circle (SI: shapes in m per unit modal coordinate of a mode with
/// modal mass [`CircleMode::modal_mass_kg`]).
#[derive(Debug, Clone, PartialEq)]
pub struct CircleMode {
    /// 1-based position of the mode in the `.frd`.
    pub number: usize,
    /// Natural frequency, Hz.
    pub freq_hz: f64,
    /// The harmonic m that holds most of the mode's energy on the circle.
    pub harmonic: u32,
    /// u_r, u_θ, u_z on the circle at harmonic m: u = C cos mθ + S sin mθ (m: C only is the
    /// mean), metres.
    pub coefficients: [Coefficients; 3],
    /// Shares of u_r, u_θ, u_z in the circle's energy at harmonic m (sum 1).
    pub energy_split: [f64; 3],
    /// Generalised mass of the shape as written (kg): the unit mass of the model's units.
    pub modal_mass_kg: f64,
    /// Largest displacement of the mode anywhere in the model, m (for thresholds).
    pub max_disp_m: f64,
}

/// The nodes of `res` on the mesh circle of `s`: (θ, node index), sorted by θ.
fn circle_nodes(res: &FrdResult, s: &CalculixSettings) -> Vec<(f64, u32)> {
    let mut out: Vec<(f64, u32)> = res
        .nodes
        .iter()
        .filter_map(|&(id, [x, y, z])| {
            let (x, y, z) = (x * s.length_m, y * s.length_m, z * s.length_m);
            let on = (x.hypot(y) - s.mesh_circle_radius_m).abs() <= s.tolerance_m
                && (z - s.mesh_circle_z_m).abs() <= s.tolerance_m;
            on.then(|| (y.atan2(x).rem_euclid(2.0 * PI), id))
        })
        .collect();
    out.sort_by(|a, b| a.0.total_cmp(&b.0));
    out
}

/// Trapezoid weights (rad) of the sorted angles `th` round the full circle.
fn weights(th: &[f64]) -> Vec<f64> {
    let n = th.len();
    (0..n)
        .map(|k| {
            let before = if k == 0 {
                th[n - 1] - 2.0 * PI
            } else {
                th[k - 1]
            };
            let after = if k == n - 1 {
                th[0] + 2.0 * PI
            } else {
                th[k + 1]
            };
            0.5 * (after - before)
        })
        .collect()
}

/// Coefficients of u_r, u_θ, u_z at harmonics 0..=`m_max` of the circle values `u` at angles
/// `th` with weights `w`.
fn dft(th: &[f64], w: &[f64], u: &[[f64; 3]], m_max: u32) -> Vec<[Coefficients; 3]> {
    (0..=m_max)
        .map(|m| {
            let scale = if m == 0 { 0.5 / PI } else { 1.0 / PI };
            let mut c = [(0.0, 0.0); 3];
            for ((t, wk), v) in th.iter().zip(w).zip(u) {
                let (s, co) = (f64::from(m) * t).sin_cos();
                for j in 0..3 {
                    c[j].0 += scale * wk * v[j] * co;
                    c[j].1 += scale * wk * v[j] * s;
                }
            }
            c
        })
        .collect()
}

/// Energy of harmonic `m` with coefficients `c` round the circle, per component (∫ u² dθ).
fn energy(m: usize, c: &[Coefficients; 3]) -> [f64; 3] {
    let f = if m == 0 { 2.0 * PI } else { PI };
    c.map(|(a, b)| f * (a * a + b * b))
}

/// Each mode of `res` on the mesh circle of `s` (modes above `s.max_frequency_hz` left out).
/// Errors name `file`: too few nodes on the circle, a gap in it, a mode that lacks a circle
/// node's displacement.
pub fn circle_modes(
    file: &str,
    res: &FrdResult,
    s: &CalculixSettings,
) -> Result<Vec<CircleMode>, SpecError> {
    let ring = circle_nodes(res, s);
    let whole = |rule: String| SpecError {
        file: file.to_string(),
        line: None,
        key: String::new(),
        rule,
    };
    if ring.len() < 8 {
        return Err(whole(format!(
            "{} nodes lie within {} mm of the mesh circle (r = {} mm, z = {} mm); at least 8 \
             are needed (ring.calculix.mesh_circle_radius_mm, mesh_circle_z_mm, tolerance_mm)",
            ring.len(),
            s.tolerance_m * 1e3,
            s.mesh_circle_radius_m * 1e3,
            s.mesh_circle_z_m * 1e3
        )));
    }
    let th: Vec<f64> = ring.iter().map(|r| r.0).collect();
    let w = weights(&th);
    let gap = w.iter().fold(0.0f64, |a, &b| a.max(b));
    if gap > PI / 4.0 {
        return Err(whole(format!(
            "the nodes on the mesh circle leave a gap of {:.1}° (at most 45°): the model must \
             be the whole ring",
            2.0 * gap.to_degrees()
        )));
    }
    let m_max = ((ring.len() - 1) / 2).min(64) as u32;
    let mut out = Vec::new();
    for (k, mode) in res.modes.iter().enumerate() {
        if mode.freq_hz > s.max_frequency_hz {
            continue;
        }
        out.push(one_mode(file, k + 1, mode, &ring, (&th, &w), m_max, s)?);
    }
    Ok(out)
}

/// Mode `number` of the file on the circle nodes `ring`.
fn one_mode(
    file: &str,
    number: usize,
    mode: &FrdMode,
    ring: &[(f64, u32)],
    (th, w): (&[f64], &[f64]),
    m_max: u32,
    s: &CalculixSettings,
) -> Result<CircleMode, SpecError> {
    let lookup: std::collections::HashMap<u32, [f64; 3]> = mode.disp.iter().copied().collect();
    let mut u = Vec::with_capacity(ring.len());
    for &(t, id) in ring {
        let [ux, uy, uz] = lookup.get(&id).copied().ok_or_else(|| SpecError {
            file: file.to_string(),
            line: None,
            key: String::new(),
            rule: format!("mode {number} has no displacement of mesh-circle node {id}"),
        })?;
        let (sn, c) = t.sin_cos();
        let l = s.length_m;
        u.push([l * (c * ux + sn * uy), l * (-sn * ux + c * uy), l * uz]);
    }
    let coef = dft(th, w, &u, m_max);
    let energies: Vec<[f64; 3]> = coef.iter().enumerate().map(|(m, c)| energy(m, c)).collect();
    let total = |e: &[f64; 3]| e.iter().sum::<f64>();
    let m = (0..energies.len())
        .max_by(|&a, &b| total(&energies[a]).total_cmp(&total(&energies[b])))
        .unwrap_or(0);
    let e = energies[m];
    let sum = total(&e).max(f64::MIN_POSITIVE);
    let max_disp = mode
        .disp
        .iter()
        .map(|(_, d)| s.length_m * (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt())
        .fold(0.0, f64::max);
    Ok(CircleMode {
        number,
        freq_hz: mode.freq_hz,
        harmonic: m as u32,
        coefficients: coef[m],
        energy_split: e.map(|x| x / sum),
        modal_mass_kg: s.mass_kg * s.length_m * s.length_m,
        max_disp_m: max_disp,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `x` as CalculiX writes it: E12.5 with a two-digit signed exponent (`-1.23456E-03`).
    fn e12(x: f64) -> String {
        if x == 0.0 {
            return " 0.00000E+00".to_string();
        }
        let e = x.abs().log10().floor() as i32;
        let mut mant = x / 10f64.powi(e);
        let mut e = e;
        if format!("{:.5}", mant.abs()).starts_with("10") {
            mant /= 10.0;
            e += 1;
        }
        let s = format!("{mant:.5}E{}{:02}", if e < 0 { '-' } else { '+' }, e.abs());
        format!("{s:>12}")
    }

    /// A mode shape: (u_r, u_θ, u_z) of θ.
    type Shape = dyn Fn(f64) -> [f64; 3];

    /// A `.frd` of `n` nodes on the circle r = 0.3 m, z = 0.04 m (ids 1..=n, node k at
    /// θ = 2πk/n) plus one node off it, and the modes `shapes` (frequency, (u_r, u_θ, u_z) of θ).
    fn frd(n: usize, shapes: &[(f64, &Shape)]) -> String {
        let th = |k: usize| 2.0 * PI * (k as f64) / (n as f64);
        let mut s = String::from("    1C\n    1UUSER\n");
        s.push_str(&format!("    2C{:>26}{:>37}\n", n + 1, 1));
        for k in 0..n {
            let (sn, c) = th(k).sin_cos();
            s.push_str(&format!(
                " -1{:>10}{}{}{}\n",
                k + 1,
                e12(0.3 * c),
                e12(0.3 * sn),
                e12(0.04)
            ));
        }
        s.push_str(&format!(
            " -1{:>10}{}{}{}\n -3\n",
            n + 1,
            e12(0.31),
            e12(0.0),
            e12(0.0)
        ));
        for (i, (f, shape)) in shapes.iter().enumerate() {
            s.push_str("    1PSTEP                         1           1           1\n");
            s.push_str(&format!(
                "  100CL  {:>3}{f:>12.6}{:>12}                     2{:>5}MODAL      1\n",
                101 + i,
                n + 1,
                i + 1
            ));
            s.push_str(" -4  DISP        4    1\n -5  D1          1    2    1    0\n");
            for k in 0..=n {
                let t = if k < n { th(k) } else { 0.0 };
                let [ur, ut, uz] = shape(t);
                let (sn, c) = t.sin_cos();
                let (ux, uy) = (c * ur - sn * ut, sn * ur + c * ut);
                s.push_str(&format!(
                    " -1{:>10}{}{}{}\n",
                    k + 1,
                    e12(ux),
                    e12(uy),
                    e12(uz)
                ));
            }
            s.push_str(" -3\n");
        }
        s.push_str(" 9999\n");
        s
    }

    fn settings() -> CalculixSettings {
        CalculixSettings {
            mesh_circle_radius_m: 0.3,
            mesh_circle_z_m: 0.04,
            tolerance_m: 1e-4,
            length_m: 1.0,
            mass_kg: 1.0,
            max_frequency_hz: f64::INFINITY,
        }
    }

    #[test]
    fn writes_as_calculix_does() {
        assert_eq!(e12(-1.91456e-3), "-1.91456E-03");
        assert_eq!(e12(312.625e-3), " 3.12625E-01");
        assert_eq!(e12(0.999_999_9), " 1.00000E+00");
    }

    #[test]
    fn harmonic_and_coefficients_of_a_turned_three_diameter_mode() {
        // u_r = a cos 3(θ − φ), u_θ = −(a/3) sin 3(θ − φ), u_z = 0.2 a cos 3(θ − φ).
        let (a, phi) = (0.02, 0.3);
        let shape = move |t: f64| {
            let x = 3.0 * (t - phi);
            [a * x.cos(), -a / 3.0 * x.sin(), 0.2 * a * x.cos()]
        };
        let text = frd(48, &[(645.37, &shape)]);
        let res = parse_frd("r.frd", &text).unwrap();
        assert_eq!(res.nodes.len(), 49);
        assert_eq!(res.modes.len(), 1);
        assert_eq!(res.modes[0].freq_hz, 645.37);
        let c = circle_modes("r.frd", &res, &settings()).unwrap();
        assert_eq!(c.len(), 1);
        assert_eq!(c[0].harmonic, 3);
        let [(cr, sr), (ct, st), (cz, _)] = c[0].coefficients;
        // E12.5 keeps 6 significant digits: 1e-5 relative to a.
        let tol = 1e-5 * a;
        let x = 3.0 * phi;
        assert!((cr - a * x.cos()).abs() < tol && (sr - a * x.sin()).abs() < tol);
        assert!((st + a / 3.0 * x.cos()).abs() < tol && (ct - a / 3.0 * x.sin()).abs() < tol);
        assert!((cz - 0.2 * a * x.cos()).abs() < tol);
        let split = c[0].energy_split;
        let want = [1.0, 1.0 / 9.0, 0.04].map(|e| e / (1.0 + 1.0 / 9.0 + 0.04));
        assert!(
            (0..3).all(|j| (split[j] - want[j]).abs() < 1e-4),
            "{split:?}"
        );
    }

    #[test]
    fn too_few_nodes_on_the_circle_and_bad_lines_are_errors() {
        let flat = |_: f64| [0.01, 0.0, 0.0];
        let text = frd(48, &[(100.0, &flat)]);
        let mut far = settings();
        far.mesh_circle_radius_m = 0.25;
        let res = parse_frd("r.frd", &text).unwrap();
        let e = circle_modes("r.frd", &res, &far).unwrap_err();
        assert!(e.rule.contains("0 nodes lie within"), "{e}");
        // A value that is no number: the error names its line.
        let bad = text.replacen(" 3.00000E-01", " 3.0000xE-01", 1);
        let line = bad.lines().position(|l| l.contains("3.0000x")).unwrap() + 1;
        let e = parse_frd("r.frd", &bad).unwrap_err();
        assert_eq!((e.file.as_str(), e.line), ("r.frd", Some(line)), "{e}");
        // Cut inside a DISP block.
        let cut: String = text.lines().take(60).map(|l| format!("{l}\n")).collect();
        let e = parse_frd("r.frd", &cut).unwrap_err();
        assert!(e.rule.contains("ends inside a block"), "{e}");
        assert_eq!(e.line, Some(60));
        let e = parse_frd("r.frd", "hello\n").unwrap_err();
        assert!(e.rule.contains("not a CalculiX .frd"), "{e}");
    }
}
