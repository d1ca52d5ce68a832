#!/usr/bin/env bash
# The walking report in a real browser: `seawalk demo --quick` writes
# report.html and the animations; headless Chromium (Debian's `chromium`,
# installed by .ci/run) loads each with no console output at all (our pages
# log nothing, so any line is an error), the animations' scripts ran, and a
# screenshot of the report shows the plots and the walking robot (both legs
# in their two colours, the terrain and the see-saw plank).
# Without chromium the check says so and is skipped (visibly, never passed).
set -euo pipefail
cd "$(dirname "$0")/../.."
PY="${SEAWALK_PYTHON:-python3}"
CHROME="$(command -v chromium || command -v chromium-browser || true)"
if [ -z "$CHROME" ]; then
  echo "SKIPPED: the browser check needs chromium (Debian package 'chromium'; .ci/run installs it)" >&2
  echo "== browser check SKIPPED (no chromium)"
  exit 0
fi
tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT
run_chrome() { # url screenshot log [extra args]
  local url="$1" shot="$2" log="$3"
  shift 3
  timeout 120 "$CHROME" --headless --no-sandbox --disable-gpu --hide-scrollbars \
    --enable-logging=stderr --v=0 --virtual-time-budget=4000 \
    --screenshot="$shot" "$@" "$url" 2>"$log" >/dev/null || true
}
# The console watch can fail: a page that throws must be caught.
printf '<!DOCTYPE html><html><body><script>throw new Error("selftest")</script></body></html>' >"$tmp/bad.html"
run_chrome "file://$tmp/bad.html" "$tmp/bad.png" "$tmp/bad.log" --window-size=400,300
grep -q 'CONSOLE.*selftest' "$tmp/bad.log" || { echo "browser check: chromium's console is not visible" >&2; exit 1; }

cargo run --quiet --bin seawalk -- demo --quick --quiet --out "$tmp/demo" --cache "$tmp/cache" >"$tmp/demo.txt"
status=0
for page in report.html walk/flat/animation.html walk/seesaw/animation.html; do
  f="$tmp/demo/$page"
  [ -f "$f" ] || { echo "browser check: $page was not written" >&2; exit 1; }
  name="$(echo "$page" | tr / _)"
  run_chrome "file://$f" "$tmp/$name.png" "$tmp/$name.log" --window-size=1100,2600
  if grep -E 'CONSOLE|Uncaught' "$tmp/$name.log" >&2; then
    echo "browser check: $page logged to the console (above)" >&2
    status=1
  fi
  if [ "$page" != report.html ]; then
    # The animation's script ran: the time label is set, the legs have points.
    timeout 120 "$CHROME" --headless --no-sandbox --disable-gpu --virtual-time-budget=2000 \
      --dump-dom "file://$f" 2>/dev/null >"$tmp/$name.dom" || true
    grep -q 't = [0-9]' "$tmp/$name.dom" && grep -q 'stroke="#c62828"[^>]*points="[0-9]' "$tmp/$name.dom" || {
      echo "browser check: $page did not draw (script did not run)" >&2
      status=1
    }
  fi
done
"$PY" scripts/checks/screenshot_colours.py "$tmp/report.html.png" "$tmp/walk_seesaw_animation.html.png" || status=1
if [ -n "${SEAWALK_BROWSER_SHOTS:-}" ]; then
  mkdir -p "$SEAWALK_BROWSER_SHOTS" && cp "$tmp"/*.png "$SEAWALK_BROWSER_SHOTS"/
fi
[ "$status" = 0 ] && echo "== browser check passed (report and animations load with no console output; robot, terrain, see-saw and plots drawn)"
exit "$status"
