//! The ring body's structure from the system file (`[ring.structure]`): the toothed rim, the
//! L's axial web and radial flange and the clamp, validated into a
//! [`Section`] in metres for the built-in ring finite elements and for the gmsh/CalculiX
//! pipeline (`docs/RING.md`, "Ring structure").
//!
//! Owns: [`RingStructure`] (the section, its named segments, the mesh point and rim probe where
//! mode shapes are read) and [`RingStructure::from_raw`], which checks every geometric rule and
//! names the key that breaks it: lengths > 0 (offsets ≥ 0), a rim at or above the ring's root
//! circle, a teeth layer no deeper than the teeth, segments that neither overlap nor hang free,
//! a clamp on a face that exists.
//!
//! **Frame.** r is the radius from the gear axis, z the axial coordinate: the rim spans
//! z = 0..b (b = `rim_width_mm`), the web leaves the rim's side face z = b towards +z, the
//! flange points radially outward from the web (or rim). The mesh point is the inner surface of
//! the modelled body (rim or teeth layer) at z = b/2; the rim probe its outer surface at b/2.

use crate::model::check;
use crate::model::gearset::GearSet;
use crate::model::raw::{RawRingClamp, RawRingStructure, RingClampFace};
use crate::model::ring_fe::section::{Block, Clamp, Section};
use crate::source::{SourceMap, SpecError};

/// Key prefix of the structure table.
const KEY: &str = "ring.structure";

/// Slack (m) of the geometric comparisons: 1 nm, far below any drawn dimension.
const EPS_M: f64 = 1e-9;

/// A point of the r–z section (m).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct SectionPoint {
    /// Radius from the gear axis, m.
    pub r_m: f64,
    /// Axial coordinate, m.
    pub z_m: f64,
}

/// One named segment of the section (a block of [`Section::blocks`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Segment {
    /// `rim`, `teeth layer`, `web` or `flange`.
    pub name: &'static str,
    /// The key of the table that sets it (`ring.structure.web`).
    pub key: &'static str,
    /// Its rectangle, m.
    pub block: Block,
}

/// A validated ring structure: the section (blocks in the order of [`RingStructure::segments`],
/// clamps) and where mode shapes are read.
#[derive(Debug, Clone, PartialEq)]
pub struct RingStructure {
    /// The r–z section in metres, for the finite elements.
    pub section: Section,
    /// The segments, one per block of `section` (a bolt circle splits its segment in two).
    pub segments: Vec<Segment>,
    /// Where the mesh-circle displacements are read: inner surface of the body, mid-width.
    pub mesh_point: SectionPoint,
    /// Where the rim probe reads: outer surface of the rim, mid-width.
    pub rim_probe: SectionPoint,
    /// The rim's inner radius (m), at or above the ring's root radius.
    pub rim_inner_radius_m: f64,
    /// The rim's axial width b (m).
    pub rim_width_m: f64,
}

/// A rectangle from its radial and axial bounds (m).
fn block(r_in_m: f64, r_out_m: f64, z_min_m: f64, z_max_m: f64) -> Block {
    Block {
        r_in_m,
        r_out_m,
        z_min_m,
        z_max_m,
    }
}

/// Length in mm of key `name` of table `table`, > 0, in metres.
fn pos_mm(map: &SourceMap, table: &str, name: &str, v: f64) -> Result<f64, SpecError> {
    Ok(check::pos(map, &format!("{table}.{name}"), v)? * 1e-3)
}

/// Optional offset in mm of key `name` of table `table`, ≥ 0 (0 when absent), in metres.
fn offset_mm(map: &SourceMap, table: &str, name: &str, v: Option<f64>) -> Result<f64, SpecError> {
    Ok(check::opt_nonneg(map, &format!("{table}.{name}"), v, 0.0)? * 1e-3)
}

/// `a` in mm for messages.
fn mm(a: f64) -> String {
    format!("{:.3}", a * 1e3)
}

/// "r = a..b mm, z = c..d mm" of a block, for messages.
fn where_is(b: &Block) -> String {
    format!(
        "r = {}..{} mm, z = {}..{} mm",
        mm(b.r_in_m),
        mm(b.r_out_m),
        mm(b.z_min_m),
        mm(b.z_max_m)
    )
}

