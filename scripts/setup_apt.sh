#!/usr/bin/env bash
# Installs the Debian packages of scripts/apt-packages.txt that are missing. Fast (a dpkg query)
# when all are installed. Needs root (apt-get) only when something is missing.
set -euo pipefail
cd "$(dirname "$0")/.."
mapfile -t wanted < <(grep -v '^\s*\(#\|$\)' scripts/apt-packages.txt)

# (outputs are captured before matching: `cmd | grep -q` fails under pipefail when grep exits early)
installed() { [ "$(dpkg-query -W -f='${Status}' "$1" 2>/dev/null)" = "install ok installed" ]; }
candidate() { local policy; policy=$(apt-cache policy "$1" 2>/dev/null); [[ "$policy" =~ Candidate:\ [^\(] ]]; }

missing=()
for entry in "${wanted[@]}"; do
  ok=0
  IFS='|' read -ra choices <<< "$entry"
  for p in "${choices[@]}"; do installed "$p" && { ok=1; break; }; done
  [ "$ok" = 1 ] || missing+=("$entry")
done
[ "${#missing[@]}" = 0 ] && { echo "apt: all ${#wanted[@]} packages present"; exit 0; }

if [ "$(id -u)" != 0 ]; then
  echo "apt: missing packages (run 'make setup' as root): ${missing[*]}" >&2
  exit 1
fi
echo "apt: installing ${#missing[@]} missing packages"
apt-get update -qq
resolved=()
for entry in "${missing[@]}"; do
  IFS='|' read -ra choices <<< "$entry"
  pick=""
  for p in "${choices[@]}"; do
    if candidate "$p"; then pick=$p; break; fi
  done
  [ -n "$pick" ] || { echo "apt: none of '$entry' is available on this release" >&2; exit 1; }
  resolved+=("$pick")
done
DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends "${resolved[@]}"
