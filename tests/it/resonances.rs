//! `gearsweep resonances`: the paper's Table 4 and Table 5 speeds, the moving-load split and
//! the selection-rule table derived from [Parker & Lin 2004] (all in
//! `tests/data/reference/published.toml`), and bad ring-mode tables (exit 2 naming file, line
//! and column).

use gearsweep::model::reference::published;

use crate::common::*;

fn map(args: &[&str]) -> serde_json::Value {
    let p = system("paper-l-ring.toml");
    let mut all = vec!["resonances", p.to_str().unwrap()];
    all.extend_from_slice(args);
    all.push("--json");
    run_json(&all)
}

fn row<'a>(v: &'a serde_json::Value, mode: &str, l: u64, sign: i64) -> &'a serde_json::Value {
    v["resonances"]
        .as_array()
        .unwrap()
        .iter()
        .find(|r| r["mode"] == mode && r["harmonic"] == l && r["sign"] == sign)
        .unwrap_or_else(|| panic!("no row {mode} l={l} sign={sign}"))
}

fn rpm(r: &serde_json::Value) -> f64 {
    r["sun_speed_rpm"].as_f64().unwrap()
}

/// The paper's Table 4 (the seven nodal-diameter rows, f_mesh = f_mode with the lower twin's
/// Table 2 frequency) and Table 5's speed column (nodal circles, couplings), within the
/// published digits. Each row of the map is found by its Table 2 frequency: the shipped
/// ring-mode table carries Table 2's frequencies exactly.
#[test]
fn paper_convention_reproduces_tables_4_and_5() {
    let v = map(&["--convention", "paper"]);
    assert_eq!(v["convention"], "paper");
    let paper = &published().paper;
    let tol = paper.table4.speed_tolerance_rpm;
    let resonances = paper.resonances();
    assert_eq!(resonances.len(), 11);
    for p in &resonances {
        let r = v["resonances"]
            .as_array()
            .unwrap()
            .iter()
            .find(|r| {
                r["harmonic"] == 1
                    && r["sign"] == 0
                    && r["frequency_hz"].as_f64() == Some(p.frequency_hz)
            })
            .unwrap_or_else(|| panic!("no l = 1 row at {} Hz ({})", p.frequency_hz, p.mode));
        assert_eq!(r["type"], p.kind.as_str(), "{}", p.mode);
        if let Some(m) = p.nodal_diameters {
            assert_eq!(r["order"], m, "{}", p.mode);
        }
        assert!(
            (rpm(r) - p.speed_rpm).abs() < tol,
            "{}: {} vs {}",
            p.mode,
            rpm(r),
            p.speed_rpm
        );
    }
    // With 3 planets and tooth-count phasing 3ND is excitable (162 ± 3 ≡ 0 mod 3), 2ND is not.
    assert_eq!(row(&v, "3ND-a", 1, 0)["excitable"], true);
    assert_eq!(row(&v, "2ND-a", 1, 0)["excitable"], false);
    // System-mode rows are present.
    assert!(
        v["resonances"]
            .as_array()
            .unwrap()
            .iter()
            .any(|r| r["type"].as_str().unwrap().starts_with("system-"))
    );
}

/// With moving mesh points the 3ND mode resonates at two speeds either side of the paper's
/// (derived: n_sun = 60 f (z_s + z_r)/(z_s (z_r ± m)); `selection.moving_load_3nd` of the
/// reference file).
#[test]
fn moving_load_splits_the_3nd_resonance() {
    // The moving-load map uses the coupled-system frequency of each ring mode; for the 3ND
    // pair the coupling to the planetary set shifts it by ~0.02 % from the free-ring
    // frequency, so the speeds lie within 0.5 rpm of the free-ring values.
    let v = map(&["--convention", "moving-load"]);
    assert_eq!(v["ring_frequencies"], "coupled");
    let split = &published().selection.moving_load_3nd;
    let sel = &published().selection;
    let (zs, zr) = (f64::from(sel.sun_teeth), f64::from(sel.ring_teeth));
    let m = f64::from(split.nodal_diameters);
    let f_free = split.frequency_hz;
    for (sign, near) in [(1, split.speed_plus_rpm), (-1, split.speed_minus_rpm)] {
        let r = row(&v, "3ND-a", 1, sign);
        let f = r["frequency_hz"].as_f64().unwrap();
        assert!((f - f_free).abs() / f_free < 1e-3, "{r}");
        let derived = 60.0 * f * (zs + zr) / (zs * (zr + sign as f64 * m));
        assert!((rpm(r) - derived).abs() < 1e-6, "{r}");
        assert!((rpm(r) - near).abs() < 0.5, "{r}");
        assert_eq!(r["excitable"], true);
    }
}

