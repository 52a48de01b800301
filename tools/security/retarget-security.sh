#!/bin/bash
# retarget-security.sh: the PKI of the retargeting subsystem's DDS Security (docs/SECURITY.md),
# made with OpenSSL. `retarget security ...` runs it; it also runs on its own:
#
#   retarget-security.sh init DIR [--force] [--days N] [--ca-days N] [--name NAME]
#       two CAs (identity, permissions), one identity per role (planner, executor, plant_sim,
#       operator), the governance and each role's permissions, all signed. Refuses an existing
#       DIR unless --force (and even then only a folder made by init, or an empty one).
#   retarget-security.sh add-operator DIR NAME [--days N]
#       a further operator identity, DIR/operator-NAME, with the operator's permissions.
#   retarget-security.sh permissions DIR IDENTITY [--days N] [--not-before T] [--not-after T]
#                                    [--role ROLE] [--template FILE]
#       (re)issues DIR/IDENTITY/permissions.p7s: renewal, or a document for another period.
#       T is local time, YYYY-MM-DDTHH:MM:SS (Fast DDS 2.9 reads it as local time).
#   retarget-security.sh revoke DIR IDENTITY
#       revokes IDENTITY's certificate: DIR/identity_crl.pem, which every participant then loads.
#   Common option: --templates DIR (governance.xml, permissions/<role>.xml; default: the
#   config/security/ of the installation or of the source tree).
#
# Keys are EC P-256 (ECDSA-SHA256, which Fast DDS's PKI-DH supports), written with mode 0600;
# the CAs' keys go to DIR/ca/ (mode 0700), which no process reads: keep it offline.
# Exit status (as the `retarget` CLI): 0 done, 2 usage error, 3 environment (openssl missing,
# DIR exists, a file that cannot be read or written, openssl failing).
set -euo pipefail

readonly ROLES=(planner executor plant_sim operator)
SCRIPT_DIR=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
# Templates: installed (share/retarget/security/ beside share/retarget/config/) or the source tree.
if [ -d "$SCRIPT_DIR/../config/security" ]; then
  TEMPLATES="$SCRIPT_DIR/../config/security"
else
  TEMPLATES="$SCRIPT_DIR/../../config/security"
fi

usage() {
  echo "retarget-security.sh: $*" >&2
  echo "usage: retarget-security.sh init DIR [--force] [--days N] [--ca-days N] [--name NAME]" >&2
  echo "       retarget-security.sh add-operator DIR NAME [--days N]" >&2
  echo "       retarget-security.sh permissions DIR IDENTITY [--days N] [--not-before T] [--not-after T] [--role ROLE] [--template FILE]" >&2
  echo "       retarget-security.sh revoke DIR IDENTITY" >&2
  exit 2
}
fail() {
  echo "retarget-security.sh: $*" >&2
  exit 3
}
command -v openssl >/dev/null 2>&1 || fail "openssl not found (apt-get install openssl)"

# Runs openssl quietly; on failure shows what it said and exits 3.
ossl() {
  local out
  if ! out=$(openssl "$@" 2>&1); then
    echo "$out" >&2
    fail "openssl $1 failed"
  fi
}

valid_name() { [[ "$1" =~ ^[A-Za-z0-9._-]+$ && "$1" != "." && "$1" != ".." ]]; }
valid_days() { [[ "$1" =~ ^[1-9][0-9]{0,5}$ ]]; }
valid_time() { [[ "$1" =~ ^[0-9]{4}-[0-9]{2}-[0-9]{2}T[0-9]{2}:[0-9]{2}:[0-9]{2}$ ]]; }
local_time() { date "$@" +%Y-%m-%dT%H:%M:%S; }

# The role whose permissions template an identity uses by default.
role_of() {
  case "$1" in
    planner | executor | plant_sim | operator) echo "$1" ;;
    operator-*) echo operator ;;
    *) echo "" ;;
  esac
}

