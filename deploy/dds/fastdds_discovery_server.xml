<?xml version="1.0" encoding="UTF-8"?>
<!--
  Fast DDS 2.9 Discovery Server, pinned to loopback (docs/dds.md, "Discovery Server").

  The launcher's discovery-server option (deploy/launch.sh) starts Debian's fast-discovery-server (package
  fastdds-tools) with a copy of this file in which the port is the flight's (11811 + domain),
  and points every service at fastdds_discovery_client.xml. By hand:
      fast-discovery-server -x deploy/dds/fastdds_discovery_server.xml
  It then listens on 127.0.0.1:11811 only (checked with ss -uapn: its three sockets are all bound
  to 127.0.0.1). It serves Fast DDS participants only: Cyclone DDS has no client for it.
-->
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <profiles>
    <transport_descriptors>
      <transport_descriptor>
        <transport_id>blf_udp_loopback</transport_id>
        <type>UDPv4</type>
        <interfaceWhiteList>
          <address>127.0.0.1</address>
        </interfaceWhiteList>
      </transport_descriptor>
    </transport_descriptors>

    <participant profile_name="blf_discovery_server" is_default_profile="true">
      <rtps>
        <!-- Server 0's GUID prefix, as fast-discovery-server -i 0 uses; the clients name it. -->
        <prefix>44.53.00.5f.45.50.52.4f.53.49.4d.41</prefix>
        <useBuiltinTransports>false</useBuiltinTransports>
        <userTransports>
          <transport_id>blf_udp_loopback</transport_id>
        </userTransports>
        <builtin>
          <discovery_config>
            <discoveryProtocol>SERVER</discoveryProtocol>
          </discovery_config>
          <metatrafficUnicastLocatorList>
            <locator>
              <udpv4>
                <address>127.0.0.1</address>
                <port>11811</port>
              </udpv4>
            </locator>
          </metatrafficUnicastLocatorList>
        </builtin>
      </rtps>
    </participant>
  </profiles>
</dds>
