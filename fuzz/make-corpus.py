#!/usr/bin/env python3
# SPDX-License-Identifier: GPL-3.0-or-later
"""Writes the seed corpus of the fuzz targets, fuzz/corpus/<target>/: small
valid files made here (a tetrahedron, a cube, a quad, a hexagon, ...), in
every format and variant the readers take. Deterministic: run it again
after a change and commit what differs.

    python3 fuzz/make-corpus.py [OUT_DIR]     (default: fuzz/corpus)
"""
import base64
import json
import math
import os
import shutil
import struct
import sys

# ---------------------------------------------------------------- shapes
TETRA_V = [(0, 0, 0), (1, 0, 0), (0, 1, 0), (0, 0, 1)]
TETRA_F = [(0, 2, 1), (0, 1, 3), (0, 3, 2), (1, 2, 3)]
CUBE_V = [(0, 0, 0), (1, 0, 0), (1, 1, 0), (0, 1, 0), (0, 0, 1), (1, 0, 1), (1, 1, 1), (0, 1, 1)]
CUBE_QUADS = [(0, 3, 2, 1), (4, 5, 6, 7), (0, 1, 5, 4), (1, 2, 6, 5), (2, 3, 7, 6), (3, 0, 4, 7)]
QUAD_V = [(0, 0, 0), (1, 0, 0), (1, 1, 0), (0, 1, 0)]
QUAD_F = [(0, 1, 2, 3)]
HEX_V = [(math.cos(k * math.pi / 3), math.sin(k * math.pi / 3), 0) for k in range(6)]
HEX_F = [tuple(range(6))]


def triangles(faces):
    return [(f[0], f[i], f[i + 1]) for f in faces for i in range(1, len(f) - 1)]


def octahedron():
    v = [(1, 0, 0), (-1, 0, 0), (0, 1, 0), (0, -1, 0), (0, 0, 1), (0, 0, -1)]
    f = [(0, 2, 4), (2, 1, 4), (1, 3, 4), (3, 0, 4), (2, 0, 5), (1, 2, 5), (3, 1, 5), (0, 3, 5)]
    return v, f


def icosahedron():
    t = (1 + 5 ** 0.5) / 2
    v = [(-1, t, 0), (1, t, 0), (-1, -t, 0), (1, -t, 0), (0, -1, t), (0, 1, t), (0, -1, -t), (0, 1, -t),
         (t, 0, -1), (t, 0, 1), (-t, 0, -1), (-t, 0, 1)]
    f = [(0, 11, 5), (0, 5, 1), (0, 1, 7), (0, 7, 10), (0, 10, 11), (1, 5, 9), (5, 11, 4), (11, 10, 2),
         (10, 7, 6), (7, 1, 8), (3, 9, 4), (3, 4, 2), (3, 2, 6), (3, 6, 8), (3, 8, 9), (4, 9, 5),
         (2, 4, 11), (6, 2, 10), (8, 6, 7), (9, 8, 1)]
    return v, f


def grid(n):
    """A flat n x n grid of squares, two triangles each."""
    v = [(i, j, 0.1 * ((i * 7 + j * 3) % 5)) for i in range(n + 1) for j in range(n + 1)]
    f = []
    for i in range(n):
        for j in range(n):
            a, b, c, d = i * (n + 1) + j, (i + 1) * (n + 1) + j, (i + 1) * (n + 1) + j + 1, i * (n + 1) + j + 1
            f += [(a, b, c), (a, c, d)]
    return v, f


def num(x):
    return repr(float(x)) if x != int(x) else str(int(x))


# ---------------------------------------------------------------- writers
def off(v, f, head="OFF", counts_on_head=False, comment=False):
    out = []
    if comment:
        out.append("# written by make-corpus.py")
    counts = f"{len(v)} {len(f)} 0"
    out += [f"{head} {counts}"] if counts_on_head else [head, counts]
    out += [" ".join(num(c) for c in p) for p in v]
    out += [f"{len(x)} " + " ".join(map(str, x)) for x in f]
    return ("\n".join(out) + "\n").encode()


def obj(v, f, extras=False, negative=False):
    out = ["# written by make-corpus.py", "o shape"] if extras else []
    out += ["v " + " ".join(num(c) for c in p) for p in v]
    if extras:
        out += ["vt 0 0", "vn 0 0 1", "g part", "usemtl none", "s 1"]
    for x in f:
        if negative:
            out.append("f " + " ".join(str(i - len(v)) for i in x))
        elif extras:
            out.append("f " + " ".join(f"{i + 1}/1/1" for i in x))
        else:
            out.append("f " + " ".join(str(i + 1) for i in x))
    return ("\n".join(out) + "\n").encode()


