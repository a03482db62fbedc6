<?xml version="1.0" encoding="UTF-8" ?>
<!--
  Eclipse Cyclone DDS (0.10) configuration for an agent on another DDS vendor
  joining og_world and the Fast DDS agents on THIS host (their default: UDP
  over loopback only, no shared memory). Used by og_cyclone_driver
  (agents/cyclone_driver.c) and the cyclone_agent test:

    CYCLONEDDS_URI=file://$PWD/deploy/dds/cyclonedds.xml \
      build/agents/og_cyclone_driver - -vehicle 2 - -domain 0

  (og_cyclone_driver uses the same settings built in when CYCLONEDDS_URI is
  not set.) The domain id is the program's (Domain Id="any"); Cyclone uses
  the standard RTPS port mapping for it, as Fast DDS does: discovery on
  7400 + 250 * domain (multicast) and 7410 + 250 * domain + 2 * index
  (unicast, participant index 0, 1, ...). See idl/README.md, "Other DDS
  vendors", for what each discovery mode of the Fast DDS side allows.
-->
<CycloneDDS xmlns="https://cdds.io/config">
  <Domain Id="any">
    <General>
      <Interfaces>
        <!-- loopback only, like the Fast DDS processes (interfaceWhiteList
             127.0.0.1). Linux reports lo as not multicast-capable, yet it
             delivers multicast sent and joined on it: Fast DDS sends its
             participant announcements (SPDP) to 239.255.0.1 over lo and
             joins that group there. multicast="true" lets Cyclone do the
             same. -->
        <NetworkInterface address="127.0.0.1" multicast="true"/>
      </Interfaces>
      <!-- multicast for participant discovery only: SPDP to and from
           239.255.0.1 (what Fast DDS uses here), everything else unicast;
           Cyclone advertises no multicast locator, so Fast DDS sends it
           data by unicast, as it does to its own processes -->
      <AllowMulticast>spdp</AllowMulticast>
    </General>
    <Discovery>
      <!-- take a participant index (its unicast discovery port is
           7410 + 250 * domain + 2 * index): the first one free, from 0,
           beside the Fast DDS participants' own -->
      <ParticipantIndex>auto</ParticipantIndex>
      <!-- the participant indices tried, and the ports the unicast peer
           below is sent to: 0..19, room for a world, an agent per vehicle
           and tools on one domain -->
      <MaxAutoParticipantIndex>19</MaxAutoParticipantIndex>
      <Peers>
        <!-- also announce by unicast to every participant index on this
             host, so that discovery does not depend on multicast over
             loopback -->
        <Peer address="127.0.0.1"/>
      </Peers>
      <!-- the participant lease: 2 s, as the Fast DDS processes use. The
           world takes an agent for gone when its lease expires (Fast DDS
           2.9 notices a dead writer through its participant's lease), so
           a killed agent is replaced in about 2 s; Cyclone's default (10 s)
           would keep the vehicle on the safe control that long. -->
      <LeaseDuration>2s</LeaseDuration>
      <!-- announce the participant every 0.4 s (Fast DDS's announcement
           period in common/dds/participant.cpp): five renewals per lease,
           so that a late packet does not let the lease run out -->
      <SPDPInterval>0.4s</SPDPInterval>
    </Discovery>
    <Internal>
      <!-- put the key hash (PID_KEY_HASH) in every sample of a keyed
           topic. Fast DDS 2.9 identifies the instance of a dispose or
           unregister by it alone; Cyclone leaves it out by default. With
           it, an agent that leaves cleanly (its announcement's instance
           disposed as its writer is deleted) is gone for the world at once
           (measured: 0.03 s); without it only when its lease runs out
           (2 s). -->
      <GenerateKeyhash>true</GenerateKeyhash>
    </Internal>
  </Domain>
</CycloneDDS>
