#!/usr/bin/env bash
# Makes a DDS-Security keystore for blfnav with openssl (docs/security.md), in SROS2's layout:
#
#   KEYSTORE/public/ca.cert.pem              the CA (identity CA = permissions CA)
#   KEYSTORE/private/ca.key.pem              its key: keep it off the vehicle
#   KEYSTORE/enclaves/governance.{xml,p7s}   one governance for the domain, signed
#   KEYSTORE/enclaves/<name>/                one per service and tool:
#       cert.pem key.pem identity_ca.cert.pem permissions_ca.cert.pem
#       governance.p7s permissions.xml permissions.p7s
#
# Usage: deploy/keystore.sh KEYSTORE [--force] [--tools] [--protection TOPIC=KIND ...]
#   --force          replace an existing keystore, once the new one is complete
#   --tools          also enclaves for blf_rec (replay: writes every topic) and blf_bus_latency
#                    (bench): for a bench keystore, never a vehicle's
#   --protection     the data protection of one topic, NONE, SIGN or ENCRYPT
#                    (the defaults are in deploy/security_policy.py)
# The launcher selects an enclave per service: deploy/launch.sh --secure KEYSTORE. Move
# private/ off the vehicle once the keystore is made: who reads the CA key can mint identities.
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)

usage() { sed -n '2,20p' "$0" | sed 's/^# \{0,1\}//' >&2; exit 2; }
[ $# -ge 1 ] || usage
store=$1
shift
force=0
policy_args=()
while [ $# -gt 0 ]; do
  case $1 in
    --force) force=1 ;;
    --tools) policy_args+=(--tools) ;;
    --protection) [ $# -ge 2 ] || usage; policy_args+=(--protection "$2"); shift ;;
    -h | --help) usage ;;
    *) echo "keystore: unknown option $1" >&2; usage ;;
  esac
  shift
done
command -v openssl >/dev/null || { echo "keystore: openssl not found (deploy/setup.sh installs it)" >&2; exit 2; }
if [ -e "$store" ] && [ $force -eq 0 ]; then
  echo "keystore: $store exists; pass --force to replace it" >&2
  exit 2
fi

# Everything is made in a temporary folder next to the keystore and renamed at the end: an
# interrupted run leaves no half keystore behind.
parent=$(dirname -- "$store")
mkdir -p -- "$parent"
# The traps come before the folder: a TERM that killed bash during `work=$(mktemp -d ...)` left
# mktemp to make a folder nobody removed (seen: a SIGTERM 17-27 ms into a run). A plain
# assignment runs no child, and bash runs a trap only after its foreground child (mkdir) ends.
work="$parent/.keystore.$$.$RANDOM"
trap '[ -z "$work" ] || rm -rf -- "$work"' EXIT
trap 'exit 143' TERM HUP  # through the EXIT trap, which bash skips when a signal kills it
trap 'exit 130' INT
umask 077
if ! mkdir -- "$work"; then
  work=""  # not ours to remove
  echo "keystore: cannot make a temporary folder in $parent" >&2
  exit 1
fi
mkdir -p "$work/public" "$work/private" "$work/enclaves" "$work/policy"

quiet() { "$@" 2>"$work/openssl.err" || { cat "$work/openssl.err" >&2; exit 1; }; }
sign() {  # S/MIME with the CA, as DDS-Security wants its governance and permissions
  quiet openssl smime -sign -in "$1" -text -out "$2" -signer "$work/public/ca.cert.pem" \
    -inkey "$work/private/ca.key.pem"
}

# ECDSA P-256 keys: both vendors' builtin PKI-DH support them, and they sign faster than RSA.
quiet openssl req -x509 -newkey ec -pkeyopt ec_paramgen_curve:prime256v1 -nodes -sha256 \
  -days 3650 -subj "/O=blfnav/CN=blfnav CA" -keyout "$work/private/ca.key.pem" \
  -out "$work/public/ca.cert.pem"

python3 "$here/security_policy.py" "$work/policy" "${policy_args[@]}"
cp "$work/policy/governance.xml" "$work/enclaves/governance.xml"
sign "$work/enclaves/governance.xml" "$work/enclaves/governance.p7s"

enclaves=$(python3 "$here/security_policy.py" --list "$work/policy" "${policy_args[@]}")
serial=1
for name in $enclaves; do
  d="$work/enclaves/$name"
  mkdir -p "$d"
  quiet openssl req -new -newkey ec -pkeyopt ec_paramgen_curve:prime256v1 -nodes -sha256 \
    -subj "/O=blfnav/CN=$name" -keyout "$d/key.pem" -out "$d/cert.csr"
  serial=$((serial + 1))
  quiet openssl x509 -req -in "$d/cert.csr" -CA "$work/public/ca.cert.pem" \
    -CAkey "$work/private/ca.key.pem" -set_serial "$serial" -days 3650 -sha256 -out "$d/cert.pem"
  rm "$d/cert.csr"
  cp "$work/public/ca.cert.pem" "$d/identity_ca.cert.pem"
  cp "$work/public/ca.cert.pem" "$d/permissions_ca.cert.pem"
  cp "$work/enclaves/governance.p7s" "$d/governance.p7s"
  cp "$work/policy/$name.permissions.xml" "$d/permissions.xml"
  sign "$d/permissions.xml" "$d/permissions.p7s"
done
rm -rf "$work/policy" "$work/openssl.err"
chmod 755 "$work" "$work/public" "$work/enclaves"
# Only now is an old keystore replaced (--force): a failure above leaves it as it was.
[ -e "$store" ] && rm -rf -- "$store"
mv -- "$work" "$store"
trap - EXIT
echo "keystore: $store: a CA and $(echo $enclaves | wc -w) enclaves ($enclaves)"
