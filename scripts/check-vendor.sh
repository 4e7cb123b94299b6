#!/usr/bin/env bash
# Checks that each crate in vendor/ is the registry's release with vendor/patches/ applied, in
# order (vendor/README.md), and nothing else:
# - vendor/rustdds = rustdds 0.15.1 + 3 patches: src/ after the patches, LICENSE.md and
#   README.md byte for byte, Cargo.toml less its [[example]]/[[test]] entries (the examples and
#   tests are not vendored);
# - vendor/foxglove = foxglove 0.30.3 + 3 patches: src/, build.rs, Cargo.toml and README.md byte
#   for byte, less the files only its own tests or features flapwing does not enable compile
#   (FOXGLOVE_TRIMMED below; the build proves they are not needed).
# The pristine crates come from the registry through cargo (a throw-away crate's `cargo fetch`,
# which checks each download against the index's checksum), and each .crate file must also have
# the SHA-256 pinned here.
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
REPO=$PWD
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT

RUSTDDS_VERSION=0.15.1
RUSTDDS_SHA256=42683a88b9dc025d7d45771b88d20846443b4901ec4b045ca78b8dd316ab616f
RUSTDDS_PATCHES=(keep-last-replace gap-for-lost-fragments modification-notices)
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
rustdds = "=$RUSTDDS_VERSION"
foxglove = { version = "=$FOXGLOVE_VERSION", default-features = false }
TOML
: > "$work/fetch/src/lib.rs"
(cd "$work/fetch" && cargo fetch --quiet)

# unpack NAME VERSION SHA256: the pristine crate, unpacked under $work; prints its directory.
unpack() {
  local name=$1 version=$2 sha=$3 crate
  crate=$(ls "${CARGO_HOME:-$HOME/.cargo}"/registry/cache/*/"$name-$version.crate" 2>/dev/null | head -n1)
  [ -f "$crate" ] || { echo "check-vendor: $name-$version.crate not in the cargo cache" >&2; return 1; }
  echo "$sha  $crate" | sha256sum --check --quiet - >&2 \
    || { echo "check-vendor: $crate is not the pinned $name $version (SHA-256)" >&2; return 1; }
  tar xzf "$crate" -C "$work"
  echo "$work/$name-$version"
}

# patch_all DIR NAME VERSION PATCHES...: applies vendor/patches/NAME-VERSION-P.patch in order.
patch_all() {
  local dir=$1 name=$2 version=$3 p
  shift 3
  for p in "$@"; do
    (cd "$dir" && patch --quiet --forward -p1 < "$REPO/vendor/patches/$name-$version-$p.patch") \
      || { echo "check-vendor: vendor/patches/$name-$version-$p.patch does not apply" >&2; return 1; }
  done
  find "$dir" -name '*.orig' -delete
}

# listing DIR WANT: the top level of vendor/DIR is exactly WANT.
listing() {
  local have
  have=$(cd "vendor/$1" && ls -A | tr '\n' ' ')
  [ "$have" = "$2 " ] || { echo "check-vendor: vendor/$1 holds [$have], want $2" >&2; return 1; }
}

status=0

# ---- rustdds ----------------------------------------------------------------------------------
pristine=$(unpack rustdds "$RUSTDDS_VERSION" "$RUSTDDS_SHA256")
patch_all "$pristine" rustdds "$RUSTDDS_VERSION" "${RUSTDDS_PATCHES[@]}"
# The manifest without the [[example]] and [[test]] tables (each runs to the next blank line).
strip_targets() { awk '/^\[\[(example|test)\]\]/ {skip=1} skip && /^$/ {skip=0; next} !skip' "$1"; }
listing rustdds "Cargo.toml LICENSE.md README.md src" || status=1
diff -r "$pristine/src" vendor/rustdds/src || status=1
for f in LICENSE.md README.md; do cmp "$pristine/$f" "vendor/rustdds/$f" || status=1; done
diff <(strip_targets "$pristine/Cargo.toml") vendor/rustdds/Cargo.toml || status=1
[ "$status" -eq 0 ] \
  || { echo "check-vendor: vendor/rustdds differs from rustdds $RUSTDDS_VERSION + vendor/patches (above)" >&2; exit 1; }

# ---- foxglove ---------------------------------------------------------------------------------
pristine=$(unpack foxglove "$FOXGLOVE_VERSION" "$FOXGLOVE_SHA256")
patch_all "$pristine" foxglove "$FOXGLOVE_VERSION" "${FOXGLOVE_PATCHES[@]}"
for t in "${FOXGLOVE_TRIMMED[@]}"; do
  [ -e "$pristine/src/$t" ] || { echo "check-vendor: trimmed src/$t is not in foxglove $FOXGLOVE_VERSION" >&2; status=1; }
  rm -rf "${pristine:?}/src/$t"
done
# Git keeps no empty directory (context/subscriptions and messages_wkt held only those).
find "$pristine/src" -type d -empty -delete
listing foxglove "Cargo.toml README.md build.rs src" || status=1
diff -r "$pristine/src" vendor/foxglove/src || status=1
for f in Cargo.toml README.md build.rs; do cmp "$pristine/$f" "vendor/foxglove/$f" || status=1; done
[ "$status" -eq 0 ] \
  || { echo "check-vendor: vendor/foxglove differs from foxglove $FOXGLOVE_VERSION + vendor/patches, trimmed (above)" >&2; exit 1; }

echo "check-vendor: vendor/rustdds = rustdds $RUSTDDS_VERSION + ${#RUSTDDS_PATCHES[@]} patches;" \
  "vendor/foxglove = foxglove $FOXGLOVE_VERSION + ${#FOXGLOVE_PATCHES[@]} patches, ${#FOXGLOVE_TRIMMED[@]} test/feature paths trimmed"
