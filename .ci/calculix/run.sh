#!/usr/bin/env bash
# CalculiX beside the built-in ring FE on one coarse L-ring (docs/RING.md, "CalculiX beside the
# built-in FE"), then the import of that run's .frd through ring.source = "calculix".
#
#   bash .ci/calculix/run.sh GEARSWEEP_EXE WORK_DIR
#
# Installs Debian's calculix-ccx and gmsh when ccx or gmsh is missing (apt-get update once, then
# the install). Budget: about a minute and a half of install and half a minute of gmsh + ccx.
set -euo pipefail
exe=$1
work=$2
here="$(cd "$(dirname "$0")" && pwd)"
root="$(cd "$here/../.." && pwd)"
mkdir -p "$work"

if ! command -v ccx >/dev/null || ! command -v gmsh >/dev/null; then
    echo "calculix: installing calculix-ccx and gmsh"
    apt-get update -o Dpkg::Use-Pty=0 </dev/null >/dev/null
    DEBIAN_FRONTEND=noninteractive apt-get install -y --no-install-recommends \
        calculix-ccx gmsh </dev/null >/dev/null
fi

system="$root/tests/data/ci-l-ring.toml"
echo "calculix: the section and the built-in FE modes of $system"
"$exe" ring "$system" --json >"$work/builtin.json"
start=$(date +%s)
python3 "$here/ring_ccx.py" "$work/builtin.json" --work "$work/ccx" --size-mm 10 \
    --layers 24 --modes 28 --out "$work/ccx.json"
echo "calculix: gmsh + ccx took $(( $(date +%s) - start )) s"
python3 "$here/compare.py" "$work/ccx.json" "$work/builtin.json" \
    --below-hz 3000 --freq-tol 0.015 --disp-tol 0.05

echo "calculix: ring.source = \"calculix\" on that run's .frd"
sed -e "s|^source = \"structure\".*|source = \"calculix\"\nmodes_file = \"$work/ccx/ring.frd\"|" \
    "$system" >"$work/imported.toml"
grep -q '^source = "calculix"' "$work/imported.toml"
"$exe" ring "$work/imported.toml" --json >"$work/imported.json"
# The import is the same modes: frequencies to the digits the .frd holds, the mesh-circle
# amplitudes to 0.1 % (a coarse 3-D mesh splits a doublet's twins slightly, and the import
# turns each pair into exact cos/sin twins).
python3 "$here/compare.py" "$work/ccx.json" "$work/imported.json" \
    --below-hz inf --freq-tol 1e-9 --disp-tol 1e-3
