#!/usr/bin/env bash
# Creates the DDS Security credentials of a skysep deployment in DIR: a certificate authority
# (EC prime256v1), one X.509 identity per role (learner, replay, actor, monitor), and the signed
# governance and permissions documents. skysep runs it itself for every run with
# transport.security: on (DIR = <run dir>/security, the run's own CA); a lab runs it once for a
# CA shared by its machines (see docs/security.md).
#
#   make-credentials.sh DIR [--domain ID|any] [--partition RUN_ID|'*'] [--days N] [--protection KIND]
#
# --domain: the DDS domain the permissions allow (default any: 0-230). --partition: the run ids
# (DDS partitions) they allow, a pattern ('*' = every run; default '*'). KIND: none, sign or
# encrypt, for RTPS messages (default sign). Existing complete credentials are kept (exit 0).
set -euo pipefail

usage() { sed -n '2,14p' "$0" | sed 's/^# \{0,1\}//'; exit 2; }
[ $# -ge 1 ] || usage
dir=$1; shift
domain=any partition='*' days=3650 protection=sign
while [ $# -gt 0 ]; do
  case $1 in
    --domain) domain=${2:?--domain needs a value}; shift 2 ;;
    --partition) partition=${2:?--partition needs a value}; shift 2 ;;
    --days) days=${2:?--days needs a value}; shift 2 ;;
    --protection) protection=${2:?--protection needs a value}; shift 2 ;;
    -h|--help) usage ;;
    *) echo "make-credentials: unknown argument '$1'" >&2; usage ;;
  esac
done
case $protection in none) kind=NONE ;; sign) kind=SIGN ;; encrypt) kind=ENCRYPT ;;
  *) echo "make-credentials: --protection '$protection': must be none, sign or encrypt" >&2; exit 2 ;;
esac
if [ "$domain" = any ]; then
  domains='<id_range><min>0</min><max>230</max></id_range>'
elif [[ $domain =~ ^[0-9]+$ ]] && [ "$domain" -le 230 ]; then
  domains="<id>$domain</id>"
else
  echo "make-credentials: --domain '$domain': must be 0-230 or any" >&2; exit 2
fi
if ! [[ $partition =~ ^[A-Za-z0-9_*-]{1,64}$ ]]; then
  echo "make-credentials: --partition '$partition': must be a run id or a pattern of letters, digits, '-', '_', '*'" >&2
  exit 2
fi
command -v openssl > /dev/null || { echo "make-credentials: openssl is not installed (apt-get install openssl)" >&2; exit 1; }

[ -f "$dir/complete" ] && exit 0
umask 077
mkdir -p "$dir"
dir=$(cd "$dir" && pwd)  # absolute: the files are made in a temporary directory below it
tmp=$(mktemp -d "$dir/.new.XXXXXX")
trap 'rm -rf "$tmp"' EXIT
cd "$tmp"

quiet() { "$@" > /dev/null 2> openssl.log || { cat openssl.log >&2; exit 1; }; }
quiet openssl ecparam -name prime256v1 -genkey -noout -out ca.key
quiet openssl req -x509 -new -key ca.key -sha256 -days "$days" -subj "/O=skysep/CN=skysep CA" -out ca.pem
roles=(learner replay actor monitor)
for r in "${roles[@]}"; do
  quiet openssl ecparam -name prime256v1 -genkey -noout -out "$r.key"
  quiet openssl req -new -key "$r.key" -sha256 -subj "/O=skysep/CN=$r" -out "$r.csr"
  quiet openssl x509 -req -in "$r.csr" -CA ca.pem -CAkey ca.key -CAcreateserial -sha256 \
    -days "$days" -out "$r.pem"
  rm "$r.csr"
done

cat > governance.xml <<XML
<?xml version="1.0" encoding="UTF-8"?>
<dds xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance"
     xsi:noNamespaceSchemaLocation="http://www.omg.org/spec/DDS-SECURITY/20170901/omg_shared_ca_governance.xsd">
  <domain_access_rules>
    <domain_rule>
      <domains>$domains</domains>
      <allow_unauthenticated_participants>false</allow_unauthenticated_participants>
      <enable_join_access_control>true</enable_join_access_control>
      <discovery_protection_kind>NONE</discovery_protection_kind>
      <liveliness_protection_kind>NONE</liveliness_protection_kind>
      <rtps_protection_kind>$kind</rtps_protection_kind>
      <topic_access_rules>
        <topic_rule>
          <topic_expression>*</topic_expression>
          <enable_discovery_protection>false</enable_discovery_protection>
          <enable_liveliness_protection>false</enable_liveliness_protection>
          <enable_read_access_control>true</enable_read_access_control>
          <enable_write_access_control>true</enable_write_access_control>
          <metadata_protection_kind>NONE</metadata_protection_kind>
          <data_protection_kind>NONE</data_protection_kind>
        </topic_rule>
      </topic_access_rules>
    </domain_rule>
  </domain_access_rules>
</dds>
XML

# What each role may publish and subscribe to (the run graph, runtime/graph.h).
topics() { local t; for t in "$@"; do printf '<topic>skysep/%s</topic>' "$t"; done; }
rule() {  # rule publish|subscribe TOPIC...
  local what=$1; shift
  printf '        <%s><topics>%s</topics><partitions><partition>%s</partition></partitions></%s>\n' \
    "$what" "$(topics "$@")" "$partition" "$what"
}
grant() {  # grant ROLE "PUBLISHED" "SUBSCRIBED"
  cat <<XML
    <grant name="$1">
      <subject_name>CN=$1,O=skysep</subject_name>
      <validity><not_before>2020-01-01T00:00:00</not_before><not_after>2120-01-01T00:00:00</not_after></validity>
      <allow_rule>
        <domains>$domains</domains>
$( [ -n "$2" ] && rule publish $2 )
$( [ -n "$3" ] && rule subscribe $3 )
      </allow_rule>
      <default>DENY</default>
    </grant>
XML
}
{
  echo '<?xml version="1.0" encoding="UTF-8"?>'
  echo '<dds xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="http://www.omg.org/spec/DDS-SECURITY/20170901/omg_shared_ca_permissions.xsd">'
  echo '  <permissions>'
  # The run graph's edges (runtime/graph.h), as `skysep topics --as grants` prints them;
  # tests/runtime/graph_test.cc fails when they differ.
  grant learner "weights batch_requests control status/learner learner_store learner_store/reply" "episodes batches batches/* control status/replay status/actor learner_store learner_store/reply"
  grant replay "batches batches/* permit status/replay" "steps batch_requests control"
  grant actor "steps episodes status/actor trajectories" "weights control permit"
  grant monitor "" "episodes control status/replay status/learner status/actor trajectories"
  echo '  </permissions>'
  echo '</dds>'
} > permissions.xml
quiet openssl smime -sign -in governance.xml -text -out governance.p7s -signer ca.pem -inkey ca.key
quiet openssl smime -sign -in permissions.xml -text -out permissions.p7s -signer ca.pem -inkey ca.key
rm -f openssl.log ca.srl
# Each file moves into place; `complete` last, so a reader never sees half a set.
for f in *; do mv -f "$f" "$dir/$f"; done
date -u +%FT%TZ > "$dir/complete"
