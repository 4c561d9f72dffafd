#!/usr/bin/env python3
"""Writes the DDS-Security governance and the per-enclave permissions of blfnav, unsigned.

deploy/keystore.sh calls it and signs what it writes. Who may write and read each topic comes
from the topology manifest of idl/blf_msgs.idl (the same data the launcher and the services
use), so a topic or node added there is covered here without a second list
(docs/security.md). Usage:

    security_policy.py OUT_DIR [--protection NAME=KIND ...] [--tools]

writes OUT_DIR/governance.xml and OUT_DIR/<enclave>.permissions.xml for every enclave.
"""
import argparse
import datetime
import pathlib
import sys
from xml.sax.saxutils import escape

ROOT = pathlib.Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "idl"))
import gen_bindings  # noqa: E402

MANIFEST = gen_bindings.topology(ROOT / "idl" / "blf_msgs.idl")
TOPICS = [t["name"] for t in MANIFEST["topics"]]
FLIGHT = [n["name"] for n in MANIFEST["nodes"] if n["role"] != "tool"]
DOMAINS = (0, 230)  # Cyclone 0.10 refuses a governance or permissions range past 230

# The protection of each topic. SIGN (a GMAC per submessage, from the writer's own key) is the
# default: what matters on a flight bus is that nobody else writes, not that nobody reads.
# ENCRYPT adds AES-GCM on the payload: the mission and what the vehicle knows of its surroundings.
# NONE leaves only the access control.
PROTECTION = {t: "SIGN" for t in TOPICS}
PROTECTION.update({"NavigationGoal": "ENCRYPT", "ObstacleTrack": "ENCRYPT"})
KINDS = ("NONE", "SIGN", "ENCRYPT")


def enclaves(tools=False):
    """{enclave: (topics it may publish, topics it may subscribe)}, from the manifest.

    A flight node publishes its own topics and every "*" topic (ServiceStatus, BarrierClearance),
    and subscribes to what it reads (a peers= topic too: the other vehicles'). The tools (the recorder, the bridge) subscribe to everything
    and publish only their ServiceStatus heartbeat, which the launcher supervises. blf_status
    reads ServiceStatus.
    `tools` (keystore.sh --tools) adds two that can write what a flight node writes, so they are
    for a bench or replay keystore, never a vehicle's: blf_rec replays every topic, and
    blf_bus_latency (bench/) plays both ends of a VehicleState to RotorCommand hop."""
    out = {}
    for node in FLIGHT:
        pub = [t["name"] for t in MANIFEST["topics"] if t["writer"] in (node, "*")]
        sub = [t["name"] for t in MANIFEST["topics"]  # peers=: from the other vehicles
               if node in t["readers"] or "*" in t["readers"] or node in t["peers"]]
        out[node] = (pub, sub)
    for tool in (n["name"] for n in MANIFEST["nodes"] if n["role"] == "tool"):
        out[tool] = (["ServiceStatus"], list(TOPICS))
    out["blf_status"] = ([], ["ServiceStatus"])
    if tools:
        out["blf_rec"] = (list(TOPICS), ["ServiceStatus"])
        out["blf_bus_latency"] = (["VehicleState", "RotorCommand"],
                                  ["VehicleState", "RotorCommand"])
    return out


