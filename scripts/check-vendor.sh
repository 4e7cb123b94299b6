#!/usr/bin/env bash
# Checks that each vendored crate is the registry's release with its vendor/patches/ applied, in
# order (vendor/README.md): src/ after the patches, LICENSE.md and README.md byte for byte, and
# Cargo.toml less its [[example]]/[[test]] entries (the examples and tests are not vendored).
# vendor/rustdds is rustdds 0.15.1; vendor/ros2-client is ros2-client 0.12.1, whose published
# crate ships no licence text, so its LICENSE.md is compared with rustdds's (the same Apache-2.0).
# The pristine crates come from the registry through cargo (a throw-away crate's `cargo fetch`).
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
REPO=$PWD
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT

mkdir -p "$work/fetch/src"
cat > "$work/fetch/Cargo.toml" <<TOML
[package]
name = "flapwing-vendor-check"
version = "0.0.0"
edition = "2021"
[dependencies]
rustdds = "=0.15.1"
ros2-client = "=0.12.1"
TOML
: > "$work/fetch/src/lib.rs"
(cd "$work/fetch" && cargo fetch --quiet)

# The manifest without the [[example]] and [[test]] tables (each runs to the next blank line).
strip_targets() { awk '/^\[\[(example|test)\]\]/ {skip=1} skip && /^$/ {skip=0; next} !skip' "$1"; }

# pristine NAME VERSION: unpacks the registry's crate into $work and prints its directory.
pristine() {
  local crate
  crate=$(ls "${CARGO_HOME:-$HOME/.cargo}"/registry/cache/*/"$1-$2.crate" 2>/dev/null | head -n1)
  [ -f "$crate" ] || { echo "check-vendor: $1-$2.crate not in the cargo cache" >&2; return 1; }
  tar xzf "$crate" -C "$work"
  echo "$work/$1-$2"
}

status=0
# check NAME VERSION LICENSE PATCH...: vendor/NAME is NAME VERSION + the patches, in order, and
# its LICENSE.md is LICENSE (a file of the pristine tree, or another's).
check() {
  local name=$1 version=$2 license=$3 p dir listing failed=0
  shift 3
  dir=$(pristine "$name" "$version") || { status=1; return; }
  for p in "$@"; do
    (cd "$dir" && patch --quiet --forward -p1 < "$REPO/vendor/patches/$name-$version-$p.patch") \
      || { echo "check-vendor: vendor/patches/$name-$version-$p.patch does not apply" >&2; status=1; return; }
  done
  find "$dir" -name '*.orig' -delete
  listing=$(cd "vendor/$name" && ls -A | tr '\n' ' ')
  [ "$listing" = "Cargo.toml LICENSE.md README.md src " ] \
    || { echo "check-vendor: vendor/$name holds [$listing], want Cargo.toml LICENSE.md README.md src" >&2; failed=1; }
  diff -r "$dir/src" "vendor/$name/src" || failed=1
  cmp "$dir/README.md" "vendor/$name/README.md" || failed=1
  cmp "${license/#@/$dir/}" "vendor/$name/LICENSE.md" || failed=1
  diff <(strip_targets "$dir/Cargo.toml") "vendor/$name/Cargo.toml" || failed=1
  if [ "$failed" -ne 0 ]; then
    echo "check-vendor: vendor/$name differs from $name $version + vendor/patches (above)" >&2
    status=1
  else
    echo "check-vendor: vendor/$name = $name $version + $# patches"
  fi
}

check rustdds 0.15.1 @LICENSE.md keep-last-replace gap-for-lost-fragments modification-notices
check ros2-client 0.12.1 "$work/rustdds-0.15.1/LICENSE.md" descriptors-and-integers
exit "$status"
