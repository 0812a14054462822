<?xml version="1.0" encoding="UTF-8"?>
<!-- Cyclone DDS on loopback only: the configuration of the tests and of a first run. Nothing
     leaves the machine: the loopback interface, no multicast, unicast discovery of 127.0.0.1.
     EHLC_DDS_TAG (empty by default) separates runs that share a host and a domain id: peers
     with another tag do not discover each other. Use it with
     CYCLONEDDS_URI=file://$PWD/io/dds/loopback.xml (docs/dds.md). -->
<CycloneDDS xmlns="https://cdds.io/config">
  <Domain Id="any">
    <General>
      <Interfaces>
        <NetworkInterface name="lo"/>
      </Interfaces>
      <AllowMulticast>false</AllowMulticast>
    </General>
    <Discovery>
      <ParticipantIndex>auto</ParticipantIndex>
      <MaxAutoParticipantIndex>40</MaxAutoParticipantIndex>
      <Peers>
        <Peer Address="127.0.0.1"/>
      </Peers>
      <Tag>${EHLC_DDS_TAG:-}</Tag>
    </Discovery>
  </Domain>
</CycloneDDS>