# The OpenSSL configuration of the CAs (extensions; the identity CA's revocation database).
write_openssl_config() {
  cat >"$1" <<'EOF'
# OpenSSL configuration of this folder's CAs (written by retarget-security.sh).
# RETARGET_CA_DIR is set to this folder when it is used.
[ req ]
distinguished_name = req_dn
prompt = no
[ req_dn ]
CN = unused
[ v3_ca ]
basicConstraints = critical, CA:TRUE
keyUsage = critical, digitalSignature, keyCertSign, cRLSign
subjectKeyIdentifier = hash
[ v3_identity ]
basicConstraints = critical, CA:FALSE
keyUsage = critical, digitalSignature, keyAgreement
subjectKeyIdentifier = hash
authorityKeyIdentifier = keyid
[ ca ]
default_ca = identity_ca
[ identity_ca ]
dir = $ENV::RETARGET_CA_DIR
database = $dir/identity_index.txt
crlnumber = $dir/identity_crlnumber
certificate = $dir/../identity_ca.pem
private_key = $dir/identity_ca.key
new_certs_dir = $dir
default_md = sha256
default_crl_days = 365
policy = policy_any
[ policy_any ]
commonName = supplied
EOF
}

# make_ca DIR KIND NAME DAYS: DIR/ca/KIND_ca.key (0600) and DIR/KIND_ca.pem, self-signed.
make_ca() {
  local dir=$1 kind=$2 name=$3 days=$4
  (umask 077 && ossl genpkey -algorithm EC -pkeyopt ec_paramgen_curve:prime256v1 -out "$dir/ca/${kind}_ca.key")
  ossl req -config "$dir/ca/openssl.cnf" -x509 -new -key "$dir/ca/${kind}_ca.key" -sha256 -days "$days" \
    -subj "/O=retarget/OU=$name/CN=retarget $kind CA" -extensions v3_ca -out "$dir/${kind}_ca.pem"
  chmod 644 "$dir/${kind}_ca.pem"
}

# make_identity DIR IDENTITY DAYS: DIR/IDENTITY/key.pem (0600) and cert.pem signed by the identity CA.
make_identity() {
  local dir=$1 identity=$2 days=$3 name
  name=$(openssl x509 -in "$dir/identity_ca.pem" -noout -subject -nameopt multiline | sed -n 's/^ *organizationalUnitName *= *//p')
  [ -n "$name" ] || fail "cannot read the PKI name (OU) of $dir/identity_ca.pem"
  mkdir -p "$dir/$identity"
  chmod 755 "$dir/$identity"
  (umask 077 && ossl genpkey -algorithm EC -pkeyopt ec_paramgen_curve:prime256v1 -out "$dir/$identity/key.pem")
  chmod 600 "$dir/$identity/key.pem"
  ossl req -config "$dir/ca/openssl.cnf" -new -key "$dir/$identity/key.pem" \
    -subj "/O=retarget/OU=$name/CN=$identity" -out "$dir/ca/$identity.csr"
  ossl x509 -req -in "$dir/ca/$identity.csr" -CA "$dir/identity_ca.pem" -CAkey "$dir/ca/identity_ca.key" \
    -set_serial "0x$(openssl rand -hex 8)" -days "$days" -sha256 \
    -extfile "$dir/ca/openssl.cnf" -extensions v3_identity -out "$dir/$identity/cert.pem"
  rm -f "$dir/ca/$identity.csr"
  chmod 644 "$dir/$identity/cert.pem"
}

# sign DIR IN OUT: S/MIME signature by the permissions CA, clear text (as Fast DDS's examples).
sign() {
  ossl smime -sign -in "$2" -text -out "$3" -signer "$1/permissions_ca.pem" -inkey "$1/ca/permissions_ca.key"
  chmod 644 "$3"
}