def ply_ascii(v, f, extras=False):
    out = ["ply", "format ascii 1.0", "comment written by make-corpus.py", f"element vertex {len(v)}",
           "property float x", "property float y", "property float z"]
    if extras:
        out += ["property uchar red", "property uchar green", "property uchar blue"]
    out += [f"element face {len(f)}", "property list uchar int vertex_indices"]
    if extras:
        out += ["property float quality", "element edge 1", "property int vertex1", "property int vertex2"]
    out.append("end_header")
    out += [" ".join(num(c) for c in p) + (" 255 0 0" if extras else "") for p in v]
    out += [f"{len(x)} " + " ".join(map(str, x)) + (" 0.5" if extras else "") for x in f]
    if extras:
        out.append("0 1")
    return ("\n".join(out) + "\n").encode()


def ply_binary(v, f, big=False, coord="float", count="uchar", index="int", extras=False):
    codes = {"char": "b", "uchar": "B", "short": "h", "ushort": "H", "int": "i", "uint": "I",
             "float": "f", "double": "d", "int8": "b", "uint8": "B", "int16": "h", "uint16": "H",
             "int32": "i", "uint32": "I", "float32": "f", "float64": "d"}
    e = ">" if big else "<"
    head = ["ply", f"format binary_{'big' if big else 'little'}_endian 1.0", f"element vertex {len(v)}",
            f"property {coord} x", f"property {coord} y", f"property {coord} z"]
    if extras:
        head += ["property uchar red", "property uchar green", "property uchar blue"]
    head += [f"element face {len(f)}", f"property list {count} {index} vertex_index"]
    if extras:
        head += ["property list uchar float texcoord"]
    head.append("end_header")
    body = b""
    for p in v:
        body += struct.pack(e + codes[coord] * 3, *p)
        if extras:
            body += struct.pack(e + "BBB", 0, 128, 255)
    for x in f:
        body += struct.pack(e + codes[count], len(x)) + struct.pack(e + codes[index] * len(x), *x)
        if extras:
            body += struct.pack(e + "B2f", 2, 0.25, 0.75)
    return ("\n".join(head) + "\n").encode() + body


def normal(a, b, c):
    u = [b[i] - a[i] for i in range(3)]
    w = [c[i] - a[i] for i in range(3)]
    n = [u[1] * w[2] - u[2] * w[1], u[2] * w[0] - u[0] * w[2], u[0] * w[1] - u[1] * w[0]]
    length = math.sqrt(sum(x * x for x in n)) or 1
    return [x / length for x in n]


def stl_ascii(v, f):
    out = ["solid corpus"]
    for t in triangles(f):
        n = normal(*(v[i] for i in t))
        out += [f"facet normal {' '.join(num(x) for x in n)}", " outer loop"]
        out += [f"  vertex {' '.join(num(c) for c in v[i])}" for i in t]
        out += [" endloop", "endfacet"]
    out.append("endsolid corpus")
    return ("\n".join(out) + "\n").encode()


def stl_binary(v, f):
    tris = triangles(f)
    out = b"binary STL written by make-corpus.py".ljust(80, b"\0") + struct.pack("<I", len(tris))
    for t in tris:
        out += struct.pack("<3f", *normal(*(v[i] for i in t)))
        for i in t:
            out += struct.pack("<3f", *v[i])
        out += b"\0\0"
    return out


def gltf_model(v, f, index_type=5123, mode=4, nodes=None, indices=None):
    """A glTF model (dict) and its one buffer (bytes): positions as floats,
    indices as unsigned shorts (5123) or ints (5125), or none; `indices`
    replaces the corners of f's triangles (for strips and fans)."""
    pos = b"".join(struct.pack("<3f", *p) for p in v)
    tris = triangles(f)
    flat = indices if indices is not None else [i for t in tris for i in t]
    buffer = pos
    views = [{"buffer": 0, "byteOffset": 0, "byteLength": len(pos), "target": 34962}]
    lo = [min(p[i] for p in v) for i in range(3)]
    hi = [max(p[i] for p in v) for i in range(3)]
    accessors = [{"bufferView": 0, "componentType": 5126, "count": len(v), "type": "VEC3", "min": lo, "max": hi}]
    primitive = {"attributes": {"POSITION": 0}, "mode": mode}
    if index_type:
        fmt = "H" if index_type == 5123 else "I"
        ind = struct.pack("<%d%s" % (len(flat), fmt), *flat)
        while len(buffer) % 4:
            buffer += b"\0"
        views.append({"buffer": 0, "byteOffset": len(buffer), "byteLength": len(ind), "target": 34963})
        buffer += ind
        accessors.append({"bufferView": 1, "componentType": index_type, "count": len(flat), "type": "SCALAR"})
        primitive["indices"] = 1
    while len(buffer) % 4:
        buffer += b"\0"
    model = {"asset": {"version": "2.0", "generator": "make-corpus.py"}, "scene": 0,
             "scenes": [{"nodes": [0]}], "nodes": nodes or [{"mesh": 0}],
             "meshes": [{"primitives": [primitive]}], "buffers": [{"byteLength": len(buffer)}],
             "bufferViews": views, "accessors": accessors}
    return model, buffer


