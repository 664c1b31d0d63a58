<!-- Cyclone DDS configuration for a skysep run across several machines. Used only when chosen on
     purpose: --set transport.dds_config_file=FILE (every process of the run, on every machine).
     deploy/dds/multihost-config.sh --self ADDR --peers A,B,... writes a filled-in copy; or edit
     the two marked places by hand:
       1. NetworkInterface: the address (or interface name) of THIS machine on the network the
          run's machines share;
       2. Peers: the addresses of every machine of the run (this one included).
     Multicast stays off: discovery goes to the listed peers only, so nothing is sent to
     machines outside the run. -->
<CycloneDDS xmlns="https://cdds.io/config">
  <Domain id="any">
    <General>
      <Interfaces>
        <!-- 1. this machine's address on the run's network -->
        <NetworkInterface address="192.0.2.10"/>
      </Interfaces>
      <AllowMulticast>false</AllowMulticast>
      <MaxMessageSize>65000B</MaxMessageSize>
      <FragmentSize>64000B</FragmentSize>
    </General>
    <Discovery>
      <ParticipantIndex>auto</ParticipantIndex>
      <MaxAutoParticipantIndex>64</MaxAutoParticipantIndex>
      <Peers>
        <!-- 2. every machine of the run -->
        <Peer address="192.0.2.10"/>
        <Peer address="192.0.2.11"/>
      </Peers>
    </Discovery>
    <Internal>
      <SocketReceiveBufferSize min="4MB"/>
      <SocketSendBufferSize min="4MB"/>
    </Internal>
  </Domain>
</CycloneDDS>
