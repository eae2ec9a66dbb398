#!/usr/bin/env python3
"""CalculiX beside gearsweep's ring modes, matched by harmonic and family.

    compare.py CCX_JSON RING_JSON [--below-hz 3000] [--freq-tol 0.015] [--disp-tol 0.05]

CCX_JSON is the output of ring_ccx.py, RING_JSON that of `gearsweep ring SYSTEM --json` (its
`modes`, in the ring-modes.v1 columns). Each CalculiX mode below --below-hz is matched with the
gearsweep mode of the same harmonic (order m) and family (m = 0: radial-axial against
nodal-circle, torsional against unclassified; m >= 1: the doublet's twins against the cos and
sin rows) of the same rank in frequency. Checks:

- frequency within --freq-tol (relative);
- the mesh-circle in-plane amplitudes of the unit-modal-mass shape, (|R|, |T|) / sqrt(M) of
  the gearsweep row against CalculiX's (|u_r|, |u_theta|), within --disp-tol of the CalculiX
  mode's whole mesh-circle amplitude |(u_r, u_theta, u_z)| (the in-plane part of an axial mode
  is small, so a tolerance relative to itself would test round-off, not the model).

A torsional m = 0 mode of a CalculiX import carries its tangential amplitude to the operating
pitch radius (T x R_pitch / R_circle, docs/RING.md §3.2): when RING_JSON gives
`mesh_circle_radius_mm` (an import), CalculiX's u_theta of such a mode is levered the same way
before the comparison.

Prints one line per mode and exits 1 if any check fails or if CalculiX did not reach
--below-hz (more modes are then needed).
"""

import argparse
import json
import math
import sys


def family_ccx(mode):
    """Matching key of a CalculiX mode."""
    if mode["harmonic"] == 0:
        return (0, mode["family"])
    return (mode["harmonic"], "doublet")


def family_gs(row):
    """Matching key of a gearsweep ring-modes row."""
    if row["order"] == 0:
        return (0, "torsional" if row["type"] == "unclassified" else "radial-axial")
    return (row["order"], "doublet")


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("ccx_json")
    ap.add_argument("ring_json")
    ap.add_argument("--below-hz", type=float, default=3000.0)
    ap.add_argument("--freq-tol", type=float, default=0.015)
    ap.add_argument("--disp-tol", type=float, default=0.05)
    a = ap.parse_args()
    ccx = json.load(open(a.ccx_json))["modes"]
    ring = json.load(open(a.ring_json))
    gs = ring["modes"]
    circle = ring.get("mesh_circle_radius_mm")
    lever = ring["pitch_radius_mm"] / circle if circle else 1.0
    ccx = [m for m in ccx if m["freq_hz"] >= 1.0]
    top = max((m["freq_hz"] for m in ccx), default=0.0)
    if math.isfinite(a.below_hz) and top < a.below_hz:
        sys.exit(f"compare: CalculiX's modes stop below {a.below_hz} Hz; compute more")
    groups = {}
    for r in sorted(gs, key=lambda r: r["frequency_hz"]):
        groups.setdefault(family_gs(r), []).append(r)
    used = {}
    failed = 0
    checked = 0
    for m in sorted(ccx, key=lambda m: m["freq_hz"]):
        if m["freq_hz"] >= a.below_hz:
            continue
        key = family_ccx(m)
        k = used.get(key, 0)
        used[key] = k + 1
        rows = groups.get(key, [])
        if k >= len(rows):
            print(f"FAIL ccx mode {m['mode']} {m['freq_hz']:.2f} Hz m={key[0]} {key[1]}: "
                  "no gearsweep mode of that harmonic and family")
            failed += 1
            continue
        r = rows[k]
        df = r["frequency_hz"] / m["freq_hz"] - 1.0
        s = 1.0 / math.sqrt(r["modal_mass_kg"])
        ours = (abs(r["radial"]) * s, abs(r["tangential"]) * s)
        ref = list(m["mesh_circle"])
        if key == (0, "torsional"):
            ref[1] *= lever
        scale = math.sqrt(sum(x * x for x in ref)) or 1.0
        dd = math.hypot(ours[0] - ref[0], ours[1] - ref[1]) / scale
        ok = abs(df) <= a.freq_tol and dd <= a.disp_tol
        checked += 1
        failed += 0 if ok else 1
        print(f"{'ok  ' if ok else 'FAIL'} m={key[0]} {key[1]:<12} ccx {m['freq_hz']:9.2f} Hz  "
              f"gearsweep {r['frequency_hz']:9.2f} Hz  df {100 * df:+6.2f} %  "
              f"mesh-circle |u_r|,|u_t| ccx {ref[0]:.4e},{ref[1]:.4e} "
              f"gearsweep {ours[0]:.4e},{ours[1]:.4e}  d {100 * dd:5.2f} %")
    print(f"compare: {checked} modes below {a.below_hz} Hz, {failed} failed")
    sys.exit(1 if failed or checked == 0 else 0)


if __name__ == "__main__":
    main()
