#!/usr/bin/env python3
"""Generates, from idl/blf_msgs.idl, the plain C++ message structs the services use and the
conversions between them and each vendor's generated types (fastddsgen C++, idlc C).

Only the IDL subset the project uses is accepted: one module; structs of primitives, fixed
one-dimensional arrays of primitives, and earlier structs; @key; the topology manifest's
"// @node" and "// @topic" lines (their syntax is at the top of blf_msgs.idl). Anything else is an
error naming the line, so the bindings never silently drift from the IDL.

Usage: gen_bindings.py IDL OUTDIR
  writes messages.hpp, fastdds_convert.hpp, cyclone_convert.hpp, idl_text.hpp, cdr_codec.hpp,
  topology_table.hpp
As a module, topology(IDL) gives the manifest to Python tools (deploy/launch.py).
"""
import pathlib
import re
import sys

PRIMITIVES = {
    "double": "double", "float": "float", "boolean": "bool", "octet": "std::uint8_t",
    "short": "std::int16_t", "unsigned short": "std::uint16_t", "long": "std::int32_t",
    "unsigned long": "std::uint32_t", "long long": "std::int64_t",
    "unsigned long long": "std::uint64_t",
}
FIELD = re.compile(
    r"^(?P<key>@key\s+)?(?P<type>unsigned long long|unsigned long|unsigned short|long long|"
    r"[A-Za-z_]\w*)\s+(?P<name>[A-Za-z_]\w*)\s*(\[(?P<n>\d+)\])?\s*;\s*(//\s*(?P<doc>.*))?$")


def fail(path, lineno, msg):
    sys.exit(f"{path}:{lineno}: {msg}")


ROLES = ("clock", "node", "tool")
# The scenario keys a node's when= may name: the node is in a flight only if the key is true
# (common/node/flight.cpp evaluates them; the launcher asks the clock's --validate).
WHEN = ("estimator.enabled",)
RATES = ("plant", "perception", "position", "attitude", "once", "status")


def parse_topic(path, lineno, line, nodes):
    """"// @topic NAME writer=W readers=A,B rate=R [replaces=T] [peers=C,D]" -> dict; every name
    must be a declared node. peers= names the nodes that read the topic from the other vehicles of
    a multi-vehicle flight (docs/multi_vehicle.md)."""
    m = re.match(r"//\s*@topic\s+(\w+)((\s+\w+=\S*)*)\s*$", line)
    if not m:
        fail(path, lineno, f"bad @topic line: {line}")
    attrs = dict(a.split("=", 1) for a in m.group(2).split())
    if not {"writer", "readers", "rate"} <= set(attrs) <= {"writer", "readers", "rate",
                                                           "replaces", "peers"}:
        fail(path, lineno,
             "@topic needs writer=, readers= and rate= (and may have replaces= and peers=)")
    readers = [r for r in attrs["readers"].split(",") if r]
    peers = [r for r in attrs.get("peers", "").split(",") if r]
    for n in [attrs["writer"]] + readers + peers:
        if n != "*" and n not in nodes:
            fail(path, lineno, f"@topic {m.group(1)}: '{n}' is not a declared @node")
    if attrs["rate"] not in RATES:
        fail(path, lineno, f"@topic {m.group(1)}: rate must be one of {', '.join(RATES)}")
    return {"name": m.group(1), "writer": attrs["writer"], "readers": readers,
            "rate": attrs["rate"], "replaces": attrs.get("replaces", ""), "peers": peers}


