#!/usr/bin/env bash
# An SROS2-style keystore for the suite's DDS Security: one enclave (all nodes share an identity,
# as nodes of one SROS2 enclave do), signed governance (authentication required, discovery,
# liveliness, RTPS messages and every topic's data encrypted) and signed permissions (the suite's
# identity may publish and subscribe everything on its domain; nothing else may join).
#
#   launch-scripts/make-keystore.sh DIR [DOMAIN]
#
# DIR gets the file names ROS 2's rmw security and RustDDS look for: identity_ca.cert.pem,
# permissions_ca.cert.pem, cert.pem, key.pem (unencrypted, as in SROS2), governance.p7s,
# permissions.p7s; DIR/password protects only the CA's key. Uses the openssl command line.
set -euo pipefail
dir="${1:?usage: make-keystore.sh DIR [DOMAIN]}"
domain="${2:-0}"
mkdir -p "$dir"
cd "$dir"
[ -f password ] || openssl rand -hex 16 > password
openssl ecparam -name prime256v1 -out ec_parameters.pem
# One CA signs identities and permissions.
openssl req -x509 -newkey param:ec_parameters.pem -keyout ca.key.pem -passout file:password \
  -out identity_ca.cert.pem -days 3650 -subj "/O=uvss/CN=uvss_ca" 2>/dev/null
cp identity_ca.cert.pem permissions_ca.cert.pem
# The enclave's identity; its key unencrypted, as SROS2 keeps it (the directory is private).
openssl req -newkey param:ec_parameters.pem -keyout key.pem -nodes \
  -out identity.csr.pem -subj "/O=uvss/CN=uvss_suite" 2>/dev/null
chmod 600 key.pem ca.key.pem
openssl x509 -req -days 3650 -in identity.csr.pem -CA identity_ca.cert.pem -CAkey ca.key.pem \
  -passin file:password -out cert.pem -set_serial 1 2>/dev/null
cat > governance.xml <<XML
<?xml version="1.0" encoding="UTF-8"?>
<dds xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance"
    xsi:noNamespaceSchemaLocation="http://www.omg.org/spec/DDS-SECURITY/20170901/omg_shared_ca_governance.xsd">
  <domain_access_rules>
    <domain_rule>
      <domains><id>${domain}</id></domains>
      <allow_unauthenticated_participants>false</allow_unauthenticated_participants>
      <enable_join_access_control>true</enable_join_access_control>
      <discovery_protection_kind>ENCRYPT</discovery_protection_kind>
      <liveliness_protection_kind>ENCRYPT</liveliness_protection_kind>
      <rtps_protection_kind>ENCRYPT</rtps_protection_kind>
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
cat > permissions.xml <<XML
<?xml version="1.0" encoding="UTF-8"?>
<dds xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance"
    xsi:noNamespaceSchemaLocation="http://www.omg.org/spec/DDS-Security/20170901/omg_shared_ca_permissions.xsd">
  <permissions>
    <grant name="uvss_suite">
      <subject_name>CN=uvss_suite,O=uvss</subject_name>
      <validity>
        <not_before>2020-01-01T00:00:00</not_before>
        <not_after>2100-01-01T00:00:00</not_after>
      </validity>
      <allow_rule>
        <domains><id>${domain}</id></domains>
        <publish><topics><topic>*</topic></topics></publish>
        <subscribe><topics><topic>*</topic></topics></subscribe>
      </allow_rule>
      <default>DENY</default>
    </grant>
  </permissions>
</dds>
XML
openssl smime -sign -in governance.xml -text -out governance.p7s -signer permissions_ca.cert.pem \
  -inkey ca.key.pem -passin file:password
openssl smime -sign -in permissions.xml -text -out permissions.p7s -signer permissions_ca.cert.pem \
  -inkey ca.key.pem -passin file:password
rm -f identity.csr.pem
echo "keystore in $(pwd)"
