"""REP-2011 type hashes (RIHS01) from a ros2msg schema text (docs/ros2.md), written from the
standard's description: the type and every type it uses as {type_name, fields: [{name, type:
{type_id, capacity, string_capacity, nested_type_name}}]}, referenced types sorted by name, as
JSON with ", " and ": " separators, then SHA-256. Field type ids are those of
type_description_interfaces/msg/FieldType (nested 1, int8 2 ... string 17; +48 for a fixed array,
+144 for an unbounded sequence). Default values and constants take no part."""
import hashlib
import json
import re

PRIMITIVE_IDS = {"int8": 2, "uint8": 3, "int16": 4, "uint16": 5, "int32": 6, "uint32": 7,
                 "int64": 8, "uint64": 9, "float32": 10, "float64": 11, "char": 13, "bool": 15,
                 "byte": 16, "string": 17, "wstring": 18}


def _field_type(text):
    size, sequence = 0, False
    m = re.fullmatch(r"(.*?)\[(\d*)\]", text)
    if m:
        text = m.group(1)
        size, sequence = (int(m.group(2)), False) if m.group(2) else (0, True)
    if text in PRIMITIVE_IDS:
        base, nested = PRIMITIVE_IDS[text], ""
    else:
        pkg, name = text.split("/")
        base, nested = 1, f"{pkg}/msg/{name}"
    return {"type_id": base + (48 if size else 0) + (144 if sequence else 0),
            "capacity": size, "string_capacity": 0, "nested_type_name": nested}


def _describe(type_name, body):
    fields = []
    for line in body.splitlines():
        words = line.split("#")[0].split()
        if len(words) < 2 or "=" in words[1]:  # blank, comment or constant
            continue
        fields.append({"name": words[1], "type": _field_type(words[0])})
    return {"type_name": type_name, "fields": fields}


def rihs01(type_name, schema):
    """The hash of `type_name` ("pkg/msg/Type") whose ros2msg schema text is `schema`."""
    parts = re.split(r"\n?={80}\nMSG: ", schema)
    types = {type_name: _describe(type_name, parts[0])}
    for part in parts[1:]:
        name, _, body = part.partition("\n")
        pkg, short = name.strip().split("/")
        types[f"{pkg}/msg/{short}"] = _describe(f"{pkg}/msg/{short}", body)
    used, queue = set(), [type_name]
    while queue:
        for f in types[queue.pop()]["fields"]:
            nested = f["type"]["nested_type_name"]
            if nested and nested not in used:
                used.add(nested)
                queue.append(nested)
    doc = {"type_description": types[type_name],
           "referenced_type_descriptions": [types[t] for t in sorted(used)]}
    text = json.dumps(doc, ensure_ascii=True, allow_nan=False, indent=None,
                      separators=(", ", ": "), sort_keys=False)
    return "RIHS01_" + hashlib.sha256(text.encode("utf-8")).hexdigest()