def parse(path):
    module, structs, topic, current = None, [], None, None
    nodes = {}
    for lineno, raw in enumerate(path.read_text().splitlines(), 1):
        line = raw.strip()
        if m := re.match(r"//\s*@node\s+(\w+)\s+(\d+)\s+(\w+)(\s+when=([\w.]+))?\s*$", line):
            name, nid, role = m.group(1), int(m.group(2)), m.group(3)
            if role not in ROLES or nid > 255 or name in nodes or nid in [
                    n["id"] for n in nodes.values()]:
                fail(path, lineno, f"bad or repeated @node: {line}")
            if m.group(5) and m.group(5) not in WHEN:
                fail(path, lineno, f"@node {name}: when= must be one of {', '.join(WHEN)}")
            nodes[name] = {"name": name, "id": nid, "role": role, "when": m.group(5) or ""}
            continue
        if re.match(r"//\s*@topic\b", line):
            topic = parse_topic(path, lineno, line, nodes)
            continue
        if not line or line.startswith("//"):
            continue
        if m := re.match(r"module\s+(\w+)\s*\{$", line):
            module = m.group(1)
        elif m := re.match(r"struct\s+(\w+)\s*\{(\s*//.*)?$", line):
            current = {"name": m.group(1), "fields": [], "topic": topic}
            topic = None
        elif line.startswith("};"):
            if current is not None:
                structs.append(current)
                current = None
        elif current is not None:
            m = FIELD.match(line)
            if not m:
                fail(path, lineno, f"unsupported IDL construct: {line}")
            t = m.group("type")
            known = {s["name"] for s in structs}
            if t not in PRIMITIVES and t not in known:
                fail(path, lineno, f"unknown type {t}")
            current["fields"].append({
                "name": m.group("name"), "type": t, "n": int(m.group("n")) if m.group("n") else 0,
                "key": bool(m.group("key")), "doc": (m.group("doc") or "").strip()})
        else:
            fail(path, lineno, f"unexpected line: {line}")
    if module is None:
        fail(path, 1, "no module")
    names = {s["topic"]["name"] for s in structs if s["topic"]}
    for st in structs:
        if st["topic"] and st["topic"]["replaces"] and st["topic"]["replaces"] not in names:
            fail(path, 1, f"@topic {st['topic']['name']}: replaces= names no topic")
    return module, structs, list(nodes.values())


def topology(path):
    """The manifest: {"nodes": [{name, id, role, when}], "topics": [{name, writer, readers, rate}]}.
    A node's "when" is "" (in every flight) or the scenario key that puts it in one."""
    _, structs, nodes = parse(pathlib.Path(path))
    return {"nodes": nodes, "topics": [s["topic"] for s in structs if s["topic"]]}


def topology_hpp(structs, nodes):
    role = {"clock": "kClock", "node": "kNode", "tool": "kTool"}
    out = ["// Generated by idl/gen_bindings.py from the manifest in idl/blf_msgs.idl. Do not edit.",
           "#pragma once", "#include <cstdint>", "", "namespace blf::topology {", "",
           "enum class Role : std::uint8_t { kClock, kNode, kTool };",
           "enum class Rate : std::uint8_t { " + ", ".join(
               "k" + r.capitalize() for r in RATES) + " };", "",
           "struct NodeRow {", "  const char* name;", "  std::uint8_t id;  // ServiceStatus.service",
           "  Role role;", "  const char* when;  // \"\": every flight; else the scenario key",
           "};", "struct TopicRow {", "  const char* topic;",
           "  const char* writer;   // a node's name, or \"*\": any node",
           "  const char* readers;  // comma-separated node names (\"*\": every node), tools aside",
           "  Rate rate;",
           "  const char* replaces;  // a topic its readers stop reading while its writer flies",
           "  const char* peers;  // nodes that read it from the other vehicles (multi-vehicle)",
           "};", "", "inline constexpr NodeRow kNodeRows[] = {"]
    out += [f"    {{\"{n['name']}\", {n['id']}, Role::{role[n['role']]}, \"{n['when']}\"}},"
            for n in nodes]
    out += ["};", "inline constexpr TopicRow kTopicRows[] = {"]
    for s in structs:
        t = s["topic"]
        if t:
            out.append(f"    {{\"{t['name']}\", \"{t['writer']}\", \"{','.join(t['readers'])}\", "
                       f"Rate::k{t['rate'].capitalize()}, \"{t['replaces']}\", "
                       f"\"{','.join(t['peers'])}\"}},")
    out += ["};", "", "}  // namespace blf::topology"]
    return "\n".join(out) + "\n"


def cxx_type(f):
    base = PRIMITIVES.get(f["type"], f["type"])
    return f"std::array<{base}, {f['n']}>" if f["n"] else base


