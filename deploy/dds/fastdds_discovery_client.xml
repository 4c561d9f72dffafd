<?xml version="1.0" encoding="UTF-8"?>
<!--
  Fast DDS 2.9 profile of a Discovery Server client on loopback (docs/dds.md, "Discovery Server"):
  fastdds_loopback.xml with the server's address in place of the initial peers. A participant
  announces itself to the server only, and learns the others from it; data still flows directly
  between the participants, on 127.0.0.1.

  The launcher's discovery-server option (deploy/launch.sh) uses a copy with the flight's port (11811 + domain). The
  loopback guard of common/bus/fastdds applies to it as to fastdds_loopback.xml.
-->
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <profiles>
    <transport_descriptors>
      <!-- The only transport: UDPv4 bound to loopback, as in fastdds_loopback.xml. -->
      <transport_descriptor>
        <transport_id>blf_udp_loopback</transport_id>
        <type>UDPv4</type>
        <interfaceWhiteList>
          <address>127.0.0.1</address>
        </interfaceWhiteList>
      </transport_descriptor>
    </transport_descriptors>

    <participant profile_name="blf_discovery_client" is_default_profile="true">
      <rtps>
        <useBuiltinTransports>false</useBuiltinTransports>
        <userTransports>
          <transport_id>blf_udp_loopback</transport_id>
        </userTransports>
        <builtin>
          <!-- Discovery: through the server only (no initial peers, no multicast). -->
          <discovery_config>
            <discoveryProtocol>CLIENT</discoveryProtocol>
            <discoveryServersList>
              <RemoteServer prefix="44.53.00.5f.45.50.52.4f.53.49.4d.41">
                <metatrafficUnicastLocatorList>
                  <locator>
                    <udpv4>
                      <address>127.0.0.1</address>
                      <port>11811</port>
                    </udpv4>
                  </locator>
                </metatrafficUnicastLocatorList>
              </RemoteServer>
            </discoveryServersList>
          </discovery_config>
          <metatrafficUnicastLocatorList>
            <locator>
              <udpv4>
                <address>127.0.0.1</address>
              </udpv4>
            </locator>
          </metatrafficUnicastLocatorList>
        </builtin>
        <!-- User data: unicast on loopback, no multicast. -->
        <defaultUnicastLocatorList>
          <locator>
            <udpv4>
              <address>127.0.0.1</address>
            </udpv4>
          </locator>
        </defaultUnicastLocatorList>
      </rtps>
    </participant>
  </profiles>

  <!-- Endpoints in one process talk through the transport like separate processes do, so the
       tests exercise the same path as the services (each service is its own process anyway). -->
  <library_settings>
    <intraprocess_delivery>OFF</intraprocess_delivery>
  </library_settings>
</dds>
