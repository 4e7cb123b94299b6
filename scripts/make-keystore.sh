#!/usr/bin/env bash
# Writes an SROS2 keystore (the layout and file names of `ros2 security create_keystore` and
# `ros2 security create_enclave`) for the flapwing node and its clients, with openssl only:
#
#   scripts/make-keystore.sh DIR [NAMESPACE]     (NAMESPACE: the node's private one, /flapwing)
#
#   DIR/public/identity_ca.cert.pem  DIR/public/permissions_ca.cert.pem
#   DIR/private/identity_ca.key.pem  DIR/private/permissions_ca.key.pem
#   DIR/enclaves/governance.xml      DIR/enclaves/governance.p7s
#   DIR/enclaves/<enclave>/{cert.pem,key.pem,identity_ca.cert.pem,permissions_ca.cert.pem,
#                           governance.p7s,permissions.xml,permissions.p7s}
#
# The governance is strict (unauthenticated participants refused, discovery, liveliness and
# every topic's data and metadata encrypted, join and read/write access controlled: what sros2
# writes). Enclaves, with permissions in DDS topic names (rt/ topics, rq/ rr/ services):
#   /flapwing  publishes its topics, serves its services, subscribes ~/command (and ~/drive);
#   /tuner     publishes ~/command, calls the services, subscribes to everything;
#   /observer  subscribes, and publishes only what every ROS node publishes about itself
#              (ros_discovery_info, /rosout, /parameter_events: rcl refuses to create a node
#              that cannot); none of them reaches the wing, which takes parameters only
#              through its services (rq/<ns>/*), not granted here.
# As in sros2 the enclave's CA certificates and governance are relative symlinks, the keys are
# ECDSA P-256, certificates and permissions valid for ten years from now.
set -euo pipefail
[ $# -ge 1 ] && [ $# -le 2 ] || { echo "usage: $0 DIR [NAMESPACE]" >&2; exit 2; }
command -v openssl >/dev/null || { echo "$0: needs openssl" >&2; exit 2; }
dir=$1
ns=${2:-/flapwing}
case "$ns" in /*) ;; *) echo "$0: NAMESPACE must start with / (got $ns)" >&2; exit 2 ;; esac
ns=${ns%/}
if [ -e "$dir" ] && [ -n "$(ls -A "$dir" 2>/dev/null)" ]; then
  echo "$0: $dir exists and is not empty; not overwriting a keystore" >&2
  exit 1
fi
mkdir -p "$dir"/{public,private,enclaves}
dir=$(cd "$dir" && pwd)
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
p=${ns#/}               # DDS topic names drop the leading slash: rt/flapwing/state
days=3650
not_before=$(date -u +%Y-%m-%dT%H:%M:%S)
not_after=$(date -u -d "+$days days" +%Y-%m-%dT%H:%M:%S)

# ca NAME CN: a self-signed ECDSA P-256 CA.
ca() {
  openssl ecparam -name prime256v1 -genkey -noout -out "$dir/private/$1.key.pem"
  openssl req -x509 -new -sha256 -key "$dir/private/$1.key.pem" -days "$days" \
    -subj "/CN=$2" -addext "basicConstraints=critical,CA:TRUE" \
    -addext "keyUsage=critical,keyCertSign,cRLSign,digitalSignature" \
    -out "$dir/public/$1.cert.pem" 2>/dev/null
  chmod 600 "$dir/private/$1.key.pem"
}
ca identity_ca "flapwing identity CA"
ca permissions_ca "flapwing permissions CA"

# sign IN OUT: S/MIME clear-signed (multipart/signed, text) by the permissions CA.
sign() {
  openssl smime -sign -text -in "$1" -out "$2" \
    -signer "$dir/public/permissions_ca.cert.pem" -inkey "$dir/private/permissions_ca.key.pem"
}

cat > "$dir/enclaves/governance.xml" <<'XML'
<?xml version="1.0" encoding="UTF-8"?>
<dds xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="http://www.omg.org/spec/DDS-SECURITY/20170901/omg_shared_ca_governance.xsd">
  <domain_access_rules>
    <domain_rule>
      <domains>
        <id_range><min>0</min><max>232</max></id_range>
      </domains>
      <allow_unauthenticated_participants>false</allow_unauthenticated_participants>
      <enable_join_access_control>true</enable_join_access_control>
      <discovery_protection_kind>ENCRYPT</discovery_protection_kind>
      <liveliness_protection_kind>ENCRYPT</liveliness_protection_kind>
      <rtps_protection_kind>SIGN</rtps_protection_kind>
      <topic_access_rules>
        <topic_rule>
          <topic_expression>*</topic_expression>
          <enable_discovery_protection>true</enable_discovery_protection>
          <enable_liveliness_protection>true</enable_liveliness_protection>
          <enable_read_access_control>true</enable_read_access_control>
          <enable_write_access_control>true</enable_write_access_control>
          <metadata_protection_kind>ENCRYPT</metadata_protection_kind>
          <data_protection_kind>ENCRYPT</data_protection_kind>
        </topic_rule>
      </topic_access_rules>
    </domain_rule>
  </domain_access_rules>
</dds>
XML
sign "$dir/enclaves/governance.xml" "$dir/enclaves/governance.p7s"

# topics NAME...: <topic> elements.
topics() { local t; for t in "$@"; do printf '            <topic>%s</topic>\n' "$t"; done; }

# enclave NAME PUBLISH SUBSCRIBE: key, certificate (CN=NAME), signed permissions. PUBLISH and
# SUBSCRIBE are space-separated DDS topic names (globs).
enclave() {
  local name=$1 e="$dir/enclaves${1}" up
  mkdir -p "$e"
  up=$(realpath --relative-to="$e" "$dir")
  ln -s "$up/public/identity_ca.cert.pem" "$e/identity_ca.cert.pem"
  ln -s "$up/public/permissions_ca.cert.pem" "$e/permissions_ca.cert.pem"
  ln -s "$up/enclaves/governance.p7s" "$e/governance.p7s"
  openssl ecparam -name prime256v1 -genkey -noout -out "$work/key.pem"
  openssl pkcs8 -topk8 -nocrypt -in "$work/key.pem" -out "$e/key.pem"
  chmod 600 "$e/key.pem"
  # -subj separates attributes with "/": those of the enclave name are escaped.
  openssl req -new -sha256 -key "$e/key.pem" -subj "/CN=${name//\//\\/}" -out "$work/req.pem"
  printf 'basicConstraints=critical,CA:FALSE\nkeyUsage=critical,digitalSignature,keyAgreement\n' \
    > "$work/ext.cnf"
  openssl x509 -req -sha256 -in "$work/req.pem" -days "$days" -set_serial "0x$(openssl rand -hex 8)" \
    -CA "$dir/public/identity_ca.cert.pem" -CAkey "$dir/private/identity_ca.key.pem" \
    -extfile "$work/ext.cnf" -out "$e/cert.pem" 2>/dev/null
  # shellcheck disable=SC2086 # word splitting of the topic lists is the point
  cat > "$e/permissions.xml" <<XML
<?xml version="1.0" encoding="UTF-8"?>
<dds xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="http://www.omg.org/spec/DDS-SECURITY/20170901/omg_shared_ca_permissions.xsd">
  <permissions>
    <grant name="$name">
      <subject_name>CN=$name</subject_name>
      <validity>
        <not_before>$not_before</not_before>
        <not_after>$not_after</not_after>
      </validity>
      <allow_rule>
        <domains>
          <id_range><min>0</min><max>232</max></id_range>
        </domains>
        <publish>
          <topics>
$(topics $2)
          </topics>
        </publish>
        <subscribe>
          <topics>
$(topics $3)
          </topics>
        </subscribe>
      </allow_rule>
      <default>DENY</default>
    </grant>
  </permissions>
</dds>
XML
  sign "$e/permissions.xml" "$e/permissions.p7s"
}

graph="ros_discovery_info"   # rmw_dds_common's topic: no rt/ prefix
# The node: its topics (rt/<ns>/*, less ~/command which only clients write), /tf, /diagnostics,
# /clock (lockstep), /rosout, /parameter_events; the replies of its services.
node_out="rt/$p/state rt/$p/aero rt/$p/power rt/$p/wingbeat rt/$p/command_status rt/$p/marker
  rt/$p/sensors rt/tf rt/tf_static rt/diagnostics rt/clock rt/rosout rt/parameter_events rr/$p/* $graph"
node_in="rt/$p/command rt/$p/drive rt/parameter_events rt/clock rq/$p/* $graph"  # rt/clock: the spinner's sim time
enclave "$ns" "$node_out" "$node_in"
enclave /tuner "rt/$p/command rq/$p/* rt/rosout rt/parameter_events $graph" "rt/* rr/$p/*"
enclave /observer "rt/rosout rt/parameter_events $graph" "rt/*"
echo "make-keystore: $dir (enclaves $ns /tuner /observer)"