/// Ring orders (0..=8) excited by l = 1, 2, 3 for N = 3, 4, 5, tooth-count phasing and in-phase
/// planets (`selection.ring_orders` of the reference file), read from the command's
/// `excitable` flags. The orders are
/// carried by a temp table with one mode per order (N = 4 cannot be equally spaced, so that
/// system sets `enforce_assembly = false`).
#[test]
fn selection_table_of_excited_orders() {
    let dir = tempfile::tempdir().unwrap();
    let sel = &published().selection;
    let mut csv =
        String::from("label,frequency_hz,modal_mass_kg,order,orientation,radial,tangential,type\n");
    for m in 0..=sel.max_order {
        let t = if m == 0 { 0.0 } else { -1.0 / f64::from(m) };
        csv.push_str(&format!(
            "m{m},{},10,{m},cos,1,{t},nodal-diameter\n",
            500 + 100 * m
        ));
    }
    write(dir.path(), "orders.csv", &csv);
    for orders in &sel.ring_orders {
        let n = orders.planets;
        for (phasing, expect) in [("tooth-count", None), ("in-phase", Some(&orders.in_phase))] {
            let text = paper_with(
                "phasing = \"tooth-count\"",
                &format!("phasing = \"{phasing}\"\nenforce_assembly = false"),
            )
            .replace("paper-l-ring-modes.csv", "orders.csv");
            let sys = write(dir.path(), &format!("s{n}-{phasing}.toml"), &text);
            let v = run_json(&[
                "resonances",
                sys.to_str().unwrap(),
                "--planets",
                &n.to_string(),
                "--harmonics",
                "3",
                "--convention",
                "paper",
                "--json",
            ]);
            for (i, want) in orders.tooth_count.iter().enumerate() {
                let l = i as u64 + 1;
                let got: Vec<u32> = v["resonances"]
                    .as_array()
                    .unwrap()
                    .iter()
                    .filter(|r| r["harmonic"] == l && r["excitable"] == true)
                    .filter_map(|r| r["order"].as_u64())
                    .map(|o| u32::try_from(o).unwrap())
                    .collect();
                let mut got = got;
                got.sort_unstable();
                let want = expect.unwrap_or(want);
                assert_eq!(&got, want, "N={n} l={l} {phasing}");
            }
        }
    }
}