# make_permissions DIR IDENTITY TEMPLATE NOT_BEFORE NOT_AFTER
make_permissions() {
  local dir=$1 identity=$2 template=$3 not_before=$4 not_after=$5 subject
  [ -r "$template" ] || fail "permissions template '$template' cannot be read"
  subject=$(openssl x509 -in "$dir/$identity/cert.pem" -noout -subject -nameopt RFC2253 | sed 's/^subject=//')
  [ -n "$subject" ] || fail "cannot read the subject of $dir/$identity/cert.pem"
  sed -e "s|@SUBJECT@|$subject|g" -e "s|@NOT_BEFORE@|$not_before|g" -e "s|@NOT_AFTER@|$not_after|g" \
    -e "s|@IDENTITY@|$identity|g" "$template" >"$dir/$identity/permissions.xml"
  chmod 644 "$dir/$identity/permissions.xml"
  sign "$dir" "$dir/$identity/permissions.xml" "$dir/$identity/permissions.p7s"
}

require_pki() {
  [ -d "$1" ] || fail "'$1' is not a folder (make one with: retarget security init $1)"
  for f in identity_ca.pem permissions_ca.pem ca/identity_ca.key ca/permissions_ca.key ca/openssl.cnf; do
    [ -r "$1/$f" ] || fail "'$1/$f' is missing: '$1' is not a folder made by 'retarget security init', or its CA keys were moved offline (bring them back for this)"
  done
}

cmd_init() {
  local dir="" force=0 days=365 ca_days=3650 name=""
  while [ $# -gt 0 ]; do
    case "$1" in
      --force) force=1 ;;
      --days) [ $# -ge 2 ] || usage "--days needs a value"; days=$2; shift ;;
      --ca-days) [ $# -ge 2 ] || usage "--ca-days needs a value"; ca_days=$2; shift ;;
      --name) [ $# -ge 2 ] || usage "--name needs a value"; name=$2; shift ;;
      --templates) [ $# -ge 2 ] || usage "--templates needs a value"; TEMPLATES=$2; shift ;;
      -*) usage "unknown option '$1'" ;;
      *) [ -z "$dir" ] || usage "one DIR only (got '$dir' and '$1')"; dir=$1 ;;
    esac
    shift
  done
  [ -n "$dir" ] || usage "init needs DIR"
  valid_days "$days" || usage "--days must be a whole number of days, 1..999999 (got '$days')"
  valid_days "$ca_days" || usage "--ca-days must be a whole number of days, 1..999999 (got '$ca_days')"
  [ -z "$name" ] || valid_name "$name" || usage "--name may hold letters, digits, '.', '_' and '-' only (got '$name')"
  [ -n "$name" ] || name="retarget-$(openssl rand -hex 4)"
  [ -r "$TEMPLATES/governance.xml" ] || fail "governance template '$TEMPLATES/governance.xml' cannot be read"
  for role in "${ROLES[@]}"; do
    [ -r "$TEMPLATES/permissions/$role.xml" ] || fail "permissions template '$TEMPLATES/permissions/$role.xml' cannot be read"
  done
  if [ -e "$dir" ] || [ -L "$dir" ]; then
    [ "$force" = 1 ] || fail "'$dir' already exists: refusing to overwrite it (pass --force to replace a folder made by 'retarget security init')"
    [ -d "$dir" ] || fail "'$dir' exists and is not a folder: refusing to replace it, even with --force"
    if [ -n "$(ls -A "$dir")" ] && ! { [ -f "$dir/identity_ca.pem" ] && [ -d "$dir/ca" ]; }; then
      fail "'$dir' is not empty and was not made by 'retarget security init': refusing to replace it, even with --force"
    fi
  fi
  local parent tmp
  parent=$(dirname "$dir")
  mkdir -p "$parent" || fail "cannot create '$parent'"
  tmp=$(mktemp -d "$parent/.retarget-security.XXXXXX") || fail "cannot write in '$parent'"
  trap 'rm -rf "$tmp"' EXIT
  chmod 755 "$tmp"
  mkdir -m 700 "$tmp/ca"
  write_openssl_config "$tmp/ca/openssl.cnf"
  : >"$tmp/ca/identity_index.txt"
  echo 01 >"$tmp/ca/identity_crlnumber"
  export RETARGET_CA_DIR="$tmp/ca"
  make_ca "$tmp" identity "$name" "$ca_days"
  make_ca "$tmp" permissions "$name" "$ca_days"
  cp "$TEMPLATES/governance.xml" "$tmp/governance.xml"
  chmod 644 "$tmp/governance.xml"
  sign "$tmp" "$tmp/governance.xml" "$tmp/governance.p7s"
  local not_before not_after
  not_before=$(local_time -d '-1 day')  # a day of margin for clocks and time zones (Fast DDS reads local time)
  not_after=$(local_time -d "+$days days")
  for role in "${ROLES[@]}"; do
    make_identity "$tmp" "$role" "$days"
    make_permissions "$tmp" "$role" "$TEMPLATES/permissions/$role.xml" "$not_before" "$not_after"
  done
  cat >"$tmp/README.txt" <<EOF
