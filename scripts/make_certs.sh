#!/usr/bin/env bash
# Test certificates for crowdrl's TLS / mutual TLS and a shared token, with
# openssl (docs/reliability.md, "Who may connect"):
#   DIR/ca.pem  ca.key            a private CA (10 years)
#   DIR/learner.pem learner.key   the learner's server certificate, signed by
#                                 the CA, valid for localhost, 127.0.0.1 and
#                                 every NAME given (DNS names or IPs)
#   DIR/actor.pem  actor.key      a client certificate for actors (mTLS)
#   DIR/token                     a random shared token
# Usage: scripts/make_certs.sh DIR [NAME ...]
#   e.g. scripts/make_certs.sh certs crowdrl-learner-0.crowdrl-learner 10.0.0.5
# For real deployments use your organisation's CA; these keys are unprotected.
set -euo pipefail
if [ "$#" -lt 1 ]; then
  echo "usage: $0 DIR [NAME ...]" >&2
  exit 2
fi
dir=$1
shift
command -v openssl >/dev/null || { echo "make_certs: openssl is not installed" >&2; exit 1; }
mkdir -p "$dir"
cd "$dir"

san="DNS:localhost,IP:127.0.0.1"
for name in "$@"; do
  if [[ "$name" =~ ^[0-9.]+$ || "$name" == *:* ]]; then san="$san,IP:$name"; else san="$san,DNS:$name"; fi
done

quiet() { "$@" 2>/dev/null >/dev/null || { echo "make_certs: failed: $*" >&2; exit 1; }; }

# The CA.
quiet openssl req -x509 -newkey rsa:2048 -nodes -days 3650 -subj "/CN=crowdrl test CA" \
  -keyout ca.key -out ca.pem

# learner: server certificate with the names in subjectAltName.
quiet openssl req -newkey rsa:2048 -nodes -subj "/CN=crowdrl learner" \
  -keyout learner.key -out learner.csr
printf 'subjectAltName=%s\nextendedKeyUsage=serverAuth\n' "$san" > learner.ext
quiet openssl x509 -req -in learner.csr -CA ca.pem -CAkey ca.key -CAcreateserial -days 825 \
  -extfile learner.ext -out learner.pem

# actor: client certificate.
quiet openssl req -newkey rsa:2048 -nodes -subj "/CN=crowdrl actor" \
  -keyout actor.key -out actor.csr
printf 'extendedKeyUsage=clientAuth\n' > actor.ext
quiet openssl x509 -req -in actor.csr -CA ca.pem -CAkey ca.key -CAcreateserial -days 825 \
  -extfile actor.ext -out actor.pem

openssl rand -hex 32 > token
rm -f ./*.csr ./*.ext ca.srl
chmod 600 ./*.key token
echo "make_certs: wrote ca.pem, learner.pem/.key ($san), actor.pem/.key and token in $(pwd)"