fn bad_table(row: &str, key: &str) {
    let dir = tempfile::tempdir().unwrap();
    let csv = format!(
        "# a bad table\n\
         label,frequency_hz,damping_ratio,modal_mass_kg,order,orientation,radial,tangential,type\n\
         3ND-a,645.37,0.02,9.5,3,cos,1,-0.333,nodal-diameter\n{row}\n"
    );
    let modes = write(dir.path(), "bad.csv", &csv);
    let text = paper_with("paper-l-ring-modes.csv", "bad.csv");
    let sys = write(dir.path(), "sys.toml", &text);
    let out = run(&["resonances", sys.to_str().unwrap(), "--json"]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{row}: {err}");
    let want = format!("{}:4: key `{key}`", modes.display());
    assert!(err.contains(&want), "{row}: wanted `{want}` in `{err}`");
}

/// Bad modal tables exit 2 naming the file, the line (4) and the column.
#[test]
fn bad_tables_are_located() {
    bad_table(
        "x,-700,0.02,9.5,3,cos,1,-0.3,nodal-diameter",
        "frequency_hz",
    );
    bad_table("x,700,0.02,9.5,3,cos,1,-0.3,wobble", "type");
    bad_table("x,700,0.02,9.5,2.5,cos,1,-0.3,nodal-diameter", "order");
    // Missing column: the header line.
    let dir = tempfile::tempdir().unwrap();
    let modes = write(
        dir.path(),
        "bad.csv",
        "label,frequency_hz,order,orientation,radial,tangential,type\nx,1,2,cos,1,-0.5,coupling-2\n",
    );
    let sys = write(
        dir.path(),
        "sys.toml",
        &paper_with("paper-l-ring-modes.csv", "bad.csv"),
    );
    let out = run(&["resonances", sys.to_str().unwrap()]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(
        err.contains(&format!("{}:1: key `modal_mass_kg`", modes.display())),
        "{err}"
    );
}

/// No ring modes at all: exit 2 with a message.
#[test]
fn no_ring_modes_is_an_input_error() {
    let dir = tempfile::tempdir().unwrap();
    let text = paper_with("modes_file = \"paper-l-ring-modes.csv\"", "");
    let sys = write(dir.path(), "sys.toml", &text);
    let out = run(&["resonances", sys.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("no ring modes"));
}

/// Local maxima of `y` (interior points, ≥ both neighbours) above `share` of its maximum.
fn peaks(y: &[f64], share: f64) -> Vec<usize> {
    let max = y.iter().copied().fold(0.0, f64::max);
    (1..y.len() - 1)
        .filter(|&i| y[i] >= y[i - 1] && y[i] >= y[i + 1] && y[i] >= share * max)
        .collect()
}

/// N = 3, flexible ring, the rated torque 25 048 N·m at every speed: a scan 700–1400 rpm in
/// 10 rpm steps of the simulation and the modal-force map of the same system agree on the rim
/// fluctuation. Within the band, a prediction counts when its predicted response is ≥ 10 % of
/// the band's largest; every rim peak above 40 % of the curve's maximum (the 780 and 1310 rpm
/// peaks, carried by the loaded 3ND combinations mixed with the rotational modes) is matched by
/// such a prediction, and every such prediction is a rim peak, within 1 % of its speed or 2
/// speed steps (the scan's resolution plus one step for where the sampled peak falls). The
/// smaller rim peaks (about 25 % at 1050 and 1170 rpm) and the broad maxima of the RMS
/// accelerations come from the moving contact, which the map's t = 0 modes do not hold
/// (docs/RING.md §2). The unloaded combination of the 3ND twins (all ring) is in the band with
/// a force ≤ 1e-4 of the largest (measured 1.5e-5 at 1046 rpm: the twins' 0.25 Hz split and
/// their tangential shape leave it a small share; 1e-4 is three orders below the 10 %
/// significance): the twins are not one label.
#[test]
fn modal_force_map_predicts_the_simulated_rim_peaks_n3_flexible() {
    use gearsweep::post::record::OutputOptions;
    use gearsweep::post::resonance_forces::ForcedMap;
    use gearsweep::solve::run::Caches;
    let flex = ("ring.model", "\"modal\"");
    let caches = Caches::new();
    let map = ForcedMap::new(&paper_system(&[flex]), 1, &caches).unwrap();
    let speeds: Vec<f64> = (70..=140).map(|i| 10.0 * f64::from(i)).collect();
    let (lo, hi) = (speeds[1], speeds[speeds.len() - 2]);
    let band: Vec<_> = map
        .resonances
        .iter()
        .filter(|r| (lo..=hi).contains(&r.sun_speed_rpm))
        .collect();
    assert!(
        band.iter()
            .any(|r| r.ring_share > 0.99 && r.force_share <= 1e-4)
    );
    let rmax = band.iter().map(|r| r.response_m).fold(0.0, f64::max);
    let predicted: Vec<f64> = band
        .iter()
        .filter(|r| r.response_m >= 0.1 * rmax)
        .map(|r| r.sun_speed_rpm)
        .collect();
    let rim: Vec<f64> = speeds
        .iter()
        .map(|&n| {
            let rpm = format!("{n:.1}");
            let sys = paper_system(&[flex, ("operating.sun_speed_rpm", &rpm)]);
            let out = gearsweep::post::run::simulate(&sys, &OutputOptions::default(), &caches);
            out.unwrap().f64("rim_fluct_p2p_m")
        })
        .collect();
    let near = |a: f64, b: f64| (a - b).abs() <= (0.01 * b).max(20.0);
    let found: Vec<f64> = peaks(&rim, 0.1).into_iter().map(|i| speeds[i]).collect();
    let big = peaks(&rim, 0.4);
    assert!(big.len() >= 2, "{found:?}");
    for i in big {
        assert!(
            predicted.iter().any(|&p| near(p, speeds[i])),
            "rim peak at {} rpm, predictions {predicted:?}",
            speeds[i]
        );
    }
    assert!(!predicted.is_empty());
    for p in predicted {
        assert!(
            found.iter().any(|&s| near(p, s)),
            "predicted {p:.1} rpm, rim peaks at {found:?}"
        );
    }
}

/// N = 4 with equal spacing forced (the paper's case), tooth-count phasing: (l z_s) mod 4 = 0
/// drives only rotational modes through the sun meshes, but (l z_r) mod 4 = 2 for odd l drives
/// the planet modes through the ring meshes; the modal-force map lists them as excitable
/// (force ≥ 1 % of the largest). With the planets in phase the same modes get no force
/// (≤ 1e-6 of the largest: the planets' contributions cancel to rounding).
#[test]
fn n4_planet_modes_from_the_ring_meshes_are_excitable() {
    use gearsweep::post::resonance_forces::ForcedMap;
    use gearsweep::solve::modal::ModeClass;
    use gearsweep::solve::run::Caches;
    let caches = Caches::new();
    for ring in ["\"rigid\"", "\"modal\""] {
        let base = [
            ("planets.count", "4"),
            ("planets.enforce_assembly", "false"),
            ("ring.model", ring),
        ];
        let map = ForcedMap::new(&paper_system(&base), 1, &caches).unwrap();
        let planet = |m: &ForcedMap| {
            m.resonances
                .iter()
                .filter(|r| r.class == ModeClass::Planet)
                .map(|r| r.force_share)
                .fold(0.0, f64::max)
        };
        assert!(planet(&map) >= 0.01, "{ring}: {}", planet(&map));
        let mut inphase = base.to_vec();
        inphase.push(("planets.phasing", "\"in-phase\""));
        let map = ForcedMap::new(&paper_system(&inphase), 1, &caches).unwrap();
        assert!(planet(&map) <= 1e-6, "{ring} in phase: {}", planet(&map));
    }
}

/// The rigid-ring modes (`modes`, the map's system rows) are those of the simulation's own
/// equations: the lumped model at the mean of the PEM cycles equals the modes of the assembled
/// rigid-ring dynamics (at 0 rpm, so no speed terms) to 1e-9 relative (two eigensolves of the
/// same matrices assembled in two ways).
#[test]
fn rigid_modes_use_the_simulation_stiffness() {
    use gearsweep::post::modes::{ModeRows, ModesReport};
    use gearsweep::solve::run::Caches;
    let sys = paper_system(&[("operating.sun_speed_rpm", "0.0")]);
    let caches = Caches::new();
    let r = ModesReport::lumped(&sys, &caches).unwrap();
    let ModeRows::Lumped(groups) = &r.modes else {
        panic!("lumped rows")
    };
    let d = gearsweep::solve::run::equations(&sys, &caches).unwrap();
    let sim = gearsweep::solve::coupled::analyse(&d).unwrap();
    let mut i = 0;
    for g in groups {
        for _ in 0..g.multiplicity {
            let f = sim[i].frequency_hz;
            if g.frequency_hz > 1.0 {
                assert!(rel(f, g.frequency_hz) <= 1e-9, "{f} vs {}", g.frequency_hz);
            }
            i += 1;
        }
    }
    let (ks, kr) = gearsweep::solve::mean_modes::mean_mesh_stiffness(&sys, &caches).unwrap();
    assert!(rel(ks, sys.lumped().k_sp) > 0.01 && rel(kr, sys.lumped().k_rp) > 0.01);
}

/// A `[lumped]` mesh stiffness under a stiffness model that ignores it is refused, naming the
/// key (exit 2 through the binary).
#[test]
fn ignored_lumped_mesh_stiffness_is_an_input_error() {
    let p = system("paper-l-ring.toml");
    let out = run(&[
        "simulate",
        p.to_str().unwrap(),
        "--set",
        "lumped.sun_mesh_stiffness_n_per_m=1e9",
    ]);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("lumped.sun_mesh_stiffness_n_per_m"), "{err}");
    assert!(err.contains("pem"), "{err}");
    let ok = run(&[
        "simulate",
        p.to_str().unwrap(),
        "--set",
        "lumped.sun_mesh_stiffness_n_per_m=1e9",
        "--set",
        "mesh.time_varying=constant",
    ]);
    assert_eq!(
        ok.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&ok.stderr)
    );
}

/// `gearsweep resonances paper-l-ring.toml --planets 3 --ring RING --verify --from-rpm A
/// --to-rpm B --harmonics 2 -j 2 --json` with `extra` flags, parsed.
fn verify_json(ring: &str, from: &str, to: &str, extra: &[&str]) -> serde_json::Value {
    let p = system("paper-l-ring.toml");
    let mut args = vec![
        "resonances",
        p.to_str().unwrap(),
        "--planets",
        "3",
        "--ring",
        ring,
        "--verify",
        "--from-rpm",
        from,
        "--to-rpm",
        to,
        "--harmonics",
        "2",
        "-j",
        "2",
        "--json",
    ];
    args.extend_from_slice(extra);
    run_json(&args)
}

/// The checked prediction of mesh harmonic `l` in a `--verify` report, with its map speed and
/// its simulated peak's speed (rpm).
fn harmonic_row(v: &serde_json::Value, l: u64) -> (&serde_json::Value, f64, f64) {
    let predictions = v["predictions"].as_array().unwrap();
    let row = predictions
        .iter()
        .find(|p| p["prediction"]["harmonic"] == l)
        .unwrap_or_else(|| panic!("no l = {l} row: {predictions:?}"));
    let map_rpm = row["prediction"]["carrier_speed_rpm"].as_f64().unwrap();
    let sim = row["peak"]["sun_speed_rpm"].as_f64().unwrap_or(f64::NAN);
    (row, map_rpm, sim)
}

/// `--verify`, cut down to N = 3, flexible ring, 700–1400 rpm, mesh harmonics 1 and 2: every
/// significant prediction (response ≥ 10 % of the largest in the range) has a simulated peak
/// within 1 % of its carrier-frame speed (docs/VALIDATION.md §4.1 is the full table), and the
/// rim-fluctuation peaks near 780 and 1310 rpm are predicted and matched. The runs are real
/// (one simulation per speed through the sweep engine), so the curves hold measured values.
#[test]
fn verify_finds_the_n3_flexible_rim_peaks() {
    let v = verify_json("modal", "700", "1400", &["--span", "15%"]);
    let speeds = v["speeds_rpm"].as_array().unwrap();
    assert_eq!(v["runs"].as_u64().unwrap() as usize, speeds.len());
    let rim = v["curves"]
        .as_array()
        .unwrap()
        .iter()
        .find(|c| c[0] == "rim")
        .unwrap();
    assert!(
        rim[1]
            .as_array()
            .unwrap()
            .iter()
            .all(|x| x.as_f64().unwrap() > 0.0)
    );
    let predictions = v["predictions"].as_array().unwrap();
    assert!(predictions.len() >= 2, "{predictions:?}");
    for p in predictions {
        assert_eq!(p["found"], true, "{p}");
        assert!(p["difference"].as_f64().unwrap().abs() <= 0.01, "{p}");
    }
    let peaks = v["peaks"].as_array().unwrap();
    for want in [780.0, 1310.0] {
        let near = |x: f64| (x - want).abs() <= 0.01 * want;
        assert!(
            predictions
                .iter()
                .any(|p| near(p["prediction"]["carrier_speed_rpm"].as_f64().unwrap())),
            "no prediction near {want} rpm"
        );
        let peak = peaks
            .iter()
            .find(|k| {
                k["peak"]["curve"] == "rim" && near(k["peak"]["sun_speed_rpm"].as_f64().unwrap())
            })
            .unwrap_or_else(|| panic!("no rim peak near {want} rpm: {peaks:?}"));
        assert_eq!(peak["matched"], true, "{peak}");
    }
}

/// `--verify` on the rigid ring, N = 3, 2600–3000 rpm: the map's l = 2 resonance of the
/// rotational mode at 3463.5 Hz (2806.1 rpm) loses contact on the ring meshes (12.5 % of the
/// cycle), and its simulated peak bends down to 2773.8 rpm (−1.15 %: missed by the linear
/// speed). The harmonic balance of the nonlinear mesh law on the same speeds puts its peak at
/// 2775.1 rpm; that speed is checked, and found (measured −0.05 %). Bounds: the balance's
/// peak within 0.3 % of the simulated one (3 parabolic vertices through 0.5 % steps), and the
/// map's own speed more than 1 % away (so the test fails if the balance is not used).
#[test]
fn verify_checks_a_contact_loss_row_at_the_balance_peak() {
    let v = verify_json("rigid", "2600", "3000", &["--span", "3%", "--step", "0.5%"]);
    let (row, map_rpm, sim) = harmonic_row(&v, 2);
    let balance = row["balance_peak"]["sun_speed_rpm"].as_f64().unwrap();
    assert!(
        row["balance_contact_loss"].as_f64().unwrap() > 0.05,
        "{row}"
    );
    assert!((sim - map_rpm).abs() > 0.01 * map_rpm, "{row}");
    assert!((balance - sim).abs() <= 0.003 * sim, "{row}");
    assert_eq!(row["checked_rpm"].as_f64().unwrap(), balance, "{row}");
    assert_eq!(row["checked_at"], "balance", "{row}");
    assert_eq!(row["found"], true, "{row}");
    // Every run of the window settles on a periodic orbit (the balance's own kind).
    assert_eq!(row["nonperiodic_runs"], 0, "{row}");
    assert!(row["window_runs"].as_u64().unwrap() >= 12, "{row}");
}

/// `--verify` on the flexible (Table-2) ring, N = 3, 3800–4100 rpm: the map's l = 2
/// resonance of the rotational mode at 4937 Hz (4000.5 rpm) is no peak of its own. Its modal
/// damping ratio (9.3 %) gives it a half-power band of about ±9 % of its speed, wider than the
/// 8.5 % to its neighbour at 4550 Hz (3686 rpm, 8.3 %), so the two merge. The map's linear
/// response of all modes together peaks on the rim at 3922.3 rpm (−1.95 %), and the simulation
/// puts its rim peak at 3923.2 rpm (measured +0.02 %). Bounds: the linear peak within 0.3 % of
/// the simulated one (parabolic vertices through 0.2 % and 0.5 % steps), the map's own speed
/// more than 1 % away (so the test fails if the linear peak is not what is checked).
#[test]
fn verify_checks_a_merged_row_at_the_linear_peak() {
    let v = verify_json("modal", "3800", "4100", &["--span", "3%", "--step", "0.5%"]);
    let (row, map_rpm, sim) = harmonic_row(&v, 2);
    let linear = &row["prediction"]["linear_peak"];
    let lin = linear["sun_speed_rpm"].as_f64().unwrap();
    assert_eq!(row["prediction"]["distinct"], false, "{row}");
    assert_eq!(linear["curve"], "rim", "{row}");
    assert!((sim - map_rpm).abs() > 0.01 * map_rpm, "{row}");
    assert!((lin - sim).abs() <= 0.003 * sim, "{row}");
    assert_eq!(row["checked_at"], "linear-peak", "{row}");
    assert_eq!(row["checked_rpm"].as_f64().unwrap(), lin, "{row}");
    assert_eq!(row["found"], true, "{row}");
    // The l = 1 row of the same window is a peak of its own; the balance of the set made
    // axisymmetric loses contact there (7.4 % of the cycle), so its peak is the one checked.
    let (own, _, _) = harmonic_row(&v, 1);
    assert_eq!(own["prediction"]["distinct"], true, "{own}");
    assert!(own["balance_contact_loss"].as_f64().unwrap() > 0.0, "{own}");
    assert_eq!(own["checked_at"], "balance", "{own}");
}

/// `--verify` on the flexible (Table-2) ring, N = 3, 3400–3700 rpm: the simulation's
/// ring-mesh RMS acceleration peaks at 3518.5 rpm, where the map's linear response has no peak
/// (the l = 1 row of mode 30, 3543.8 rpm, merges into the linear rim peak at 3582.3 rpm, 1.8 %
/// away). The harmonic balance of the set made axisymmetric (twins at their mean frequency,
/// `RingModel::with_exact_twins`) carries the mesh stiffness cycle and puts mode 30's peak
/// there (measured 3518.40 against 3518.46 rpm, no contact loss): the peak is matched by that
/// balance peak. Bounds: the balance peak within 0.3 % of the simulated one (parabolic
/// vertices through 0.5 % steps), the row's speed checked more than 1 % away (so the test
/// fails if balance peaks are not candidates).
#[test]
fn verify_matches_a_parametric_peak_at_the_balance_peak() {
    let v = verify_json("modal", "3400", "3700", &["--span", "3%", "--step", "0.5%"]);
    let peaks = v["peaks"].as_array().unwrap();
    let peak = peaks
        .iter()
        .find(|k| k["peak"]["curve"] == "acc-ring")
        .unwrap_or_else(|| panic!("no ring-mesh peak: {peaks:?}"));
    let sim = peak["peak"]["sun_speed_rpm"].as_f64().unwrap();
    let near = peak["nearest_rpm"].as_f64().unwrap();
    assert_eq!(peak["nearest_at"], "balance", "{peak}");
    assert_eq!(peak["matched"], true, "{peak}");
    assert!((near - sim).abs() <= 0.003 * sim, "{peak}");
    let (row, _, _) = harmonic_row(&v, 1);
    assert_eq!(row["balance_contact_loss"].as_f64().unwrap(), 0.0, "{row}");
    let checked = row["checked_rpm"].as_f64().unwrap();
    assert!((checked - sim).abs() > 0.01 * sim, "{row}");
}

/// `--set` on a system command: 4 equally spaced planets cannot be assembled on the paper set,
/// so `--planets 4` alone is an input error naming `planets.spacing`, and with
/// `--set planets.enforce_assembly=false` (the paper's forced spacing, docs/VALIDATION.md §4.1)
/// the map is of 4 planets; a `--set` without `=` is an input error naming the flag.
#[test]
fn system_commands_take_key_path_overrides() {
    let p = system("paper-l-ring.toml");
    let base = ["resonances", p.to_str().unwrap(), "--planets", "4"];
    let out = run(&[&base[..], &["--convention", "modal-force"]].concat());
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("planets.spacing"));
    let v = map(&[
        "--planets",
        "4",
        "--set",
        "planets.enforce_assembly=false",
        "--convention",
        "modal-force",
    ]);
    assert_eq!(v["planets"], 4, "{v}");
    let out = run(&["info", p.to_str().unwrap(), "--set", "planets.count"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("--set planets.count"));
}

/// Bad `--verify` settings are input errors (exit 2) naming the flag, before any run.
#[test]
fn verify_settings_are_checked() {
    let p = system("paper-l-ring.toml");
    for (flag, value) in [("--span", "0%"), ("--step", "abc"), ("--tolerance", "150%")] {
        let out = run(&["resonances", p.to_str().unwrap(), "--verify", flag, value]);
        assert_eq!(out.status.code(), Some(2), "{flag} {value}");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.contains(&flag[2..]), "{err}");
    }
    let out = run(&["resonances", p.to_str().unwrap(), "--from-rpm", "700"]);
    assert_eq!(out.status.code(), Some(2));
}