def messages_hpp(module, structs):
    out = ["// Generated by idl/gen_bindings.py from idl/blf_msgs.idl. Do not edit.",
           "#pragma once", "#include <array>", "#include <cstdint>", "",
           "namespace blf::msg {", ""]
    for s in structs:
        out.append(f"struct {s['name']} {{")
        for f in s["fields"]:
            doc = f"  // {'[key] ' if f['key'] else ''}{f['doc']}" if f["doc"] or f["key"] else ""
            out.append(f"  {cxx_type(f)} {f['name']}{{}};{doc}")
        out.append("};")
        out.append("")
    topics = [s for s in structs if s["topic"]]
    out.append("// X(Type, \"TopicName\") for every topic type.")
    out.append("#define BLF_FOR_EACH_TOPIC(X) \\")
    out.append(" \\\n".join(f"  X({s['name']}, \"{s['topic']['name']}\")" for s in topics))
    out.append("")
    out.append(f"inline constexpr const char* kIdlModule = \"{module}\";")
    out.append("")
    out.append("}  // namespace blf::msg")
    return "\n".join(out) + "\n"


def fastdds_hpp(module, structs):
    out = ["// Generated by idl/gen_bindings.py. Do not edit.",
           "// Conversions between blf::msg and the fastddsgen types.", "#pragma once",
           "#include \"blf_msgs.h\"", "#include \"messages.hpp\"", "", "namespace blf::fastdds {", ""]
    for s in structs:
        n, v = s["name"], f"::{module}::{s['name']}"
        out.append(f"inline void to_vendor(const msg::{n}& s, {v}& d) {{")
        for f in s["fields"]:
            if f["type"] in PRIMITIVES:
                out.append(f"  d.{f['name']}(s.{f['name']});")
            else:
                out.append(f"  to_vendor(s.{f['name']}, d.{f['name']}());")
        out.append("}")
        out.append(f"inline void from_vendor(const {v}& s, msg::{n}& d) {{")
        for f in s["fields"]:
            if f["type"] in PRIMITIVES:
                out.append(f"  d.{f['name']} = s.{f['name']}();")
            else:
                out.append(f"  from_vendor(s.{f['name']}(), d.{f['name']});")
        out.append("}")
        out.append("")
    out.append("}  // namespace blf::fastdds")
    return "\n".join(out) + "\n"


def cyclone_hpp(module, structs):
    out = ["// Generated by idl/gen_bindings.py. Do not edit.",
           "// Conversions between blf::msg and the idlc C types.", "#pragma once",
           "#include <algorithm>", "#include \"blf_msgs.h\"", "#include \"messages.hpp\"", "",
           "namespace blf::cyclone {", ""]
    for s in structs:
        n, v = s["name"], f"{module}_{s['name']}"
        for direction, (src, dst) in (("to_vendor", (f"msg::{n}", v)),
                                      ("from_vendor", (v, f"msg::{n}"))):
            out.append(f"inline void {direction}(const {src}& s, {dst}& d) {{")
            for f in s["fields"]:
                fn = f["name"]
                if f["type"] not in PRIMITIVES:
                    out.append(f"  {direction}(s.{fn}, d.{fn});")
                elif f["n"]:
                    out.append(f"  std::copy(std::begin(s.{fn}), std::end(s.{fn}), std::begin(d.{fn}));")
                else:
                    out.append(f"  d.{fn} = s.{fn};")
            out.append("}")
        if s["topic"]:
            out.append(f"inline const dds_topic_descriptor_t& descriptor(const msg::{n}*) {{ return {v}_desc; }}")
        out.append("")
    out.append("}  // namespace blf::cyclone")
    return "\n".join(out) + "\n"


def idl_text_hpp(module, structs, idl_source):
    """The IDL itself, for recordings: MCAP stores it as each channel's omgidl schema."""
    delim = "blfidl"
    if f"){delim}\"" in idl_source:
        sys.exit("idl text contains the raw-string delimiter")
    out = ["// Generated by idl/gen_bindings.py. Do not edit.", "#pragma once", "",
           "namespace blf::msg {", "",
           f"inline constexpr const char* kIdlText = R\"{delim}({idl_source}){delim}\";", "",
           "// X(Type, \"module::Type\") for every topic type: the DDS and omgidl type name.",
           "#define BLF_FOR_EACH_TOPIC_TYPE_NAME(X) \\"]
    topics = [s for s in structs if s["topic"]]
    out.append(" \\\n".join(f"  X({s['name']}, \"{module}::{s['name']}\")" for s in topics))
    out += ["", "}  // namespace blf::msg"]
    return "\n".join(out) + "\n"


