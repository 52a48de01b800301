<?xml version="1.0" encoding="utf-8"?>
<!--
  DDS Security permissions of the planner role (Fast DDS 2.9, builtin Access-Permissions).
  Template: `retarget security` fills @SUBJECT@ (the identity certificate's subject, RFC 2253),
  @NOT_BEFORE@ / @NOT_AFTER@ (local time, as Fast DDS 2.9 reads them) and @IDENTITY@, and signs
  the result with the permissions CA into DIR/<identity>/permissions.p7s.
  The planner solves requests: reads requests, telemetry (the state to plan from), commands (the torques
  last commanded, for from-current plans) and status (the executor's acknowledgements and admission
  floor); writes schedules and its lifecycle status.
  Least privilege: only these topics, only this direction, every domain of the governance;
  anything else is denied (default DENY; and Fast DDS 2.9 denies any topic not allowed here).
-->
<dds xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance"
     xsi:noNamespaceSchemaLocation="http://www.omg.org/spec/DDS-Security/20170801/omg_shared_ca_permissions.xsd">
  <permissions>
    <grant name="@IDENTITY@">
      <subject_name>@SUBJECT@</subject_name>
      <validity>
        <not_before>@NOT_BEFORE@</not_before>
        <not_after>@NOT_AFTER@</not_after>
      </validity>
      <allow_rule>
        <domains>
          <id_range>
            <min>0</min>
            <max>232</max>
          </id_range>
        </domains>
        <publish>
          <topics>
            <topic>retarget/schedule</topic>
            <topic>retarget/status</topic>
            <topic>retarget/planner_presence</topic>
          </topics>
        </publish>
        <subscribe>
          <topics>
            <topic>retarget/request</topic>
            <topic>retarget/telemetry</topic>
            <topic>retarget/command</topic>
            <topic>retarget/status</topic>
            <topic>retarget/planner_presence</topic>
          </topics>
        </subscribe>
      </allow_rule>
      <default>DENY</default>
    </grant>
  </permissions>
</dds>
