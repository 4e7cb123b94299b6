#!/usr/bin/env bash
# Checks that each vendored crate is the registry's release with its vendor/patches/ applied, in
# order (vendor/README.md): src/ after the patches, LICENSE.md and README.md byte for byte, and
# Cargo.toml less its [[example]]/[[test]] entries (the examples and tests are not vendored).
# vendor/rustdds is rustdds 0.15.1; vendor/ros2-client is ros2-client 0.12.1, whose published
# crate ships no licence text, so its LICENSE.md is compared with rustdds's (the same Apache-2.0).
# vendor/foxglove is foxglove 0.30.3: src/, build.rs, Cargo.toml and README.md byte for byte,
# less the files only its own tests or features flapwing does not enable compile
# (FOXGLOVE_TRIMMED below; the build proves they are not needed), its .crate's SHA-256 pinned.
# The pristine crates come from the registry through cargo (a throw-away crate's `cargo fetch`).
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
REPO=$PWD
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT

FOXGLOVE_VERSION=0.30.3
FOXGLOVE_SHA256=f8de8979ff86a88b1a6bf783b931c42b8a52a7d1ca5f9121b9412dd7ac40cfdb
FOXGLOVE_PATCHES=(client-drops-and-websocket-v1 tcp-nodelay batched-writes)
# Under src/: the crate's tests and their snapshots, and the modules of features flapwing leaves
# off (remote access over WebRTC and its helpers, image conversion, protobuf derive, data
# loader, stream, system info, TLS). Each is declared behind #[cfg(test)] or #[cfg(feature)].
FOXGLOVE_TRIMMED=(
  tests.rs tests testutil.rs testutil snapshots
  websocket/tests.rs remote_common/service/tests.rs context/subscriptions/tests.rs
  messages_wkt/tests.rs messages_wkt/chrono messages_wkt/chrono.rs
  protocol/common/snapshots protocol/common/client/snapshots protocol/common/server/snapshots
  protocol/v1/snapshots protocol/v1/client/snapshots protocol/v1/server/snapshots
  protocol/v2/snapshots protocol/v2/server/snapshots
  remote_access.rs remote_access api_client crypto.rs draco.rs img2yuv ros1.rs ros2.rs
  protobuf.rs protobuf remote_data_loader_backend stream.rs system_info.rs
  websocket/streams/rust_tls.rs
)

mkdir -p "$work/fetch/src"
cat > "$work/fetch/Cargo.toml" <<TOML
[package]
name = "flapwing-vendor-check"
version = "0.0.0"
edition = "2021"
[dependencies]
rustdds = "=0.15.1"
ros2-client = "=0.12.1"
foxglove = { version = "=$FOXGLOVE_VERSION", default-features = false }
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

check rustdds 0.15.1 @LICENSE.md keep-last-replace gap-for-lost-fragments modification-notices poll-interrupted \
  rediscovery-and-topic-sources late-reader-gap spdp-liveness-room forget-finished-instances \
  cache-counts sedp-read-samples-released lost-participants-forgotten
check ros2-client 0.12.1 "$work/rustdds-0.15.1/LICENSE.md" descriptors-and-integers decode-with

# ---- foxglove: pinned SHA-256, trimmed, build.rs and no LICENSE.md ------------------------------
check_foxglove() {
  local dir crate p t failed=0 listing
  dir=$(pristine foxglove "$FOXGLOVE_VERSION") || { status=1; return; }
  crate=$(ls "${CARGO_HOME:-$HOME/.cargo}"/registry/cache/*/"foxglove-$FOXGLOVE_VERSION.crate" | head -n1)
  echo "$FOXGLOVE_SHA256  $crate" | sha256sum --check --quiet - \
    || { echo "check-vendor: $crate is not the pinned foxglove $FOXGLOVE_VERSION (SHA-256)" >&2; status=1; return; }
  for p in "${FOXGLOVE_PATCHES[@]}"; do
    (cd "$dir" && patch --quiet --forward -p1 < "$REPO/vendor/patches/foxglove-$FOXGLOVE_VERSION-$p.patch") \
      || { echo "check-vendor: vendor/patches/foxglove-$FOXGLOVE_VERSION-$p.patch does not apply" >&2; status=1; return; }
  done
  find "$dir" -name '*.orig' -delete
  for t in "${FOXGLOVE_TRIMMED[@]}"; do
    [ -e "$dir/src/$t" ] || { echo "check-vendor: trimmed src/$t is not in foxglove $FOXGLOVE_VERSION" >&2; failed=1; }
    rm -rf "${dir:?}/src/$t"
  done
  # Git keeps no empty directory (context/subscriptions and messages_wkt held only those).
  find "$dir/src" -type d -empty -delete
  listing=$(cd vendor/foxglove && ls -A | tr '\n' ' ')
  [ "$listing" = "Cargo.toml README.md build.rs src " ] \
    || { echo "check-vendor: vendor/foxglove holds [$listing], want Cargo.toml README.md build.rs src" >&2; failed=1; }
  diff -r "$dir/src" vendor/foxglove/src || failed=1
  for f in Cargo.toml README.md build.rs; do cmp "$dir/$f" "vendor/foxglove/$f" || failed=1; done
  if [ "$failed" -ne 0 ]; then
    echo "check-vendor: vendor/foxglove differs from foxglove $FOXGLOVE_VERSION + vendor/patches, trimmed (above)" >&2
    status=1
  else
    echo "check-vendor: vendor/foxglove = foxglove $FOXGLOVE_VERSION + ${#FOXGLOVE_PATCHES[@]} patches, ${#FOXGLOVE_TRIMMED[@]} test/feature paths trimmed"
  fi
}
check_foxglove
exit "$status"
