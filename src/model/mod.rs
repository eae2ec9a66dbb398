//! Layer 1, the physical model: geometry, stiffness, lumped assembly, canonical systems.
//! No I/O, no parallelism, no output formats.
//!
//! Module order: each module imports only modules listed before it (outside tests), so the
//! model has no import circle. Leaves first:
//!
//! 1. `csv`, `raw`, `defaults`, `check`, `reference`: CSV conventions, raw TOML types,
//!    defaults, value rules, the published reference values;
//! 2. `geometry` (involute relations), `stiffness` (ISO 6336-1 method B, `MeshCycle`);
//! 3. `material`, `ring_fe` (the ring body's section and its finite elements), `excitation`,
//!    `mesh_table`;
//! 4. `gearset` (uses `geometry`, `stiffness`), `ring_structure` (the `[ring.structure]`
//!    keys validated into a `ring_fe` section; uses `gearset`, `ring_fe`), `frd` (CalculiX
//!    modal results on the mesh circle; uses `gearset`, `ring_structure`);
//! 5. `planets`, `operating`, `lumped_params` (use `gearset`; `lumped_params` also
//!    `material`);
//! 6. `lumped` (the Lin & Parker matrices, from `lumped_params`), `ring` (uses `excitation`,
//!    `gearset`, `material`, `ring_structure`, `frd`), `mesh_stiffness` (uses `gearset`, `lumped_params`,
//!    `mesh_table`);
//! 7. `system`, the top: the validating constructor over all of the above; `ring_fit` (the
//!    ring structure fitted to a published modal table; uses `ring`, `ring_structure`,
//!    `ring_fe`, `reference`);
//! 8. `pem` (potential energy method, fed from a `System`) and `samples` (canonical systems).

pub mod check;
pub mod csv;
pub mod defaults;
pub mod excitation;
pub mod frd;
pub mod gearset;
pub mod geometry;
pub mod lumped;
pub mod lumped_params;
pub mod material;
pub mod mesh_stiffness;
pub mod mesh_table;
pub mod operating;
pub mod pem;
pub mod planets;
pub mod raw;
pub mod reference;
pub mod ring;
pub mod ring_fe;
pub mod ring_fit;
pub mod ring_structure;
pub mod samples;
pub mod stiffness;
pub mod system;

/// The model's modules in the order of the list above: each may import only those before it.
pub const MODULE_ORDER: [&str; 24] = [
    "csv",
    "raw",
    "defaults",
    "check",
    "reference",
    "geometry",
    "stiffness",
    "material",
    "ring_fe",
    "excitation",
    "mesh_table",
    "gearset",
    "ring_structure",
    "frd",
    "planets",
    "operating",
    "lumped_params",
    "lumped",
    "ring",
    "mesh_stiffness",
    "system",
    "ring_fit",
    "pem",
    "samples",
];

#[cfg(test)]
mod tests {
    use super::MODULE_ORDER;

    /// The non-test files of `ring_fe` (its `tests.rs` is compiled only under `cfg(test)`).
    const RING_FE: &[&str] = &[
        include_str!("ring_fe/mod.rs"),
        include_str!("ring_fe/section.rs"),
        include_str!("ring_fe/mesh.rs"),
        include_str!("ring_fe/element.rs"),
        include_str!("ring_fe/assemble.rs"),
        include_str!("ring_fe/eigen.rs"),
        include_str!("ring_fe/modes.rs"),
        include_str!("ring_fe/cache.rs"),
        include_str!("ring_fe/statics.rs"),
    ];

    /// Source files of each model module, in [`MODULE_ORDER`].
    const SOURCES: [&[&str]; 24] = [
        &[include_str!("csv.rs")],
        &[include_str!("raw.rs")],
        &[include_str!("defaults.rs")],
        &[include_str!("check.rs")],
        &[include_str!("reference.rs")],
        &[include_str!("geometry.rs")],
        &[include_str!("stiffness.rs")],
        &[include_str!("material.rs")],
        RING_FE,
        &[include_str!("excitation.rs")],
        &[include_str!("mesh_table.rs")],
        &[include_str!("gearset.rs")],
        &[include_str!("ring_structure.rs")],
        &[include_str!("frd.rs")],
        &[include_str!("planets.rs")],
        &[include_str!("operating.rs")],
        &[include_str!("lumped_params.rs")],
        &[include_str!("lumped.rs")],
        &[include_str!("ring.rs")],
        &[include_str!("mesh_stiffness.rs")],
        &[include_str!("system.rs")],
        &[include_str!("ring_fit.rs")],
        &[include_str!("pem.rs")],
        &[include_str!("samples.rs")],
    ];

    /// The model modules `src` names as `crate::model::<name>` outside comments and outside
    /// its test module.
    fn model_imports(src: &str) -> Vec<String> {
        let code = src.split("#[cfg(test)]").next().unwrap_or(src);
        let mut out = Vec::new();
        for line in code.lines().filter(|l| !l.trim_start().starts_with("//")) {
            for (i, _) in line.match_indices("crate::model::") {
                let rest = &line[i + "crate::model::".len()..];
                let name: String = rest
                    .chars()
                    .take_while(|c| c.is_ascii_alphanumeric() || *c == '_')
                    .collect();
                if !out.contains(&name) {
                    out.push(name);
                }
            }
        }
        out
    }

    /// No import circle: every module imports only modules before it in [`MODULE_ORDER`].
    #[test]
    fn imports_follow_the_module_order() {
        let mut upward = Vec::new();
        for (rank, (name, files)) in MODULE_ORDER.iter().zip(SOURCES).enumerate() {
            for dep in files.iter().flat_map(|src| model_imports(src)) {
                match MODULE_ORDER.iter().position(|m| *m == dep) {
                    Some(r) if r < rank => {}
                    _ => upward.push(format!("{name} -> {dep}")),
                }
            }
        }
        assert!(upward.is_empty(), "imports against the order: {upward:?}");
        // The ring FE is a leaf: no file of it names another model module.
        let ring_fe: Vec<String> = RING_FE.iter().flat_map(|src| model_imports(src)).collect();
        assert!(ring_fe.is_empty(), "ring_fe imports {ring_fe:?}");
        assert_eq!(
            model_imports("use crate::model::a::B;\n// crate::model::c\n"),
            ["a"]
        );
    }
}

#[cfg(test)]
mod with_samples;