/// `--convention carrier-frame`: the carrier-frame modes at the system's speed and the crossings;
/// at the system's speed the 3ND-dominated mode is seen by the fixed rim at its coupled
/// frequency (645.5 Hz within the coupling shift) while its carrier-frame frequency differs by
/// 3 f_c on one of its two lines.
#[test]
fn carrier_frame_report() {
    let v = map(&[
        "--planets",
        "3",
        "--ring",
        "modal",
        "--convention",
        "carrier-frame",
    ]);
    assert_eq!(v["ring_twins"], 8);
    let s = &v["at_speed"];
    let f_c = s["carrier_hz"].as_f64().unwrap();
    let modes = s["modes"].as_array().unwrap();
    let m3 = modes
        .iter()
        .find(|m| m["ring_share"].as_f64().unwrap() > 0.95 && m["ring_orders"][0]["order"] == 3)
        .expect("a 3ND-dominated mode");
    let f = m3["frequency_hz"].as_f64().unwrap();
    let lines = m3["fixed_lines"].as_array().unwrap();
    assert!(lines.iter().all(|l| {
        let x = l["frequency_hz"].as_f64().unwrap();
        ((x - f).abs() - 3.0 * f_c).abs() < 1e-6 * f
    }));
    assert!(
        lines
            .iter()
            .any(|l| (l["frequency_hz"].as_f64().unwrap() - 645.5).abs() < 15.0)
    );
    assert_eq!(v["campbell"].as_array().unwrap().len(), 101);
    assert!(!v["crossings"].as_array().unwrap().is_empty());
}