def gltf(v, f, **kw):
    model, buffer = gltf_model(v, f, **kw)
    model["buffers"][0]["uri"] = "data:application/octet-stream;base64," + base64.b64encode(buffer).decode()
    return json.dumps(model, indent=1).encode()


def glb(v, f, **kw):
    model, buffer = gltf_model(v, f, **kw)
    js = json.dumps(model, separators=(",", ":")).encode()
    while len(js) % 4:
        js += b" "
    chunks = struct.pack("<I4s", len(js), b"JSON") + js + struct.pack("<I4s", len(buffer), b"BIN\0") + buffer
    return struct.pack("<4sII", b"glTF", 2, 12 + len(chunks)) + chunks


# ---------------------------------------------------------------- corpus
def corpus():
    ov, of = octahedron()
    iv, if_ = icosahedron()
    gv, gf = grid(3)
    two_nodes = [{"children": [1, 2]}, {"mesh": 0, "translation": [2, 0, 0]},
                 {"mesh": 0, "scale": [-1, 1, 1], "rotation": [0, 0, 0.7071068, 0.7071068]}]
    return {
        "off": {
            "tetra.off": off(TETRA_V, TETRA_F),
            "cube-quads.off": off(CUBE_V, CUBE_QUADS, counts_on_head=True),
            "quad.off": off(QUAD_V, QUAD_F, comment=True),
            "hexagon.off": off(HEX_V, HEX_F, head="COFF"),
        },
        "obj": {
            "tetra.obj": obj(TETRA_V, TETRA_F),
            "cube-quads.obj": obj(CUBE_V, CUBE_QUADS, extras=True),
            "quad-negative.obj": obj(QUAD_V, QUAD_F, negative=True),
            "hexagon.obj": obj(HEX_V, HEX_F),
        },
        "ply_ascii": {
            "tetra.ply": ply_ascii(TETRA_V, TETRA_F),
            "cube-quads.ply": ply_ascii(CUBE_V, CUBE_QUADS, extras=True),
            "hexagon.ply": ply_ascii(HEX_V, HEX_F),
        },
        "ply_binary": {
            "tetra-le.ply": ply_binary(TETRA_V, TETRA_F),
            "tetra-be.ply": ply_binary(TETRA_V, TETRA_F, big=True),
            "cube-quads-double.ply": ply_binary(CUBE_V, CUBE_QUADS, coord="double", count="uint8", index="uint32",
                                                extras=True),
            "quad-short-be.ply": ply_binary(QUAD_V, QUAD_F, big=True, coord="float64", count="ushort",
                                            index="short"),
        },
        "stl_ascii": {
            "tetra.stl": stl_ascii(TETRA_V, TETRA_F),
            "cube.stl": stl_ascii(CUBE_V, CUBE_QUADS),
        },
        "stl_binary": {
            "tetra.stl": stl_binary(TETRA_V, TETRA_F),
            "cube.stl": stl_binary(CUBE_V, CUBE_QUADS),
        },
        "gltf": {
            "tetra.gltf": gltf(TETRA_V, TETRA_F),
            "cube-uint-nodes.gltf": gltf(CUBE_V, CUBE_QUADS, index_type=5125, nodes=two_nodes),
            "quad-no-indices.gltf": gltf([QUAD_V[i] for t in triangles(QUAD_F) for i in t],
                                         [(0, 1, 2), (3, 4, 5)], index_type=0),
            "hexagon-fan.gltf": gltf(HEX_V, [], mode=6, indices=list(range(6))),
        },
        "glb": {
            "tetra.glb": glb(TETRA_V, TETRA_F),
            "cube-nodes.glb": glb(CUBE_V, CUBE_QUADS, nodes=two_nodes),
            "strip.glb": glb(gv, [], mode=5, indices=[0, 4, 1, 5, 2, 6, 3, 7]),
        },
        "describe": {
            "tetra.off": off(TETRA_V, TETRA_F),
            "cube-quads.off": off(CUBE_V, CUBE_QUADS),
            "octahedron.off": off(ov, of),
            "icosahedron.off": off(iv, if_),
            "grid.off": off(gv, gf),
        },
    }


def main():
    root = sys.argv[1] if len(sys.argv) > 1 else os.path.join(os.path.dirname(os.path.abspath(__file__)), "corpus")
    for target, files in corpus().items():
        folder = os.path.join(root, target)
        shutil.rmtree(folder, ignore_errors=True)
        os.makedirs(folder)
        for name, data in files.items():
            with open(os.path.join(folder, name), "wb") as out:
                out.write(data)
    print(f"make-corpus: wrote {sum(len(f) for f in corpus().values())} files in {root}")


if __name__ == "__main__":
    main()
