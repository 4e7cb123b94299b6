#!/usr/bin/env bash
# Checks Cargo.toml's `rust-version` against the locked dependencies: it must be the highest
# `rust-version` any of them declares (a lower one is a promise the lock file breaks). Our own
# code is held to it by clippy's `incompatible_msrv` lint (std APIs newer than rust-version).
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
cargo metadata --format-version 1 --locked | python3 -c '
import json, sys
meta = json.load(sys.stdin)
def key(v): return tuple((list(map(int, v.split("."))) + [0, 0])[:3])
ours = next(p for p in meta["packages"] if p["source"] is None and p["name"] == "flapwing")
deps = [(key(p["rust_version"]), p["rust_version"], p["name"], p["version"])
        for p in meta["packages"] if p["source"] is not None and p.get("rust_version")]
need = max(deps)
declared = ours.get("rust_version")
if declared is None or key(declared) != need[0]:
    sys.exit(f"check-msrv: Cargo.toml says rust-version {declared}; the locked {need[2]} "
             f"{need[3]} needs {need[1]} (the highest in Cargo.lock)")
print(f"check-msrv: rust-version {declared} = the highest of the lock file ({need[2]} {need[3]})")
'
