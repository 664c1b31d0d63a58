<!-- skysep's default Cyclone DDS configuration: all traffic stays on the loopback interface.
     Built into every skysep process (transport.dds_config_file empty); usable with Cyclone's
     own tools too: CYCLONEDDS_URI=file://$PWD/deploy/dds/loopback.xml ddsperf ... -->
<CycloneDDS xmlns="https://cdds.io/config">
  <Domain id="any">
    <General>
      <Interfaces>
        <NetworkInterface name="lo"/>
      </Interfaces>
      <AllowMulticast>false</AllowMulticast>
      <MaxMessageSize>65000B</MaxMessageSize>
      <FragmentSize>64000B</FragmentSize>
    </General>
    <Discovery>
      <ParticipantIndex>auto</ParticipantIndex>
      <MaxAutoParticipantIndex>64</MaxAutoParticipantIndex>
      <Peers>
        <Peer address="127.0.0.1"/>
      </Peers>
    </Discovery>
    <Internal>
      <SocketReceiveBufferSize min="4MB"/>
      <SocketSendBufferSize min="4MB"/>
    </Internal>
  </Domain>
</CycloneDDS>
