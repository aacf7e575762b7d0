<?xml version="1.0" encoding="UTF-8" ?>
<!--
  Loopback-only Cyclone DDS configuration used by every test, demo and
  benchmark in this repository: interface lo, no multicast, unicast peer
  127.0.0.1. Select it with CYCLONEDDS_URI=file://<repo>/config/cyclonedds-loopback.xml
  (the test suite and scripts set it). For a vehicle network, start from
  config/cyclonedds-vehicle.xml.template instead.
-->
<CycloneDDS xmlns="https://cdds.io/config">
  <Domain id="any">
    <General>
      <Interfaces>
        <NetworkInterface name="lo" />
      </Interfaces>
      <AllowMulticast>false</AllowMulticast>
    </General>
    <Discovery>
      <ParticipantIndex>auto</ParticipantIndex>
      <!-- tests may start more than the default 9 participants -->
      <MaxAutoParticipantIndex>40</MaxAutoParticipantIndex>
      <Peers>
        <Peer address="127.0.0.1" />
      </Peers>
    </Discovery>
  </Domain>
</CycloneDDS>