/// The rim's inner radius, its width and the teeth layer's depth (m), checked against the
/// ring gear's root circle and tooth depth when `gears` is given.
fn rim_frame(
    map: &SourceMap,
    raw: &RawRingStructure,
    gears: Option<&GearSet>,
) -> Result<(f64, f64, f64), SpecError> {
    let key_d = format!("{KEY}.rim_inner_diameter_mm");
    let r0 = match (raw.rim_inner_diameter_mm, gears) {
        (Some(d), g) => {
            let r0 = check::pos(map, &key_d, d)? * 0.5e-3;
            if let Some(g) = g.filter(|g| r0 < g.ring.root - EPS_M) {
                return Err(map.error(
                    key_d,
                    format!(
                        "the rim must not cut into the teeth: {d} mm is below the ring's root \
                         diameter {} mm",
                        mm(2.0 * g.ring.root)
                    ),
                ));
            }
            r0
        }
        (None, Some(g)) => g.ring.root,
        (None, None) => {
            return Err(map.error(
                key_d,
                "needed without [gears] (it defaults to the ring's root diameter)",
            ));
        }
    };
    let b = match (raw.rim_width_mm, gears) {
        (Some(w), _) => pos_mm(map, KEY, "rim_width_mm", w)?,
        (None, Some(g)) => g.face_width,
        (None, None) => {
            return Err(map.error(
                format!("{KEY}.rim_width_mm"),
                "needed without [gears] (it defaults to gears.face_width_mm)",
            ));
        }
    };
    let tl = offset_mm(map, KEY, "teeth_layer_mm", raw.teeth_layer_mm)?;
    let floor = gears.map_or(0.0, |g| g.ring.tip);
    if tl > 0.0 && r0 - tl < floor - EPS_M {
        let what = gears.map_or("the gear axis".to_string(), |g| {
            format!("the ring's tip circle (r = {} mm)", mm(g.ring.tip))
        });
        return Err(map.error(
            format!("{KEY}.teeth_layer_mm"),
            format!(
                "the teeth layer reaches r = {} mm, inside {what}: at most the tooth depth",
                mm(r0 - tl)
            ),
        ));
    }
    if r0 - tl <= 0.0 {
        return Err(map.error(
            format!("{KEY}.teeth_layer_mm"),
            "the teeth layer reaches the gear axis",
        ));
    }
    Ok((r0, b, tl))
}

/// The rim, the teeth layer, the web and the flange as named segments, in that order.
fn segments(
    map: &SourceMap,
    raw: &RawRingStructure,
    (r0, b, tl): (f64, f64, f64),
) -> Result<Vec<Segment>, SpecError> {
    let t = pos_mm(map, KEY, "rim_thickness_mm", raw.rim_thickness_mm)?;
    let mut out = vec![Segment {
        name: "rim",
        key: KEY,
        block: block(r0, r0 + t, 0.0, b),
    }];
    if tl > 0.0 {
        out.push(Segment {
            name: "teeth layer",
            key: KEY,
            block: block(r0 - tl, r0, 0.0, b),
        });
    }
    let web_key = "ring.structure.web";
    let mut host = out[0].block;
    if let Some(w) = &raw.web {
        let tw = pos_mm(map, web_key, "thickness_mm", w.thickness_mm)?;
        let len = pos_mm(map, web_key, "length_mm", w.length_mm)?;
        let inset = offset_mm(map, web_key, "inset_mm", w.inset_mm)?;
        let r_out = r0 + t - inset;
        if r_out - tw <= 0.0 {
            return Err(map.error(
                format!("{web_key}.thickness_mm"),
                "the web reaches the gear axis",
            ));
        }
        host = block(r_out - tw, r_out, b, b + len);
        out.push(Segment {
            name: "web",
            key: web_key,
            block: host,
        });
    }
    if let Some(f) = &raw.flange {
        let fk = "ring.structure.flange";
        let tf = pos_mm(map, fk, "thickness_mm", f.thickness_mm)?;
        let len = pos_mm(map, fk, "length_mm", f.length_mm)?;
        let z_far = host.z_max_m - offset_mm(map, fk, "position_mm", f.position_mm)?;
        out.push(Segment {
            name: "flange",
            key: fk,
            block: block(host.r_out_m, host.r_out_m + len, z_far - tf, z_far),
        });
    }
    Ok(out)
}