SIZES = {"double": 8, "float": 4, "boolean": 1, "octet": 1, "short": 2, "unsigned short": 2,
         "long": 4, "unsigned long": 4, "long long": 8, "unsigned long long": 8}


def cdr_codec_hpp(module, structs):
    """XCDR1 (plain CDR) decoding of recorded payloads, encoding (tests and tools), and CSV
    columns, for every struct."""
    out = ["// Generated by idl/gen_bindings.py. Do not edit.",
           "// Decodes recorded payloads (XCDR1 = plain CDR, either byte order, after the 4-byte",
           "// encapsulation header) into blf::msg structs, and flattens them into CSV columns.",
           "#pragma once", "#include <ostream>", "#include <string>", "#include <vector>", "",
           "#include \"cdr_reader.hpp\"", "#include \"cdr_writer.hpp\"", "#include \"messages.hpp\"", "",
           "namespace blf::msg {", ""]
    for s in structs:
        n = s["name"]
        out.append(f"inline void decode(CdrReader& r, {n}& m) {{")
        for f in s["fields"]:
            if f["type"] not in PRIMITIVES:
                out.append(f"  decode(r, m.{f['name']});")
            elif f["n"]:
                out.append(f"  for (auto& v : m.{f['name']}) r.read(v);")
            else:
                out.append(f"  r.read(m.{f['name']});")
        out.append("}")
        out.append(f"inline void encode(CdrWriter& w, const {n}& m) {{")
        for f in s["fields"]:
            if f["type"] not in PRIMITIVES:
                out.append(f"  encode(w, m.{f['name']});")
            elif f["n"]:
                out.append(f"  for (const auto& v : m.{f['name']}) w.write(v);")
            else:
                out.append(f"  w.write(m.{f['name']});")
        out.append("}")
        out.append(f"inline void csv_header(const {n}*, const std::string& prefix, std::vector<std::string>& cols) {{")
        for f in s["fields"]:
            if f["type"] not in PRIMITIVES:
                out.append(f"  csv_header(static_cast<const {f['type']}*>(nullptr), prefix + \"{f['name']}.\", cols);")
            elif f["n"]:
                out.append(f"  for (int i = 0; i < {f['n']}; ++i) cols.push_back(prefix + \"{f['name']}[\" + std::to_string(i) + \"]\");")
            else:
                out.append(f"  cols.push_back(prefix + \"{f['name']}\");")
        out.append("}")
        out.append(f"inline void csv_row(const {n}& m, std::ostream& o) {{")
        for f in s["fields"]:
            if f["type"] not in PRIMITIVES:
                out.append(f"  csv_row(m.{f['name']}, o);")
            elif f["n"]:
                out.append(f"  for (const auto& v : m.{f['name']}) csv_value(o, v);")
            else:
                out.append(f"  csv_value(o, m.{f['name']});")
        out.append("}")
        out.append("")
    out.append("}  // namespace blf::msg")
    return "\n".join(out) + "\n"


def main():
    if len(sys.argv) != 3:
        sys.exit(__doc__)
    idl, outdir = pathlib.Path(sys.argv[1]), pathlib.Path(sys.argv[2])
    module, structs, nodes = parse(idl)
    outdir.mkdir(parents=True, exist_ok=True)
    for name, text in (("messages.hpp", messages_hpp(module, structs)),
                       ("fastdds_convert.hpp", fastdds_hpp(module, structs)),
                       ("cyclone_convert.hpp", cyclone_hpp(module, structs)),
                       ("idl_text.hpp", idl_text_hpp(module, structs, idl.read_text())),
                       ("cdr_codec.hpp", cdr_codec_hpp(module, structs)),
                       ("topology_table.hpp", topology_hpp(structs, nodes))):
        target = outdir / name
        if not target.exists() or target.read_text() != text:  # keep timestamps stable
            target.write_text(text)


if __name__ == "__main__":
    main()
