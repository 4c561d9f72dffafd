<?xml version="1.0" encoding="UTF-8"?>
<!--
  Cyclone DDS 0.10 configuration for blfnav: every byte of DDS traffic stays on the loopback
  interface. Services and tests select it with
      CYCLONEDDS_URI=file://<absolute path of this file>
  and common/bus/cyclonedds/participant.cpp refuses to start without it.

  Element names checked against the 0.10.2 option table (dds/ddsi/ddsi_cfgelems.h), and the
  effect in a finest-level trace: only lo is selected, every locator advertised is
  udp/127.0.0.1, SPDP goes only to 127.0.0.1 and the transmit socket is bound to 127.0.0.1.
  (0.10 has no option to bind the receive sockets to lo: by itself it listens on 0.0.0.0. The
  project's Cyclone backend pins those binds to the address of the interface named here,
  127.0.0.1: docs/dds.md, "Sockets".)
  Interop with Fast DDS: both sides use the standard port mapping (7400 + 250*domain + 10 +
  2*index for unicast discovery), so the Fast DDS profile's initial peers on 127.0.0.1 and the
  peer below find each other without multicast.
-->
<CycloneDDS xmlns="https://cdds.io/config"
            xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance"
            xsi:schemaLocation="https://cdds.io/config https://raw.githubusercontent.com/eclipse-cyclonedds/cyclonedds/releases/0.10.x/etc/cyclonedds.xsd">
  <Domain id="any">
    <General>
      <!-- Only lo, and never multicast on it (lo has no MULTICAST flag anyway). -->
      <Interfaces>
        <NetworkInterface name="lo" multicast="false"/>
      </Interfaces>
      <!-- No multicast at all: neither SPDP (participant discovery) nor user data. -->
      <AllowMulticast>false</AllowMulticast>
      <!-- IPv4 UDP only (no IPv6, no TCP). -->
      <Transport>udp</Transport>
    </General>
    <Discovery>
      <!-- Unicast discovery needs predictable ports: in 0.10 the default index is "none"
           (random ports), with which unicast discovery cannot work. -->
      <ParticipantIndex>auto</ParticipantIndex>
      <!-- One index (two ports) per process. The peer below is probed on the discovery ports
           of indices 0..N-1 (checked in a trace with N = 20: 7410, 7412, ... 7448), so this
           must stay above the number of DDS processes on the machine, Fast DDS ones included
           (they take indices from the same port range): 100 covers a flight of 16 vehicles,
           five services each, with its tools (docs/multi_vehicle.md). -->
      <MaxAutoParticipantIndex>100</MaxAutoParticipantIndex>
      <Peers>
        <Peer address="127.0.0.1"/>
      </Peers>
      <!-- Re-announce every second (default 30 s) so that a participant that missed the
           first announcement (e.g. started while a peer was busy) is found quickly.
           21 small unicast datagrams per second on lo. -->
      <SPDPInterval>1s</SPDPInterval>
    </Discovery>
    <!-- No iceoryx shared memory: it blocks at start without a running iox-roudi. -->
    <SharedMemory>
      <Enable>false</Enable>
    </SharedMemory>
    <!-- Tracing stays at its default (off; errors and warnings still go to stderr). To debug,
         add <Tracing><Verbosity>finest</Verbosity><OutputFile>/tmp/cdds.log</OutputFile>
         </Tracing>. -->
  </Domain>
</CycloneDDS>