/// The key that places segment `s` (the one to change when it overlaps or hangs free).
fn placing_key(s: &Segment) -> String {
    match s.name {
        "web" => format!("{}.inset_mm", s.key),
        "flange" => format!("{}.position_mm", s.key),
        "teeth layer" => format!("{}.teeth_layer_mm", s.key),
        _ => s.key.to_string(),
    }
}

/// Length (m) of the common boundary of two non-overlapping rectangles (0: they do not touch
/// along an edge).
fn shared_edge(a: &Block, b: &Block) -> f64 {
    let overlap = |lo1: f64, hi1: f64, lo2: f64, hi2: f64| hi1.min(hi2) - lo1.max(lo2);
    let dr = overlap(a.r_in_m, a.r_out_m, b.r_in_m, b.r_out_m);
    let dz = overlap(a.z_min_m, a.z_max_m, b.z_min_m, b.z_max_m);
    if dr.abs() <= EPS_M && dz > EPS_M {
        dz
    } else if dz.abs() <= EPS_M && dr > EPS_M {
        dr
    } else {
        0.0
    }
}

/// Every segment after the first: no overlap with an earlier one, and a common edge with at
/// least one earlier one (a leg that hangs free is no part of the body).
fn check_union(map: &SourceMap, segs: &[Segment]) -> Result<(), SpecError> {
    for (i, s) in segs.iter().enumerate().skip(1) {
        let a = &s.block;
        for p in &segs[..i] {
            let b = &p.block;
            let dr = a.r_out_m.min(b.r_out_m) - a.r_in_m.max(b.r_in_m);
            let dz = a.z_max_m.min(b.z_max_m) - a.z_min_m.max(b.z_min_m);
            if dr > EPS_M && dz > EPS_M {
                return Err(map.error(
                    placing_key(s),
                    format!(
                        "the {} ({}) overlaps the {} ({})",
                        s.name,
                        where_is(a),
                        p.name,
                        where_is(b)
                    ),
                ));
            }
        }
        if segs[..i].iter().all(|p| shared_edge(a, &p.block) <= 0.0) {
            return Err(map.error(
                placing_key(s),
                format!(
                    "the {} ({}) is detached: it shares no edge with the {}",
                    s.name,
                    where_is(a),
                    segs[..i]
                        .iter()
                        .map(|p| p.name)
                        .collect::<Vec<_>>()
                        .join(" or the ")
                ),
            ));
        }
    }
    Ok(())
}

/// The segment named `name`, or an error at the clamp's `face` key.
fn clamp_host<'a>(
    map: &SourceMap,
    segs: &'a [Segment],
    name: &str,
    face: &str,
) -> Result<&'a Segment, SpecError> {
    segs.iter().find(|s| s.name == name).ok_or_else(|| {
        map.error(
            format!("{KEY}.clamp.face"),
            format!("face = \"{face}\" needs a {name} ([{KEY}.{name}])"),
        )
    })
}