/// The `moving-load` map of a rigid ring on a structure couples the structure's modes for
/// their coupled frequencies. The rigid ring's supports already hold those modes' compliance
/// as its meshes see it (docs/RING.md §7.3), so the coupled analysis rests the ring body on
/// the modal ring's supports instead (`System::with_ring_modes`): its ring-mode rows equal
/// those of the same map with `ring.model = "modal"` (measured 0; bound 1e-12 relative). On the
/// rigid ring's supports they were up to 14.8 % away.
#[test]
fn moving_load_map_of_a_rigid_structure_ring_couples_on_the_modal_supports() {
    let p = system("paper-l-ring-fitted.toml");
    let base = [
        "resonances",
        p.to_str().unwrap(),
        "--convention",
        "moving-load",
        "--json",
    ];
    let rigid = run_json(&base);
    let modal = run_json(&[&base[..], &["--set", "ring.model=\"modal\""]].concat());
    let rows = |v: &serde_json::Value| -> Vec<f64> {
        v["resonances"]
            .as_array()
            .unwrap()
            .iter()
            .filter(|r| !r["mode"].as_str().unwrap().starts_with("sys"))
            .map(|r| r["frequency_hz"].as_f64().unwrap())
            .collect()
    };
    let (a, b) = (rows(&rigid), rows(&modal));
    assert!(
        a.len() > 10 && a.len() == b.len(),
        "{} vs {}",
        a.len(),
        b.len()
    );
    for (x, y) in a.iter().zip(&b) {
        assert!((x / y - 1.0).abs() < 1e-12, "{x} vs {y}");
    }
}
