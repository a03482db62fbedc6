<?xml version="1.0" encoding="UTF-8" ?>
<!--
  Fast DDS profiles of opinion-game. Pass with `- -profiles deploy/dds/profiles.xml`
  to og_world, og_agent and the tools; without it the processes use the same
  QoS built in (common/dds/participant.cpp), and tests check the two agree.

  Topic QoS (data_writer / data_reader profiles, by topic):
    og/announce  reliable, transient-local, keep-last 1, liveliness automatic,
                 lease 2 s: the world notices an agent that died
    og/state     reliable, transient-local, keep-last 1: a late or restarted
                 agent gets the newest state at once
    og/control   reliable, volatile, keep-last 8 per vehicle (readers 32: a
                 flood in the partition must not push the real one out)
    og/opinion   reliable, transient-local, keep-last 8 per vehicle (readers
                 32): a restarted agent recovers its last published opinion
    og/solution  reliable, volatile, keep-last 2 per subgame: the subgame
                 solutions the GiNOD agents share within a step

  Every queue is bounded (resourceLimitsQos): keys are instances, each keeps
  its history depth. The values here are for the largest scenario (64
  vehicles: 4 announcing agents per vehicle partition, 64 control and
  opinion instances, as those are keyed by vehicle); every reader has one
  instance more, for the samples it refuses (malformed, or keyed by no
  vehicle or subgame of the scenario). The processes tighten them to their
  scenario (common/dds/participant.hpp, resource_limits), never loosen them.

  Participant profiles (choose with - -participant-profile NAME):
    og_localhost  this host only: loopback UDP (the default when no profile
                  is given; no shared memory, whose stale segments slow a
                  restarted process's discovery by a second)
    og_lan        every interface, multicast discovery: hosts on one LAN find
                  each other. Going multi-host is an explicit choice.
  For a discovery server use `- -discovery-server IP:PORT` instead (README).
-->
<dds>
  <profiles xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
    <transport_descriptors>
      <transport_descriptor>
        <transport_id>og_udp_loopback</transport_id>
        <type>UDPv4</type>
        <interfaceWhiteList>
          <address>127.0.0.1</address>
        </interfaceWhiteList>
      </transport_descriptor>
      <transport_descriptor>
        <transport_id>og_udp_large_buffers</transport_id>
        <type>UDPv4</type>
        <sendBufferSize>4194304</sendBufferSize>
        <receiveBufferSize>4194304</receiveBufferSize>
      </transport_descriptor>
    </transport_descriptors>

    <participant profile_name="og_localhost">
      <rtps>
        <userTransports>
          <transport_id>og_udp_loopback</transport_id>
        </userTransports>
        <useBuiltinTransports>false</useBuiltinTransports>
      </rtps>
    </participant>

    <participant profile_name="og_lan">
      <rtps>
        <userTransports>
          <transport_id>og_udp_large_buffers</transport_id>
        </userTransports>
        <useBuiltinTransports>false</useBuiltinTransports>
      </rtps>
    </participant>

    <data_writer profile_name="og_announce_writer">
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>1</depth></historyQos>
        <resourceLimitsQos>
          <max_samples>4</max_samples>
          <max_instances>4</max_instances>
          <max_samples_per_instance>1</max_samples_per_instance>
          <allocated_samples>4</allocated_samples>
        </resourceLimitsQos>
      </topic>
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>TRANSIENT_LOCAL</kind></durability>
        <liveliness>
          <kind>AUTOMATIC</kind>
          <lease_duration><sec>2</sec><nanosec>0</nanosec></lease_duration>
          <announcement_period><sec>0</sec><nanosec>500000000</nanosec></announcement_period>
        </liveliness>
      </qos>
    </data_writer>
    <data_reader profile_name="og_announce_reader">
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>1</depth></historyQos>
        <resourceLimitsQos>
          <max_samples>5</max_samples>
          <max_instances>5</max_instances>
          <max_samples_per_instance>1</max_samples_per_instance>
          <allocated_samples>4</allocated_samples>
        </resourceLimitsQos>
      </topic>
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>TRANSIENT_LOCAL</kind></durability>
        <liveliness>
          <kind>AUTOMATIC</kind>
          <lease_duration><sec>2</sec><nanosec>0</nanosec></lease_duration>
          <announcement_period><sec>0</sec><nanosec>500000000</nanosec></announcement_period>
        </liveliness>
      </qos>
    </data_reader>

    <data_writer profile_name="og_state_writer">
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>1</depth></historyQos>
        <resourceLimitsQos>
          <max_samples>2</max_samples>
          <max_instances>2</max_instances>
          <max_samples_per_instance>1</max_samples_per_instance>
          <allocated_samples>2</allocated_samples>
        </resourceLimitsQos>
      </topic>
      <qos>
        <reliability>
          <kind>RELIABLE</kind>
        </reliability>
        <durability><kind>TRANSIENT_LOCAL</kind></durability>
        <liveliness>
          <kind>AUTOMATIC</kind>
          <lease_duration><sec>2</sec><nanosec>0</nanosec></lease_duration>
          <announcement_period><sec>0</sec><nanosec>500000000</nanosec></announcement_period>
        </liveliness>
      </qos>
      <times>
        <!-- a late reader (or one of another vendor) gets the state in 0.1 s -->
        <heartbeatPeriod><sec>0</sec><nanosec>100000000</nanosec></heartbeatPeriod>
      </times>
    </data_writer>
    <data_reader profile_name="og_state_reader">
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>1</depth></historyQos>
        <resourceLimitsQos>
          <max_samples>3</max_samples>
          <max_instances>3</max_instances>
          <max_samples_per_instance>1</max_samples_per_instance>
          <allocated_samples>2</allocated_samples>
        </resourceLimitsQos>
      </topic>
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>TRANSIENT_LOCAL</kind></durability>
        <liveliness>
          <kind>AUTOMATIC</kind>
          <lease_duration><sec>2</sec><nanosec>0</nanosec></lease_duration>
          <announcement_period><sec>0</sec><nanosec>500000000</nanosec></announcement_period>
        </liveliness>
      </qos>
    </data_reader>

    <data_writer profile_name="og_control_writer">
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>8</depth></historyQos>
        <resourceLimitsQos>
          <max_samples>512</max_samples>
          <max_instances>64</max_instances>
          <max_samples_per_instance>8</max_samples_per_instance>
          <allocated_samples>16</allocated_samples>
        </resourceLimitsQos>
      </topic>
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>VOLATILE</kind></durability>
      </qos>
    </data_writer>
    <data_reader profile_name="og_control_reader">
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>32</depth></historyQos>
        <resourceLimitsQos>
          <max_samples>2080</max_samples>
          <max_instances>65</max_instances>
          <max_samples_per_instance>32</max_samples_per_instance>
          <allocated_samples>16</allocated_samples>
        </resourceLimitsQos>
      </topic>
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>VOLATILE</kind></durability>
      </qos>
    </data_reader>

    <data_writer profile_name="og_opinion_writer">
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>8</depth></historyQos>
        <resourceLimitsQos>
          <max_samples>512</max_samples>
          <max_instances>64</max_instances>
          <max_samples_per_instance>8</max_samples_per_instance>
          <allocated_samples>16</allocated_samples>
        </resourceLimitsQos>
      </topic>
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>TRANSIENT_LOCAL</kind></durability>
      </qos>
    </data_writer>
    <data_reader profile_name="og_opinion_reader">
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>32</depth></historyQos>
        <resourceLimitsQos>
          <max_samples>2080</max_samples>
          <max_instances>65</max_instances>
          <max_samples_per_instance>32</max_samples_per_instance>
          <allocated_samples>16</allocated_samples>
        </resourceLimitsQos>
      </topic>
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>TRANSIENT_LOCAL</kind></durability>
      </qos>
    </data_reader>

    <!-- og/solution: keyed by subgame (729 instances: 6 vehicles of 3 options);
         samples allocated as they come (their bound is about 260 KB) -->
    <data_writer profile_name="og_solution_writer">
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>2</depth></historyQos>
        <resourceLimitsQos>
          <max_samples>1458</max_samples>
          <max_instances>729</max_instances>
          <max_samples_per_instance>2</max_samples_per_instance>
          <allocated_samples>16</allocated_samples>
        </resourceLimitsQos>
      </topic>
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>VOLATILE</kind></durability>
      </qos>
      <historyMemoryPolicy>PREALLOCATED_WITH_REALLOC</historyMemoryPolicy>
    </data_writer>
    <data_reader profile_name="og_solution_reader">
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>2</depth></historyQos>
        <resourceLimitsQos>
          <max_samples>1460</max_samples>
          <max_instances>730</max_instances>
          <max_samples_per_instance>2</max_samples_per_instance>
          <allocated_samples>16</allocated_samples>
        </resourceLimitsQos>
      </topic>
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>VOLATILE</kind></durability>
      </qos>
      <historyMemoryPolicy>PREALLOCATED_WITH_REALLOC</historyMemoryPolicy>
    </data_reader>
  </profiles>
</dds>
