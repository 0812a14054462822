#!/usr/bin/env bash
# Makes a throw-away DDS Security PKI for tests and first tries (docs/security.md):
#   make_test_pki.sh OUT_DIR [DAYS]
# with openssl: one test CA (ECDSA P-256) that is both the identity CA and the permissions CA,
# an identity for each of controller, plant, operator and monitor (subjects CN=ehlc-<name>,O=ehlc
# as security/permissions.xml names them), and governance.xml and permissions.xml signed by the
# CA (S/MIME, as Cyclone DDS reads them). OUT_DIR gets:
#   ca/ca.pem, ca/ca_key.pem      the CA and its private key (the only thing that can sign more)
#   <name>/                       everything the node with that identity needs, and nothing else:
#     identity.pem identity_key.pem identity_ca.pem permissions_ca.pem governance.p7s permissions.p7s
# Point a node at its directory with EHLC_DDS_SECURITY=OUT_DIR/<name>. The keys are unencrypted
# and the CA is made here: for tests only; a deployment's CA lives elsewhere (docs/security.md).
# Nothing it makes is committed: OUT_DIR is a temporary directory or under out/ (ignored).
set -euo pipefail

if [[ $# -lt 1 || $# -gt 2 ]]; then
  echo "usage: $0 OUT_DIR [DAYS]   (a test CA, identities and signed documents; docs/security.md)" >&2
  exit 2
fi
out=$1
days=${2:-30}
here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
command -v openssl > /dev/null || { echo "$0: openssl is not installed (Debian: apt-get install openssl)" >&2; exit 1; }
identities=(controller plant operator monitor)

umask 077  # the private keys: readable by their owner only
mkdir -p "$out/ca"
ca=$out/ca/ca.pem
ca_key=$out/ca/ca_key.pem

# P-256 keys: what Cyclone's authentication plugin takes besides RSA-2048, and quicker to make.
new_key() { openssl genpkey -algorithm EC -pkeyopt ec_paramgen_curve:P-256 -out "$1" 2> /dev/null; }

new_key "$ca_key"
openssl req -x509 -new -key "$ca_key" -sha256 -days "$days" -subj "/O=ehlc/CN=ehlc-test-ca" \
  -addext "basicConstraints=critical,CA:TRUE" -addext "keyUsage=critical,keyCertSign,cRLSign,digitalSignature" \
  -out "$ca" 2> /dev/null

# Governance and permissions are shared by every identity: signed once, by the CA itself (so its
# key usage includes digitalSignature: Cyclone verifies them as S/MIME signatures).
sign() { openssl smime -sign -text -in "$1" -out "$2" -signer "$ca" -inkey "$ca_key"; }
sign "$here/governance.xml" "$out/ca/governance.p7s"
sign "$here/permissions.xml" "$out/ca/permissions.p7s"

serial=1
for name in "${identities[@]}"; do
  dir=$out/$name
  mkdir -p "$dir"
  new_key "$dir/identity_key.pem"
  openssl req -new -key "$dir/identity_key.pem" -subj "/O=ehlc/CN=ehlc-$name" -out "$dir/identity.csr" 2> /dev/null
  serial=$((serial + 1))
  # v3 extensions of an end entity: no CA, a signing key (Cyclone's handshake signs with it).
  openssl x509 -req -in "$dir/identity.csr" -CA "$ca" -CAkey "$ca_key" -set_serial "$serial" -days "$days" -sha256 \
    -extfile <(printf 'basicConstraints=critical,CA:FALSE\nkeyUsage=critical,digitalSignature\n') \
    -out "$dir/identity.pem" 2> /dev/null
  rm "$dir/identity.csr"
  cp "$ca" "$dir/identity_ca.pem"
  cp "$ca" "$dir/permissions_ca.pem"
  cp "$out/ca/governance.p7s" "$out/ca/permissions.p7s" "$dir/"
done
echo "test PKI in $out: ca/ and ${identities[*]} (EHLC_DDS_SECURITY=$out/<name>)"