/// The clamp of `raw` on the segments `segs`: the clamped face and, for a bolt circle, the
/// index of the segment to split at its radius.
fn clamp(
    map: &SourceMap,
    raw: Option<&RawRingClamp>,
    segs: &[Segment],
) -> Result<(Clamp, Option<(usize, f64)>), SpecError> {
    let c = raw.ok_or_else(|| {
        map.error(
            format!("{KEY}.clamp"),
            "the ring body needs a clamp: [ring.structure.clamp] with face = \"flange\", \
             \"web-end\", \"rim-outer\" or \"rim-side\"",
        )
    })?;
    let (z, host) = match c.face {
        RingClampFace::Flange => {
            let f = clamp_host(map, segs, "flange", "flange")?;
            (f.block.z_max_m, f)
        }
        RingClampFace::WebEnd => {
            let w = clamp_host(map, segs, "web", "web-end")?;
            (w.block.z_max_m, w)
        }
        RingClampFace::RimSide => (0.0, &segs[0]),
        RingClampFace::RimOuter => {
            let rim = segs[0].block;
            if segs
                .iter()
                .any(|s| s.name == "flange" && s.block.z_min_m < rim.z_max_m)
            {
                return Err(map.error(
                    format!("{KEY}.clamp.face"),
                    "the flange stands on the rim's outer face: clamp the flange instead",
                ));
            }
            if c.circle_diameter_mm.is_some() {
                return Err(map.error(
                    format!("{KEY}.clamp.circle_diameter_mm"),
                    "a bolt circle needs an axial face (flange, web-end or rim-side)",
                ));
            }
            let face = Clamp::RadialFace {
                r_m: rim.r_out_m,
                z_min_m: rim.z_min_m,
                z_max_m: rim.z_max_m,
            };
            return Ok((face, None));
        }
    };
    let (r_lo, r_hi) = axial_face_extent(segs, host, z);
    let Some(d) = c.circle_diameter_mm else {
        let face = Clamp::AxialFace {
            z_m: z,
            r_min_m: r_lo,
            r_max_m: r_hi,
        };
        return Ok((face, None));
    };
    let key = format!("{KEY}.clamp.circle_diameter_mm");
    let rc = check::pos(map, &key, d)? * 0.5e-3;
    if rc < r_lo - EPS_M || rc > r_hi + EPS_M {
        return Err(map.error(
            key,
            format!(
                "the circle (r = {} mm) must lie on the clamped face (r = {}..{} mm at z = {} mm)",
                mm(rc),
                mm(r_lo),
                mm(r_hi),
                mm(z)
            ),
        ));
    }
    let index = segs.iter().position(|s| std::ptr::eq(s, host)).unwrap_or(0);
    let face = Clamp::AxialFace {
        z_m: z,
        r_min_m: rc,
        r_max_m: rc,
    };
    Ok((face, Some((index, rc))))
}

/// Radial extent of the free axial face z = `z` of `host`: its own radial extent (and for the
/// rim's side face, the teeth layer's too).
fn axial_face_extent(segs: &[Segment], host: &Segment, z: f64) -> (f64, f64) {
    let mut lo = host.block.r_in_m;
    let hi = host.block.r_out_m;
    for s in segs {
        if s.name == "teeth layer" && (s.block.z_min_m - z).abs() <= EPS_M && host.name == "rim" {
            lo = lo.min(s.block.r_in_m);
        }
    }
    (lo, hi)
}

impl RingStructure {
    /// Validate `[ring.structure]` against the gear set (root circle, tooth depth, face width),
    /// naming the key of every broken rule.
    pub fn from_raw(
        map: &SourceMap,
        raw: &RawRingStructure,
        gears: Option<&GearSet>,
    ) -> Result<Self, SpecError> {
        let frame = rim_frame(map, raw, gears)?;
        let (r0, b, tl) = frame;
        let mut segs = segments(map, raw, frame)?;
        check_union(map, &segs)?;
        let (face, split) = clamp(map, raw.clamp.as_ref(), &segs)?;
        if let Some((i, rc)) = split {
            let whole = segs[i];
            if rc > whole.block.r_in_m + EPS_M && rc < whole.block.r_out_m - EPS_M {
                segs[i].block.r_out_m = rc;
                let mut outer = whole;
                outer.block.r_in_m = rc;
                segs.insert(i + 1, outer);
            }
        }
        let rim = segs[0].block;
        Ok(Self {
            section: Section {
                blocks: segs.iter().map(|s| s.block).collect(),
                clamps: vec![face],
            },
            segments: segs,
            mesh_point: SectionPoint {
                r_m: r0 - tl,
                z_m: 0.5 * b,
            },
            rim_probe: SectionPoint {
                r_m: rim.r_out_m,
                z_m: 0.5 * b,
            },
            rim_inner_radius_m: r0,
            rim_width_m: b,
        })
    }
}