DDS Security folder of the retargeting subsystem (PKI '$name'), made by retarget security init.
Every process takes --security <this folder> and authenticates as its role's identity.
  identity_ca.pem, permissions_ca.pem   the two CA certificates (public)
  governance.xml / governance.p7s       the domain's rules; .p7s is the signed copy processes load
  <identity>/cert.pem, key.pem          identity certificate and private key (0600)
  <identity>/permissions.xml / .p7s     what the identity may publish and subscribe to
  ca/                                   the CAs' private keys: keep them offline (docs/SECURITY.md)
Permissions valid $not_before .. $not_after (local time); certificates $days days; CAs $ca_days days.
EOF
  chmod 644 "$tmp/README.txt"
  if [ -e "$dir" ]; then
    rm -rf "$dir" || fail "cannot remove the old '$dir'"
  fi
  mv "$tmp" "$dir" || fail "cannot move the new folder to '$dir'"
  trap - EXIT
  echo "retarget security init: made '$dir' (PKI '$name'): identity and permissions CAs, governance.p7s,"
  echo "  identities ${ROLES[*]} (cert.pem, key.pem 0600, permissions.p7s valid until $not_after local time)."
  echo "  Keep '$dir/ca' (the CAs' private keys) offline; the processes never read it."
}

cmd_add_operator() {
  local dir="" name="" days=365
  while [ $# -gt 0 ]; do
    case "$1" in
      --days) [ $# -ge 2 ] || usage "--days needs a value"; days=$2; shift ;;
      --templates) [ $# -ge 2 ] || usage "--templates needs a value"; TEMPLATES=$2; shift ;;
      -*) usage "unknown option '$1'" ;;
      *) if [ -z "$dir" ]; then dir=$1; elif [ -z "$name" ]; then name=$1; else usage "unexpected '$1'"; fi ;;
    esac
    shift
  done
  [ -n "$dir" ] && [ -n "$name" ] || usage "add-operator needs DIR and NAME"
  valid_name "$name" || usage "NAME may hold letters, digits, '.', '_' and '-' only (got '$name')"
  valid_days "$days" || usage "--days must be a whole number of days (got '$days')"
  require_pki "$dir"
  local identity="operator-$name"
  [ ! -e "$dir/$identity" ] || fail "'$dir/$identity' already exists (revoke it, or pick another NAME)"
  export RETARGET_CA_DIR="$dir/ca"
  make_identity "$dir" "$identity" "$days"
  make_permissions "$dir" "$identity" "$TEMPLATES/permissions/operator.xml" "$(local_time -d '-1 day')" "$(local_time -d "+$days days")"
  echo "retarget security add-operator: made '$dir/$identity' (operator permissions); use it with"
  echo "  retarget <request|echo|record> --security $dir --identity $identity"
}

