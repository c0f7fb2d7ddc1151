#!/usr/bin/env bash
# Runs the tests that need an unprivileged user (named `unprivileged_*`;
# root ignores file permissions, so a build by root marks them ignored) as
# the user `nobody`, from the test binaries `cargo test --workspace` built.
# Fails when none ran. CNMP_CARGO_FEATURES (CI: --all-features) are the
# features the tests were built with. Run after the tests; as a
# user other than root it has nothing to do (cargo test ran them).
set -euo pipefail
cd "$(dirname "$0")/.."
if [ "$(id -u)" != 0 ]; then
    echo "unprivileged: not root, so cargo test ran them already"
    exit 0
fi
bins=$(cargo test --workspace ${CNMP_CARGO_FEATURES:-} --no-run --message-format=json 2>/dev/null | python3 -c 'import json, sys
for line in sys.stdin:
    m = json.loads(line)
    if m.get("reason") == "compiler-artifact" and m.get("profile", {}).get("test") and m.get("executable"):
        print(m["executable"])')
ran=0
work=$(mktemp -d)
chmod 0777 "$work"
for b in $bins; do
    # Each binary lists its tests; only those named unprivileged_ run.
    names=$(runuser -u nobody -- "$b" --list --ignored 2>/dev/null | sed -n 's/^\(.*unprivileged_[^:]*\): test$/\1/p')
    [ -n "$names" ] || continue
    for n in $names; do
        echo "unprivileged: $(basename "$b") $n (as nobody)"
        (cd "$work" && TMPDIR="$work" runuser -u nobody -- "$b" --ignored --exact "$n" --quiet)
        ran=$((ran + 1))
    done
done
rm -rf "$work"
[ "$ran" -gt 0 ] || { echo "unprivileged: no test ran" >&2; exit 1; }
echo "unprivileged: $ran passed"