def governance():
    rules = []
    for t in TOPICS:
        kind = PROTECTION[t]
        rules.append(f"""        <topic_rule>
          <topic_expression>{t}</topic_expression>
          <enable_discovery_protection>true</enable_discovery_protection>
          <enable_liveliness_protection>true</enable_liveliness_protection>
          <enable_read_access_control>true</enable_read_access_control>
          <enable_write_access_control>true</enable_write_access_control>
          <metadata_protection_kind>{"NONE" if kind == "NONE" else "SIGN"}</metadata_protection_kind>
          <data_protection_kind>{"ENCRYPT" if kind == "ENCRYPT" else "NONE"}</data_protection_kind>
        </topic_rule>""")
    # Any other topic name (a tool's or a test's) is denied to everyone by the permissions.
    rules.append("""        <topic_rule>
          <topic_expression>*</topic_expression>
          <enable_discovery_protection>true</enable_discovery_protection>
          <enable_liveliness_protection>true</enable_liveliness_protection>
          <enable_read_access_control>true</enable_read_access_control>
          <enable_write_access_control>true</enable_write_access_control>
          <metadata_protection_kind>SIGN</metadata_protection_kind>
          <data_protection_kind>NONE</data_protection_kind>
        </topic_rule>""")
    lo, hi = DOMAINS
    return f"""<?xml version="1.0" encoding="UTF-8"?>
<!-- blfnav DDS-Security governance (written by deploy/security_policy.py; docs/security.md).
     Unauthenticated participants are refused; every topic is access controlled. -->
<dds xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance"
     xsi:noNamespaceSchemaLocation="http://www.omg.org/spec/DDS-SECURITY/20170901/omg_shared_ca_governance.xsd">
  <domain_access_rules>
    <domain_rule>
      <domains>
        <id_range><min>{lo}</min><max>{hi}</max></id_range>
      </domains>
      <allow_unauthenticated_participants>false</allow_unauthenticated_participants>
      <enable_join_access_control>true</enable_join_access_control>
      <discovery_protection_kind>SIGN</discovery_protection_kind>
      <liveliness_protection_kind>SIGN</liveliness_protection_kind>
      <rtps_protection_kind>NONE</rtps_protection_kind>
      <topic_access_rules>
{chr(10).join(rules)}
      </topic_access_rules>
    </domain_rule>
  </domain_access_rules>
</dds>
"""


def subject(enclave):
    """The certificate subject of an enclave, as deploy/keystore.sh issues it."""
    return f"CN={enclave},O=blfnav"


def permissions(enclave, pub, sub, now):
    lo, hi = DOMAINS
    start = (now - datetime.timedelta(days=1)).strftime("%Y-%m-%dT%H:%M:%S")
    end = (now + datetime.timedelta(days=3650)).strftime("%Y-%m-%dT%H:%M:%S")

    def block(tag, topics):
        if not topics:
            return ""
        items = "".join(f"\n              <topic>{escape(t)}</topic>" for t in topics)
        return f"""
          <{tag}>
            <topics>{items}
            </topics>
          </{tag}>"""
    return f"""<?xml version="1.0" encoding="UTF-8"?>
<!-- blfnav DDS-Security permissions of enclave {enclave} (deploy/security_policy.py). -->
<dds xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance"
     xsi:noNamespaceSchemaLocation="http://www.omg.org/spec/DDS-SECURITY/20170901/omg_shared_ca_permissions.xsd">
  <permissions>
    <grant name="{enclave}">
      <subject_name>{subject(enclave)}</subject_name>
      <validity>
        <not_before>{start}</not_before>
        <not_after>{end}</not_after>
      </validity>
      <allow_rule>
        <domains>
          <id_range><min>{lo}</min><max>{hi}</max></id_range>
        </domains>{block("publish", pub)}{block("subscribe", sub)}
      </allow_rule>
      <default>DENY</default>
    </grant>
  </permissions>
</dds>
"""


def main(argv):
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("out", help="folder for governance.xml and <enclave>.permissions.xml")
    p.add_argument("--protection", action="append", default=[], metavar="TOPIC=KIND",
                   help="data protection of one topic: NONE, SIGN or ENCRYPT")
    p.add_argument("--list", action="store_true", help="print the enclaves' names and stop")
    p.add_argument("--tools", action="store_true",
                   help="also blf_rec (replay) and blf_bus_latency: a bench keystore only")
    a = p.parse_args(argv)
    for item in a.protection:
        topic, _, kind = item.partition("=")
        if topic not in PROTECTION or kind not in KINDS:
            p.error(f"--protection {item}: expected TOPIC=KIND with TOPIC one of "
                    f"{', '.join(TOPICS)} and KIND one of {', '.join(KINDS)}")
        PROTECTION[topic] = kind
    if a.list:
        print(" ".join(enclaves(a.tools)))
        return 0
    out = pathlib.Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    (out / "governance.xml").write_text(governance())
    now = datetime.datetime.now(datetime.timezone.utc)
    for name, (pub, sub) in enclaves(a.tools).items():
        (out / f"{name}.permissions.xml").write_text(permissions(name, pub, sub, now))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
