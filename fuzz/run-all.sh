#!/usr/bin/env bash
# Runs every fuzz target for SECS seconds (default 60) with cargo fuzz
# (libFuzzer) on the stable toolchain, and prints each corpus size and the
# crashes found (files under artifacts/). Usage: fuzz/run-all.sh [SECS]
set -uo pipefail
cd "$(dirname "$0")"
secs="${1:-60}"
export RUSTC_BOOTSTRAP=1
if ! build_log=$(cargo fuzz build -O 2>&1); then
    printf '%s\n' "$build_log" | tail -20 >&2
    echo "error: cargo fuzz build failed" >&2
    exit 1
fi
status=0
for t in model_file checkpoint csv_dataset manifest world_clauses text_parsers cond recorder urdf; do
    mkdir -p "corpus/$t" "artifacts/$t"
    log=$(cargo fuzz run -O "$t" "corpus/$t" -- -max_total_time="$secs" -rss_limit_mb=2048 2>&1)
    rc=$?
    runs=$(printf '%s\n' "$log" | grep -Eo '^#[0-9]+' | tail -1 | tr -d '#')
    corpus=$(ls "corpus/$t" | wc -l)
    crashes=$(ls "artifacts/$t" 2>/dev/null | wc -l)
    echo "$t: ${secs}s, ${runs:-0} runs, corpus $corpus inputs, crashes $crashes (exit $rc)"
    [ "$rc" -eq 0 ] && [ "$crashes" -eq 0 ] || status=1
done
exit $status
