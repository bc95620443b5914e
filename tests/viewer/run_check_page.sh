#!/usr/bin/env bash
# ctest viewer.check_page: solve two coarse kicks (studies/ci-small.toml, bent and free knee),
# write their page with `motopt view` and check it in headless Chromium (check_page.mjs).
#   tests/viewer/run_check_page.sh MOTOPT WORK_DIR
set -euo pipefail
motopt=$1 work=$2
here=$(cd "$(dirname "$0")" && pwd)
rm -rf "$work" && mkdir -p "$work"
"$motopt" run "$here/../../studies/ci-small.toml" --db "$work/ci-small.sqlite" --jobs 2 >"$work/run.log" 2>&1 ||
  { cat "$work/run.log"; exit 1; }
"$motopt" view "$work/ci-small.sqlite" 1 2 --out "$work/page.html"
exec node "$here/check_page.mjs" "$work/page.html" --out-dir "$work/shots"
