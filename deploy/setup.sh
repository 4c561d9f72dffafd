#!/usr/bin/env bash
# Installs every build and test dependency from Debian's packages. Idempotent:
# packages already present are skipped by apt-get, and a second run changes nothing.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)

packages=(
  build-essential cmake ninja-build ccache pkg-config clang-format
  libeigen3-dev libspdlog-dev libfmt-dev libyaml-cpp-dev libcli11-dev nlohmann-json3-dev
  libgtest-dev libgmock-dev libbenchmark-dev
  libfastrtps-dev libfastcdr-dev fastddsgen cyclonedds-dev cyclonedds-tools
  libzstd-dev clang libclang-rt-14-dev
  python3 python3-numpy python3-matplotlib python3-yaml docker-compose
  iproute2 iptables libnetfilter-queue-dev openssl iceoryx fastdds-tools
  libwebsocketpp-dev libboost-dev chromium
)
# iproute2, iptables and libnetfilter-queue-dev: the packet-level fault tests (tests/netns: network
# namespaces, an NFQUEUE rule, tests/netns/nfq_delay.cpp); they run as root. openssl: the
# DDS-Security keystore (deploy/keystore.sh). iceoryx: iox-roudi, for Cyclone DDS on shared memory
# (deploy/launch.sh --transport shm). fastdds-tools: fast-discovery-server (deploy/launch.sh
# --discovery-server). libwebsocketpp-dev and libboost-dev (its Asio): blf_bridge's
# WebSocket server; chromium: the live page's headless test (docs/bridge.md).
# Node.js + npm for tests/mcap_check (the recordings checked with Foxglove's own JS readers).
# Debian's nodejs (18) and npm only when there is no `node` (or no `npm`) at all: on the
# development machine node 20 and its bundled npm come from NodeSource's `nodejs` package, which
# provides and conflicts with `npm`, so installing Debian's npm would remove it.
command -v node >/dev/null 2>&1 || packages+=(nodejs)
command -v npm >/dev/null 2>&1 || packages+=(npm)

missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done

if [ ${#missing[@]} -eq 0 ]; then
  echo "setup: all ${#packages[@]} packages present"
else
  SUDO=""
  [ "$(id -u)" -eq 0 ] || SUDO="sudo"
  echo "setup: installing ${missing[*]}"
  $SUDO apt-get update -q
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -q --no-install-recommends "${missing[@]}"
fi

# The JS packages of tests/mcap_check, exactly as locked (npm ci), as the invoking user. Only when
# node_modules is missing or older than package-lock.json (npm ci writes
# node_modules/.package-lock.json last, so its absence also means an unfinished install).
# No install scripts: none of the locked packages needs one.
mcap_check="$root/tests/mcap_check"
if [ ! -f "$mcap_check/node_modules/.package-lock.json" ] ||
   [ "$mcap_check/package-lock.json" -nt "$mcap_check/node_modules/.package-lock.json" ]; then
  echo "setup: npm ci in tests/mcap_check"
  npm ci --prefix "$mcap_check" --ignore-scripts --no-audit --no-fund
else
  echo "setup: tests/mcap_check node_modules up to date"
fi
