#!/usr/bin/env bash
# Checks that vendor/rustdds is the registry's rustdds 0.15.1 with vendor/patches/ applied, in
# order (vendor/README.md): src/ after the patches, LICENSE.md and README.md byte for byte, and
# Cargo.toml less its [[example]]/[[test]] entries (the examples and tests are not vendored).
# The pristine crate comes from the registry through cargo (a throw-away crate's `cargo fetch`).
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
REPO=$PWD
VERSION=0.15.1
PATCHES=(keep-last-replace gap-for-lost-fragments modification-notices)
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT

mkdir -p "$work/fetch/src"
cat > "$work/fetch/Cargo.toml" <<TOML
[package]
name = "flapwing-vendor-check"
version = "0.0.0"
edition = "2021"
[dependencies]
rustdds = "=$VERSION"
TOML
: > "$work/fetch/src/lib.rs"
(cd "$work/fetch" && cargo fetch --quiet)
crate=$(ls "${CARGO_HOME:-$HOME/.cargo}"/registry/cache/*/rustdds-$VERSION.crate | head -n1)
[ -f "$crate" ] || { echo "check-vendor: rustdds-$VERSION.crate not in the cargo cache" >&2; exit 1; }
tar xzf "$crate" -C "$work"
pristine="$work/rustdds-$VERSION"

for p in "${PATCHES[@]}"; do
  (cd "$pristine" && patch --quiet --forward -p1 < "$REPO/vendor/patches/rustdds-$VERSION-$p.patch") \
    || { echo "check-vendor: vendor/patches/rustdds-$VERSION-$p.patch does not apply" >&2; exit 1; }
done
find "$pristine" -name '*.orig' -delete

# The manifest without the [[example]] and [[test]] tables (each runs to the next blank line).
strip_targets() { awk '/^\[\[(example|test)\]\]/ {skip=1} skip && /^$/ {skip=0; next} !skip' "$1"; }

status=0
listing=$(cd vendor/rustdds && ls -A | tr '\n' ' ')
[ "$listing" = "Cargo.toml LICENSE.md README.md src " ] \
  || { echo "check-vendor: vendor/rustdds holds [$listing], want Cargo.toml LICENSE.md README.md src" >&2; status=1; }
diff -r "$pristine/src" vendor/rustdds/src || status=1
for f in LICENSE.md README.md; do cmp "$pristine/$f" "vendor/rustdds/$f" || status=1; done
diff <(strip_targets "$pristine/Cargo.toml") vendor/rustdds/Cargo.toml || status=1
if [ "$status" -ne 0 ]; then
  echo "check-vendor: vendor/rustdds differs from rustdds $VERSION + vendor/patches (above)" >&2
  exit 1
fi
echo "check-vendor: vendor/rustdds = rustdds $VERSION + ${#PATCHES[@]} patches"
