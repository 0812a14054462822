<?xml version="1.0" encoding="utf-8"?>
<!-- ehlc's DDS Security governance (OMG DDS Security 1.1, section 9.4.1.2): what a domain
     protects. Signed by the permissions CA into governance.p7s (security/make_test_pki.sh for a
     test CA; docs/security.md for a deployment's). Every domain id: a node's domain is chosen on
     its command line, and the same rules hold on each.
     - Only participants that authenticate against the identity CA join: an unauthenticated
       participant sees no endpoint and none of its samples are accepted.
     - Joining needs a permissions grant (enable_join_access_control), and every topic needs one
       for each reader and writer (read and write access control): the permissions document
       says who may write commands.
     - Discovery of endpoints is encrypted, liveliness signed; each submessage of a topic is
       encrypted and authenticated with its writer's key (metadata_protection_kind ENCRYPT: one
       AES-GCM pass over the submessage: the sample, its sequence number, heartbeats and
       acknowledgements), so a sample can neither be forged nor read off the wire.
     - One rule for every topic: a topic that no grant names (another program's) cannot be
       created on a secured domain. -->
<dds xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance"
     xsi:noNamespaceSchemaLocation="http://www.omg.org/spec/DDS-SECURITY/20170901/omg_shared_ca_governance.xsd">
  <domain_access_rules>
    <domain_rule>
      <domains>
        <id_range>
          <min>0</min>
          <max>230</max>
        </id_range>
      </domains>
      <allow_unauthenticated_participants>false</allow_unauthenticated_participants>
      <enable_join_access_control>true</enable_join_access_control>
      <discovery_protection_kind>ENCRYPT</discovery_protection_kind>
      <liveliness_protection_kind>SIGN</liveliness_protection_kind>
      <rtps_protection_kind>NONE</rtps_protection_kind>
      <topic_access_rules>
        <topic_rule>
          <topic_expression>*</topic_expression>
          <enable_discovery_protection>true</enable_discovery_protection>
          <enable_liveliness_protection>true</enable_liveliness_protection>
          <enable_read_access_control>true</enable_read_access_control>
          <enable_write_access_control>true</enable_write_access_control>
          <metadata_protection_kind>ENCRYPT</metadata_protection_kind>
          <data_protection_kind>NONE</data_protection_kind>
        </topic_rule>
      </topic_access_rules>
    </domain_rule>
  </domain_access_rules>
</dds>
