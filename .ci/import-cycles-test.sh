#!/usr/bin/env bash
# The import-circle check can fail: a crate whose a.rs and b.rs import each
# other is reported (exit 1, the circle named); the same crate with b.rs
# importing nothing, and a lib.rs re-exporting both, passes.
set -euo pipefail
check="$(cd "$(dirname "$0")" && pwd)/import-cycles.py"
dir=$(mktemp -d)
trap 'rm -rf "$dir"' EXIT
mkdir -p "$dir/demo/src"
printf '[package]\nname = "demo"\n' >"$dir/demo/Cargo.toml"
printf 'mod a;\nmod b;\npub use a::A;\npub use b::B;\n' >"$dir/demo/src/lib.rs"
printf 'use crate::b::B;\npub struct A(pub B);\n' >"$dir/demo/src/a.rs"
printf 'pub struct B;\nimpl B { pub fn a(&self) -> crate::a::A { todo!() } }\n' >"$dir/demo/src/b.rs"
if out=$(python3 "$check" "$dir"); then
    echo "error: import-cycles.py passed a crate with a circle: $out" >&2
    exit 1
fi
grep -q "demo: a.rs -> b.rs -> a.rs\|demo: b.rs -> a.rs -> b.rs" <<<"$out" || {
    echo "error: the circle is not named: $out" >&2
    exit 1
}
printf 'pub struct B;\n// crate::a::A in a comment is no import\n' >"$dir/demo/src/b.rs"
python3 "$check" "$dir" >/dev/null || {
    echo "error: import-cycles.py refused a crate without a circle" >&2
    exit 1
}
echo "import-cycles-test: a circle is found and named, a crate without one passes"
