#!/usr/bin/env bash
# The report as a reader sees it: `gearsweep report` on a dataset, its index.html opened in
# Debian's headless Chromium (.ci/browser/check.py: every image loads, no resource fails, no
# console error, a screenshot of the page), then the same check on a copy with one figure
# removed, which must fail (the check can fail).
#
#   bash .ci/browser/run.sh GEARSWEEP_EXE DATASET WORK_DIR
#
# Installs Debian's chromium (and the DejaVu fonts for the page's text) when chromium is
# missing: apt-get update once, then the install. Budget: about a minute of install, seconds
# of checks.
set -euo pipefail
exe=$1
data=$2
work=$3
here="$(cd "$(dirname "$0")" && pwd)"
mkdir -p "$work"

if ! command -v chromium >/dev/null; then
    echo "browser: installing chromium"
    apt-get update -o Dpkg::Use-Pty=0 </dev/null >/dev/null
    DEBIAN_FRONTEND=noninteractive apt-get install -y --no-install-recommends \
        -o Dpkg::Use-Pty=0 chromium fonts-dejavu-core </dev/null >/dev/null
fi
chromium --version 2>/dev/null | head -n 1

start=$(date +%s%N)
"$exe" report "$data" -o "$work/report" >/dev/null
echo "browser: report written in $(( ($(date +%s%N) - start) / 1000000 )) ms"
python3 "$here/check.py" "$work/report/index.html" "$work/report-screenshot.png"

cp -r "$work/report" "$work/broken"
first=$(grep -o 'img src="[^"]*"' "$work/broken/index.html" | head -n 1 | cut -d'"' -f2)
rm "$work/broken/$first"
python3 "$here/check.py" "$work/broken/index.html" "$work/broken-screenshot.png" --expect-failure
