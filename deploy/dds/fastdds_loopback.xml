<?xml version="1.0" encoding="UTF-8"?>
<!--
  Fast DDS 2.9 profile that keeps all blfnav DDS traffic on this machine (docs/dds.md).

  Use it with:  FASTRTPS_DEFAULT_PROFILES_FILE=<this file>  SKIP_DEFAULT_XML_FILE=1
  (2.9 reads FASTRTPS_..., not FASTDDS_...; SKIP_DEFAULT_XML_FILE=1 stops it also loading a stray
  ./DEFAULT_FASTRTPS_PROFILES.xml from the working directory.)

  If this file is missing, misspelled or not parsed, Fast DDS only logs an error and runs with its
  builtin transports: every interface plus multicast. The bus (common/bus/fastdds) therefore
  refuses to start unless the loaded default participant profile has useBuiltinTransports=false
  and only UDPv4 transports whitelisted to 127.0.0.1 (or SHM); another address only inside an
  `ip netns` namespace (the packet-level fault tests, tests/netns).
-->
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <profiles>
    <transport_descriptors>
      <!-- The only transport: UDPv4 bound to loopback. SHM would be allowed, but it is no faster
           on this VM (docs/dds.md), leaves /dev/shm/fastrtps_* behind when a process is killed, and
           the UDP path is the one Cyclone DDS interoperates on. -->
      <transport_descriptor>
        <transport_id>blf_udp_loopback</transport_id>
        <type>UDPv4</type>
        <interfaceWhiteList>
          <address>127.0.0.1</address>
        </interfaceWhiteList>
        <!-- Initial peers are probed on the unicast ports of participant ids 0..N-1; the default
             N=4 is too few for six services plus tools, and 100 covers a flight of 16
             vehicles, five services each, with its tools (docs/multi_vehicle.md). This element
             belongs to the transport descriptor (not to <builtin>) in the 2.9 schema. -->
        <maxInitialPeersRange>100</maxInitialPeersRange>
      </transport_descriptor>
    </transport_descriptors>

    <participant profile_name="blf_loopback" is_default_profile="true">
      <rtps>
        <useBuiltinTransports>false</useBuiltinTransports>
        <userTransports>
          <transport_id>blf_udp_loopback</transport_id>
        </userTransports>
        <builtin>
          <!-- Discovery: unicast only, on loopback. Setting these lists replaces the default
               multicast locators (239.255.0.1) Fast DDS would otherwise announce and probe. -->
          <metatrafficUnicastLocatorList>
            <locator>
              <udpv4>
                <address>127.0.0.1</address>
              </udpv4>
            </locator>
          </metatrafficUnicastLocatorList>
          <initialPeersList>
            <locator>
              <udpv4>
                <!-- No port: every participant id in maxInitialPeersRange is probed. -->
                <address>127.0.0.1</address>
              </udpv4>
            </locator>
          </initialPeersList>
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
