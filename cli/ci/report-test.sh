#!/usr/bin/env bash
# The demo's report page in a real browser: a short-budget `cnmp demo`
# writes index.html; Debian's Chromium, headless and with the network
# features off, loads it from the file system, takes a screenshot, and
# the page's own check (every <img> complete with a width) must say
# `ok N` for as many figures as the page holds; an uncaught script error
# or a reference to the network fails too.
#
#   cli/ci/report-test.sh [OUT_DIR]     (default: a temporary folder)
#
# Needs `chromium` (apt-get install chromium) or CHROMIUM=/path/to/it.
set -euo pipefail
cd "$(dirname "$0")/../.."

browser=${CHROMIUM:-$(command -v chromium || command -v chromium-browser || true)}
if [ -z "$browser" ]; then
    echo "error: no chromium on PATH (apt-get install chromium, or set CHROMIUM)" >&2
    exit 1
fi
out=${1:-$(mktemp -d)}
profile=$(mktemp -d)
trap 'rm -rf "$profile"' EXIT

# The binary of CI's test build (all features, test profile: what the
# test stage's `cargo test --workspace --all-features` built, so nothing
# new is compiled after it); a demo of 2 s per training run.
cargo build --workspace --all-features --profile test --bin cnmp --quiet
target/debug/cnmp demo --out "$out" --time-budget 2 --lasa-time-budget 2 --boxes-time-budget 30 -q >/dev/null
page="$out/index.html"
test -s "$page"

if grep -Eq '(src|href)="(https?:)?//' "$page"; then
    echo "error: $page refers to the network:" >&2
    grep -Eo '(src|href)="(https?:)?//[^"]*"' "$page" >&2
    exit 1
fi
# The thesis's Cartesian experiment is on the page: 30 s of training
# plans the box's three skills, and their Baxter joints are drawn (a
# demo that found no plan says why instead, which is a failure here).
if ! grep -q 'src="boxes_joints.png"' "$page" || ! test -s "$out/boxes_joints.png"; then
    echo "error: $page has no task-space figure (boxes_joints.png):" >&2
    grep -o 'no task-space figure[^<]*' "$page" >&2 || true
    exit 1
fi
images=$(grep -o '<img ' "$page" | wc -l)
if [ "$images" -lt 8 ]; then
    echo "error: $page has $images figures, expected 8 or more" >&2
    exit 1
fi

flags=(--headless --no-sandbox --disable-gpu --disable-background-networking
    --disable-component-update --disable-sync --no-first-run
    --user-data-dir="$profile" --enable-logging=stderr --v=0
    --virtual-time-budget=10000)
url="file://$(cd "$out" && pwd)/index.html"

"$browser" "${flags[@]}" --dump-dom "$url" >"$out/dom.html" 2>"$out/chromium.log"
status=$(grep -o 'data-figures="[^"]*"' "$out/dom.html" || true)
if [ "$status" != "data-figures=\"ok $images\"" ]; then
    echo "error: the page says ${status:-nothing (its script did not run)}; expected ok $images" >&2
    exit 1
fi
if grep -E 'Uncaught|CONSOLE.*(Error|error)' "$out/chromium.log" >&2; then
    echo "error: script errors while loading $page (above)" >&2
    exit 1
fi

"$browser" "${flags[@]}" --window-size=1400,6000 --screenshot="$out/screenshot.png" "$url" \
    >/dev/null 2>>"$out/chromium.log"
size=$(stat -c %s "$out/screenshot.png" 2>/dev/null || echo 0)
if [ "$size" -lt 50000 ]; then
    echo "error: the screenshot $out/screenshot.png is $size bytes" >&2
    exit 1
fi
echo "report page: $images figures loaded in Chromium ($("$browser" --version 2>/dev/null | head -1)); screenshot $out/screenshot.png ($size bytes)"