cmd_permissions() {
  local dir="" identity="" days=365 not_before="" not_after="" role="" template=""
  while [ $# -gt 0 ]; do
    case "$1" in
      --days) [ $# -ge 2 ] || usage "--days needs a value"; days=$2; shift ;;
      --not-before) [ $# -ge 2 ] || usage "--not-before needs a value"; not_before=$2; shift ;;
      --not-after) [ $# -ge 2 ] || usage "--not-after needs a value"; not_after=$2; shift ;;
      --role) [ $# -ge 2 ] || usage "--role needs a value"; role=$2; shift ;;
      --template) [ $# -ge 2 ] || usage "--template needs a value"; template=$2; shift ;;
      --templates) [ $# -ge 2 ] || usage "--templates needs a value"; TEMPLATES=$2; shift ;;
      -*) usage "unknown option '$1'" ;;
      *) if [ -z "$dir" ]; then dir=$1; elif [ -z "$identity" ]; then identity=$1; else usage "unexpected '$1'"; fi ;;
    esac
    shift
  done
  [ -n "$dir" ] && [ -n "$identity" ] || usage "permissions needs DIR and IDENTITY"
  valid_name "$identity" || usage "IDENTITY may hold letters, digits, '.', '_' and '-' only (got '$identity')"
  valid_days "$days" || usage "--days must be a whole number of days (got '$days')"
  [ -z "$not_before" ] || valid_time "$not_before" || usage "--not-before must be YYYY-MM-DDTHH:MM:SS (got '$not_before')"
  [ -z "$not_after" ] || valid_time "$not_after" || usage "--not-after must be YYYY-MM-DDTHH:MM:SS (got '$not_after')"
  require_pki "$dir"
  [ -r "$dir/$identity/cert.pem" ] || fail "'$dir/$identity/cert.pem' is missing: no identity '$identity' in '$dir'"
  if [ -z "$template" ]; then
    [ -n "$role" ] || role=$(role_of "$identity")
    [ -n "$role" ] || usage "cannot tell the role of identity '$identity': pass --role planner|executor|plant_sim|operator"
    template="$TEMPLATES/permissions/$role.xml"
  fi
  [ -n "$not_before" ] || not_before=$(local_time -d '-1 day')
  [ -n "$not_after" ] || not_after=$(local_time -d "+$days days")
  make_permissions "$dir" "$identity" "$template" "$not_before" "$not_after"
  echo "retarget security permissions: issued '$dir/$identity/permissions.p7s', valid $not_before .. $not_after (local time)"
}

cmd_revoke() {
  local dir="" identity=""
  while [ $# -gt 0 ]; do
    case "$1" in
      -*) usage "unknown option '$1'" ;;
      *) if [ -z "$dir" ]; then dir=$1; elif [ -z "$identity" ]; then identity=$1; else usage "unexpected '$1'"; fi ;;
    esac
    shift
  done
  [ -n "$dir" ] && [ -n "$identity" ] || usage "revoke needs DIR and IDENTITY"
  valid_name "$identity" || usage "IDENTITY may hold letters, digits, '.', '_' and '-' only (got '$identity')"
  require_pki "$dir"
  [ -r "$dir/$identity/cert.pem" ] || fail "'$dir/$identity/cert.pem' is missing: no identity '$identity' in '$dir'"
  export RETARGET_CA_DIR="$dir/ca"
  ossl ca -config "$dir/ca/openssl.cnf" -revoke "$dir/$identity/cert.pem"
  ossl ca -config "$dir/ca/openssl.cnf" -gencrl -out "$dir/identity_crl.pem"
  chmod 644 "$dir/identity_crl.pem"
  echo "retarget security revoke: '$identity' revoked; '$dir/identity_crl.pem' updated. Copy it to every"
  echo "  host's security folder and restart the processes: a participant reads it when it starts."
}

[ $# -ge 1 ] || usage "a command is needed: init, add-operator, permissions or revoke"
command=$1
shift
case "$command" in
  init) cmd_init "$@" ;;
  add-operator) cmd_add_operator "$@" ;;
  permissions) cmd_permissions "$@" ;;
  revoke) cmd_revoke "$@" ;;
  -h | --help) usage "commands: init, add-operator, permissions, revoke" ;;
  *) usage "unknown command '$command'" ;;
esac
