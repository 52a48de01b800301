<?xml version="1.0" encoding="UTF-8" ?>
<!--
  Fast DDS 2.9 QoS profiles of the retargeting subsystem, loaded by every process
  (retarget::dds::Participant loads <config dir>/dds_profiles.xml; processes take --config DIR).

  Profile names are "<topic>_writer" / "<topic>_reader"; the topic names and the profile each
  topic uses are constants in common/dds/include/retarget/dds/topics.hpp.

  Every topic is keyed by vehicle_id, so each vehicle is its own DDS instance: KEEP_LAST depths
  and max_samples_per_instance count samples PER VEHICLE, and one vehicle's traffic never
  evicts another's. Telemetry is the exception: its samples travel in batches keyed by a group
  of vehicles (TelemetryBatch.group_id), so there they count per group. max_instances = 1024 bounds the fleet (Fast DDS's default of 10 would
  silently drop vehicles beyond the tenth); max_samples = max_instances * depth, as Fast DDS
  requires. allocated_samples is only the initial preallocation (memory grows on demand).

  Commands and state (requests, schedules, commands, status): RELIABLE + TRANSIENT_LOCAL, so a
  process that starts or restarts late (a planner restarted while a request is pending, the
  operator's `retarget echo`/`request --wait`) still receives the newest samples of every
  vehicle. Durable samples are replayed to late joiners: a node must ignore samples that are
  stale for it (e.g. older than its own start, or a request id it has already answered).
    request  depth 8   a late planner sees a short backlog per vehicle (duplicates are
                       answered from its own record, issue 4)
    schedule depth 8   an executor / echo that joins late sees the recent plans
    command  depth 1   a command replaces every pending segment, so only the newest matters;
                       depth 1 also keeps a restarted plant from replaying older commands
    status   depth 16 per writer, 32 per reader (planner, executor and plant_sim all write the
                       same vehicle instance, so the reader's history holds several writers)
  Heartbeats every 100 ms so a lost reliable fragment is repaired quickly (default 3 s).

  Telemetry: BEST_EFFORT + VOLATILE, KEEP_LAST 1: only the newest measurement matters and a
  late joiner wants no old ones. DEADLINE is how the executor detects lost telemetry: its
  reader's on_requested_deadline_missed fires for a group of vehicles (one TelemetryBatch instance per group, plant_sim.yaml telemetry.group_size) whose telemetry stopped; the executor watches each vehicle's silence itself. DDS
  matches a writer and a reader only if offered period <= requested period, so
    telemetry_writer offers    100 ms (the plant publishes at >= 10 Hz wall clock),
    telemetry_reader requests  250 ms (lost telemetry noticed within 2.5 periods of 100 ms).
  These are defaults for 10 Hz wall-clock telemetry. A process whose telemetry period differs
  (another rate, a real-time factor != 1) sets both in code from its config through
  WriterOptions::deadline_s / ReaderOptions::deadline_s: the plant offers about 1.5 wall
  periods, the executor requests 2.5 (less than the 3 periods issue 4 allows).

  Participants: liveliness lease 4 s announced every 1 s, so a killed process's endpoints are
  unmatched within ~4 s instead of Fast DDS's default 20 s.

  Transport: UDPv4 only (builtin transports off), NOT Fast DDS's default shared memory + UDP.
  Processes of this subsystem get killed on purpose (issue 4: "the simulator killed
  mid-manoeuvre") and by test timeouts. With Debian's Fast DDS 2.9.1 the shared-memory
  transport then leaves "zombie" ports in /dev/shm, and a surviving or later participant can
  crash in SharedMemTransport::delete_input_channel while shutting down (seen here in 3 of 40
  runs of common.dds.multiprocess; 0 of 40 with UDPv4 only; see eProsima/Fast-DDS #1144, #5469
  and the later fix #4728). Cost: none measurable here. retarget_bench_dds_roundtrip (10-segment
  schedule, two processes, 2 shared cores), UDPv4 and shared memory runs interleaved: medians
  54-111 us (UDPv4) and 67-158 us (shared memory), p99 122-3706 us and 145-337 us; the spread
  is this machine's load, not the transport. Endpoints in one process still use Fast DDS's
  intraprocess delivery.
-->
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <profiles>

    <transport_descriptors>
      <transport_descriptor>
        <transport_id>retarget_udpv4</transport_id>
        <type>UDPv4</type>
      </transport_descriptor>
    </transport_descriptors>

    <participant profile_name="retarget_participant">
      <rtps>
        <name>retarget</name>
        <userTransports>
          <transport_id>retarget_udpv4</transport_id>
        </userTransports>
        <useBuiltinTransports>false</useBuiltinTransports>
        <builtin>
          <discovery_config>
            <leaseDuration>
              <sec>4</sec>
              <nanosec>0</nanosec>
            </leaseDuration>
            <leaseAnnouncement>
              <sec>1</sec>
              <nanosec>0</nanosec>
            </leaseAnnouncement>
          </discovery_config>
        </builtin>
      </rtps>
    </participant>

    <!-- ======================= retarget/request ======================= -->
    <data_writer profile_name="request_writer">
      <topic>
        <historyQos>
          <kind>KEEP_LAST</kind>
          <depth>8</depth>
        </historyQos>
        <resourceLimitsQos>
          <max_samples>8192</max_samples>
          <max_instances>1024</max_instances>
          <max_samples_per_instance>8</max_samples_per_instance>
          <allocated_samples>64</allocated_samples>
        </resourceLimitsQos>
      </topic>
      <qos>
        <reliability>
          <kind>RELIABLE</kind>
        </reliability>
        <durability>
          <kind>TRANSIENT_LOCAL</kind>
        </durability>
      </qos>
      <times>
        <heartbeatPeriod>
          <sec>0</sec>
          <nanosec>100000000</nanosec>
        </heartbeatPeriod>
      </times>
    </data_writer>

    <data_reader profile_name="request_reader">
      <topic>
        <historyQos>
          <kind>KEEP_LAST</kind>
          <depth>8</depth>
        </historyQos>
        <resourceLimitsQos>
          <max_samples>8192</max_samples>
          <max_instances>1024</max_instances>
          <max_samples_per_instance>8</max_samples_per_instance>
          <allocated_samples>64</allocated_samples>
        </resourceLimitsQos>
      </topic>
      <qos>
        <reliability>
          <kind>RELIABLE</kind>
        </reliability>
        <durability>
          <kind>TRANSIENT_LOCAL</kind>
        </durability>
      </qos>
    </data_reader>

    <!-- ======================= retarget/schedule ======================= -->
    <data_writer profile_name="schedule_writer">
      <topic>
        <historyQos>
          <kind>KEEP_LAST</kind>
          <depth>8</depth>
        </historyQos>
        <resourceLimitsQos>
          <max_samples>8192</max_samples>
          <max_instances>1024</max_instances>
          <max_samples_per_instance>8</max_samples_per_instance>
          <allocated_samples>64</allocated_samples>
        </resourceLimitsQos>
      </topic>
      <qos>
        <reliability>
          <kind>RELIABLE</kind>
        </reliability>
        <durability>
          <kind>TRANSIENT_LOCAL</kind>
        </durability>
      </qos>
      <times>
        <heartbeatPeriod>
          <sec>0</sec>
          <nanosec>100000000</nanosec>
        </heartbeatPeriod>
      </times>
    </data_writer>

    <data_reader profile_name="schedule_reader">
      <topic>
        <historyQos>
          <kind>KEEP_LAST</kind>
          <depth>8</depth>
        </historyQos>
        <resourceLimitsQos>
          <max_samples>8192</max_samples>
          <max_instances>1024</max_instances>
          <max_samples_per_instance>8</max_samples_per_instance>
          <allocated_samples>64</allocated_samples>
        </resourceLimitsQos>
      </topic>
      <qos>
        <reliability>
          <kind>RELIABLE</kind>
        </reliability>
        <durability>
          <kind>TRANSIENT_LOCAL</kind>
        </durability>
      </qos>
    </data_reader>

    <!-- ======================= retarget/command ======================= -->
    <data_writer profile_name="command_writer">
      <topic>
        <historyQos>
          <kind>KEEP_LAST</kind>
          <depth>1</depth>
        </historyQos>
        <resourceLimitsQos>
          <max_samples>1024</max_samples>
          <max_instances>1024</max_instances>
          <max_samples_per_instance>1</max_samples_per_instance>
          <allocated_samples>16</allocated_samples>
        </resourceLimitsQos>
      </topic>
      <qos>
        <reliability>
          <kind>RELIABLE</kind>
        </reliability>
        <durability>
          <kind>TRANSIENT_LOCAL</kind>
        </durability>
      </qos>
      <times>
        <heartbeatPeriod>
          <sec>0</sec>
          <nanosec>100000000</nanosec>
        </heartbeatPeriod>
      </times>
    </data_writer>

    <data_reader profile_name="command_reader">
      <topic>
        <historyQos>
          <kind>KEEP_LAST</kind>
          <depth>1</depth>
        </historyQos>
        <resourceLimitsQos>
          <max_samples>1024</max_samples>
          <max_instances>1024</max_instances>
          <max_samples_per_instance>1</max_samples_per_instance>
          <allocated_samples>16</allocated_samples>
        </resourceLimitsQos>
      </topic>
      <qos>
        <reliability>
          <kind>RELIABLE</kind>
        </reliability>
        <durability>
          <kind>TRANSIENT_LOCAL</kind>
        </durability>
      </qos>
    </data_reader>

    <!-- ======================= retarget/status ======================= -->
    <data_writer profile_name="status_writer">
      <topic>
        <historyQos>
          <kind>KEEP_LAST</kind>
          <depth>16</depth>
        </historyQos>
        <resourceLimitsQos>
          <max_samples>16384</max_samples>
          <max_instances>1024</max_instances>
          <max_samples_per_instance>16</max_samples_per_instance>
          <allocated_samples>64</allocated_samples>
        </resourceLimitsQos>
      </topic>
      <qos>
        <reliability>
          <kind>RELIABLE</kind>
        </reliability>
        <durability>
          <kind>TRANSIENT_LOCAL</kind>
        </durability>
      </qos>
      <times>
        <heartbeatPeriod>
          <sec>0</sec>
          <nanosec>100000000</nanosec>
        </heartbeatPeriod>
      </times>
    </data_writer>

    <data_reader profile_name="status_reader">
      <topic>
        <historyQos>
          <kind>KEEP_LAST</kind>
          <depth>32</depth>
        </historyQos>
        <resourceLimitsQos>
          <max_samples>32768</max_samples>
          <max_instances>1024</max_instances>
          <max_samples_per_instance>32</max_samples_per_instance>
          <allocated_samples>64</allocated_samples>
        </resourceLimitsQos>
      </topic>
      <qos>
        <reliability>
          <kind>RELIABLE</kind>
        </reliability>
        <durability>
          <kind>TRANSIENT_LOCAL</kind>
        </durability>
      </qos>
    </data_reader>

    <!-- ======================= retarget/telemetry ======================= -->
    <data_writer profile_name="telemetry_writer">
      <topic>
        <historyQos>
          <kind>KEEP_LAST</kind>
          <depth>1</depth>
        </historyQos>
        <resourceLimitsQos>
          <max_samples>1024</max_samples>
          <max_instances>1024</max_instances>
          <max_samples_per_instance>1</max_samples_per_instance>
          <allocated_samples>16</allocated_samples>
        </resourceLimitsQos>
      </topic>
      <qos>
        <reliability>
          <kind>BEST_EFFORT</kind>
        </reliability>
        <durability>
          <kind>VOLATILE</kind>
        </durability>
        <deadline>
          <period>
            <sec>0</sec>
            <nanosec>100000000</nanosec>
          </period>
        </deadline>
      </qos>
    </data_writer>

    <data_reader profile_name="telemetry_reader">
      <topic>
        <historyQos>
          <kind>KEEP_LAST</kind>
          <depth>1</depth>
        </historyQos>
        <resourceLimitsQos>
          <max_samples>1024</max_samples>
          <max_instances>1024</max_instances>
          <max_samples_per_instance>1</max_samples_per_instance>
          <allocated_samples>16</allocated_samples>
        </resourceLimitsQos>
      </topic>
      <qos>
        <reliability>
          <kind>BEST_EFFORT</kind>
        </reliability>
        <durability>
          <kind>VOLATILE</kind>
        </durability>
        <deadline>
          <period>
            <sec>0</sec>
            <nanosec>250000000</nanosec>
          </period>
        </deadline>
      </qos>
    </data_reader>

  </profiles>
</dds>
