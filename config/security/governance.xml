<?xml version="1.0" encoding="utf-8"?>
<!--
  DDS Security governance of the retargeting subsystem (Fast DDS 2.9, builtin Access-Permissions).
  Template: `retarget security init DIR` copies it to DIR/governance.xml and signs it with the
  permissions CA (openssl smime -sign -text) into DIR/governance.p7s, the file every participant
  loads. Edit this template, not the copy, and re-run init (or re-sign: docs/SECURITY.md).
  Why each protection is what it is, and what it costs: docs/SECURITY.md.

  Domain-wide:
    allow_unauthenticated_participants  false  a participant without a valid identity of our
                                               identity CA is ignored: it discovers nothing and
                                               none of its samples is delivered
    enable_join_access_control          true   a participant must also hold permissions signed
                                               by our permissions CA, valid now, for this domain
    discovery_protection_kind           ENCRYPT  endpoint discovery (which topics exist, who reads
                                               and writes them) is encrypted; paid only at discovery
    liveliness_protection_kind          SIGN   liveliness assertions carry nothing secret but must
                                               not be forgeable (a forged one would keep a dead
                                               writer "alive")
    rtps_protection_kind                SIGN   every RTPS message is authenticated (GMAC) by its
                                               sending participant: nothing unauthenticated reaches
                                               a reader, including heartbeats and acknacks
  Per topic (no rule for any other topic: creating an endpoint on it is denied):
    retarget/command    SIGN_WITH_ORIGIN_AUTHENTICATION  moves the vehicle: integrity and origin
                        per receiver; the plant's key and the planner's (which reads commands) are
                        different, so a reader cannot forge a command for another reader
    retarget/schedule   SIGN_WITH_ORIGIN_AUTHENTICATION  the executor flies it; the operator reads
                        schedules too and must not be able to forge one for the executor
    retarget/request    SIGN                             one reader (the planner): the writer's
                        key is shared with it only, plain authentication suffices
    retarget/planner_presence  SIGN                      planners only (publish and subscribe), the
                        live planners of the domain (docs/PROTOCOL.md, "Several planners"); a
                        planner trusts the others as it trusts itself
    retarget/telemetry  ENCRYPT_WITH_ORIGIN_AUTHENTICATION  confidential (vehicle state), and a
                        reader (operator) must not forge telemetry for the executor
    retarget/status     ENCRYPT_WITH_ORIGIN_AUTHENTICATION  confidential, and a forged "received"
                        could preempt a running manoeuvre
  Every topic: read and write access control on (permissions decide who may publish and subscribe),
  discovery and liveliness of its endpoints protected. data_protection_kind NONE on every topic:
  the submessage protection above already covers the payload (no relay or persistence service
  stores samples, so end-to-end payload protection would add a second pass for nothing).
-->
<dds xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance"
     xsi:noNamespaceSchemaLocation="http://www.omg.org/spec/DDS-Security/20170801/omg_shared_ca_governance.xsd">
  <domain_access_rules>
    <domain_rule>
      <domains>
        <id_range>
          <min>0</min>
          <max>232</max>
        </id_range>
      </domains>
      <allow_unauthenticated_participants>false</allow_unauthenticated_participants>
      <enable_join_access_control>true</enable_join_access_control>
      <discovery_protection_kind>ENCRYPT</discovery_protection_kind>
      <liveliness_protection_kind>SIGN</liveliness_protection_kind>
      <rtps_protection_kind>SIGN</rtps_protection_kind>
      <topic_access_rules>
        <topic_rule>
          <topic_expression>retarget/command</topic_expression>
          <enable_discovery_protection>true</enable_discovery_protection>
          <enable_liveliness_protection>true</enable_liveliness_protection>
          <enable_read_access_control>true</enable_read_access_control>
          <enable_write_access_control>true</enable_write_access_control>
          <metadata_protection_kind>SIGN_WITH_ORIGIN_AUTHENTICATION</metadata_protection_kind>
          <data_protection_kind>NONE</data_protection_kind>
        </topic_rule>
        <topic_rule>
          <topic_expression>retarget/schedule</topic_expression>
          <enable_discovery_protection>true</enable_discovery_protection>
          <enable_liveliness_protection>true</enable_liveliness_protection>
          <enable_read_access_control>true</enable_read_access_control>
          <enable_write_access_control>true</enable_write_access_control>
          <metadata_protection_kind>SIGN_WITH_ORIGIN_AUTHENTICATION</metadata_protection_kind>
          <data_protection_kind>NONE</data_protection_kind>
        </topic_rule>
        <topic_rule>
          <topic_expression>retarget/planner_presence</topic_expression>
          <enable_discovery_protection>true</enable_discovery_protection>
          <enable_liveliness_protection>true</enable_liveliness_protection>
          <enable_read_access_control>true</enable_read_access_control>
          <enable_write_access_control>true</enable_write_access_control>
          <metadata_protection_kind>SIGN</metadata_protection_kind>
          <data_protection_kind>NONE</data_protection_kind>
        </topic_rule>
        <topic_rule>
          <topic_expression>retarget/request</topic_expression>
          <enable_discovery_protection>true</enable_discovery_protection>
          <enable_liveliness_protection>true</enable_liveliness_protection>
          <enable_read_access_control>true</enable_read_access_control>
          <enable_write_access_control>true</enable_write_access_control>
          <metadata_protection_kind>SIGN</metadata_protection_kind>
          <data_protection_kind>NONE</data_protection_kind>
        </topic_rule>
        <topic_rule>
          <topic_expression>retarget/telemetry</topic_expression>
          <enable_discovery_protection>true</enable_discovery_protection>
          <enable_liveliness_protection>true</enable_liveliness_protection>
          <enable_read_access_control>true</enable_read_access_control>
          <enable_write_access_control>true</enable_write_access_control>
          <metadata_protection_kind>ENCRYPT_WITH_ORIGIN_AUTHENTICATION</metadata_protection_kind>
          <data_protection_kind>NONE</data_protection_kind>
        </topic_rule>
        <topic_rule>
          <topic_expression>retarget/status</topic_expression>
          <enable_discovery_protection>true</enable_discovery_protection>
          <enable_liveliness_protection>true</enable_liveliness_protection>
          <enable_read_access_control>true</enable_read_access_control>
          <enable_write_access_control>true</enable_write_access_control>
          <metadata_protection_kind>ENCRYPT_WITH_ORIGIN_AUTHENTICATION</metadata_protection_kind>
          <data_protection_kind>NONE</data_protection_kind>
        </topic_rule>
      </topic_access_rules>
    </domain_rule>
  </domain_access_rules>
</dds>
