#!/usr/bin/env bash
# Builds tests/security/fastdds_client.cpp, the Fast DDS client of the DDS Security tests,
# against Debian's Fast DDS 2.9 (libfastrtps-dev, which has the security plugins; apt-installed
# as root if missing). Prints the binary's path; rebuilds only when the source is newer.
#
#   scripts/build-fastdds-client.sh       -> target/fastdds/flapwing-fastdds-client
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
src=tests/security/fastdds_client.cpp
out=target/fastdds/flapwing-fastdds-client
missing=()
command -v g++ >/dev/null 2>&1 || missing+=(g++)
[ -e /usr/include/fastdds/rtps/security/authentication/Authentication.h ] || missing+=(libfastrtps-dev)
if [ ${#missing[@]} -gt 0 ]; then
  [ "$(id -u)" -eq 0 ] || { echo "$0: needs ${missing[*]}: apt-get install ${missing[*]}" >&2; exit 2; }
  echo "build-fastdds-client: apt-get install ${missing[*]}" >&2
  (apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends "${missing[@]}") >&2
fi
if [ ! -x "$out" ] || [ "$src" -nt "$out" ] || [ "$0" -nt "$out" ]; then
  mkdir -p "$(dirname "$out")"
  echo "build-fastdds-client: g++ $src" >&2
  g++ -std=c++17 -O2 -Wall -Wextra -Werror -o "$out.tmp" "$src" -lfastrtps -lfastcdr
  mv "$out.tmp" "$out"
fi
echo "$out"
