#!/usr/bin/env bash
# Render a spair JSON report with its SVG plot as one HTML page and screenshot it
# in headless Chromium (Debian's package). Skips with a message if Chromium cannot
# be installed (no apt, not root).
set -euo pipefail
cd "$(dirname "$0")/.."
OUT=${CI_OUT:-target/ci-eval}/report-page
rm -rf "$OUT" && mkdir -p "$OUT"
SPAIR=target/debug/spair
echo
echo "== Report page: spair monitor eval JSON + monitor plot -> HTML -> headless Chromium screenshot =="
for i in 0 1 2 3; do head -301 demos/synthetic/synth-0$i.csv > "$OUT/run-$i.csv"; done
$SPAIR monitor train "$OUT"/run-{0,1,2}.csv --columns y0,y1,y2 --iterations 30 --seed 0 --out "$OUT/monitor.model" >/dev/null
$SPAIR monitor eval --model "$OUT/monitor.model" "$OUT/run-3.csv" --columns y0,y1,y2 --out "$OUT/eval.json" >/dev/null
$SPAIR monitor plot --model "$OUT/monitor.model" --nominal "$OUT/run-3.csv" --columns y0,y1,y2 --out "$OUT/monitor.svg" >/dev/null
$SPAIR report render "$OUT/eval.json" --out "$OUT/report.html"
if grep -Eq '<script|src="http|href="http' "$OUT/report.html"; then
  echo "report.html is not self-contained"; exit 1
fi
CHROME=$(command -v chromium || command -v chromium-browser || true)
if [ -z "$CHROME" ] && command -v apt-get >/dev/null && [ "$(id -u)" = 0 ]; then
  (apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq chromium >/dev/null) || true
  CHROME=$(command -v chromium || true)
fi
if [ -z "$CHROME" ]; then
  echo "report page: Chromium not available (no apt or not root); screenshot skipped"
  exit 0
fi
"$CHROME" --headless --no-sandbox --disable-gpu --disable-background-networking \
  --disable-component-update --disable-sync --no-first-run --user-data-dir="$(mktemp -d)" \
  --screenshot="$OUT/report.png" --window-size=1200,1600 "file://$(realpath "$OUT/report.html")" 2>/dev/null
SIZE=$(stat -c %s "$OUT/report.png")
echo "report page: $OUT/report.html rendered by $("$CHROME" --version 2>/dev/null | head -1) -> report.png ($SIZE bytes)"
[ "$SIZE" -gt 20000 ] || { echo "screenshot too small: the page did not render"; exit 1; }
