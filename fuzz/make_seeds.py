#!/usr/bin/env python3
"""Writes fuzz/corpus/<harness>/: per reader, small valid files and one file per bad-input class
(empty, truncated, wrong type, missing key, NaN/inf spelt as JSON can (1e999), non-rigid pose, huge
counts, unknown keys). Run from the repository root with /usr/bin/python3 (needs PIL and numpy);
the output is committed, so rerun only to change the seeds."""
import copy, io, json, os, shutil, struct, sys

import numpy as np
from PIL import Image

root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
out = os.path.join(root, "fuzz", "corpus")


def put(harness, name, data):
    d = os.path.join(out, harness)
    os.makedirs(d, exist_ok=True)
    with open(os.path.join(d, name), "wb") as f:
        f.write(data if isinstance(data, bytes) else data.encode())


def variants(harness, valid, ext):
    """The valid text, its truncations and the generic bad classes."""
    put(harness, "valid" + ext, valid)
    put(harness, "empty" + ext, b"")
    put(harness, "half" + ext, valid[: len(valid) // 2])
    put(harness, "cut300" + ext, valid[:300])
    put(harness, "garbage" + ext, b"\x00\xff\x7f not a file at all \x01")


def json_variants(harness, valid, mutations, ext=".json"):
    text = json.dumps(valid, indent=1)
    variants(harness, text, ext)
    put(harness, "array" + ext, "[1, 2, 3]")
    put(harness, "number" + ext, "42")
    for name, fn in mutations.items():
        j = copy.deepcopy(valid)
        t = fn(j)
        put(harness, name + ext, t if isinstance(t, str) else json.dumps(j))


I4 = [[1.0, 0, 0, 0], [0, 1.0, 0, 0], [0, 0, 1.0, 0.3], [0, 0, 0, 1.0]]


def inf(j, path):
    """The JSON with the number at `path` replaced by 1e999 (parsed as infinity)."""
    node = j
    for k in path[:-1]:
        node = node[k]
    node[path[-1]] = "@INF@"
    return json.dumps(j).replace('"@INF@"', "1e999")


# capture.json
camera = {"id": "cam0", "fx": 30.0, "fy": 30.0, "cx": 15.5, "cy": 11.5, "width": 32, "height": 24,
          "T_table_cam": [[0, 0, -1, 0.5], [1, 0, 0, 0], [0, -1, 0, 0.2], [0, 0, 0, 1]]}
capture = {"depth_scale": 0.001, "T_table_obj": I4, "cameras": [camera],
           "frames": [{"camera": "cam0", "turntable_deg": a, "rgb": "rgb/cam0_%03d.png" % i,
                       "depth": "depth/cam0_%03d.png" % i, "mask": "mask/cam0_%03d.png" % i}
                      for i, a in enumerate([0.0, 180.0])]}
json_variants("capture", capture, {
    "inf_fx": lambda j: inf(j, ["cameras", 0, "fx"]),
    "inf_pose": lambda j: inf(j, ["cameras", 0, "T_table_cam", 0, 3]),
    "inf_turntable": lambda j: inf(j, ["frames", 0, "turntable_deg"]),
    "inf_depth_scale": lambda j: inf(j, ["depth_scale"]),
    "huge_cx": lambda j: j["cameras"][0].update(cx=1e300),
    "zero_fx": lambda j: j["cameras"][0].update(fx=0),
    "sheared_pose": lambda j: j["T_table_obj"][0].__setitem__(1, 0.3),
    "pose_3x4": lambda j: j.update(T_table_obj=I4[:3]),
    "unknown_camera": lambda j: j["frames"][0].update(camera="cam9"),
    "no_frames": lambda j: j.update(frames=[]),
    "string_width": lambda j: j["cameras"][0].update(width="32"),
    "negative_size": lambda j: j["cameras"][0].update(width=-32),
    "huge_size": lambda j: j["cameras"][0].update(width=2**31 - 1, height=2**31 - 1),
    # A float beyond int's range reached nlohmann's get<int> (undefined behaviour; found by fuzz_capture
    # in an hour's run), and an integer beyond it wrapped to a valid size (now both rejected).
    "float_size": lambda j: j["cameras"][0].update(height=7.8e33),
    "fractional_size": lambda j: j["cameras"][0].update(width=32.5),
    "wrapping_size": lambda j: j["cameras"][0].update(width=2**32 + 32),
    "twice_camera": lambda j: j["cameras"].append(copy.deepcopy(j["cameras"][0])),
})

# grasps.json, exemplar.json
grasp = {"T_obj_grasp": [[0, 1.0, 0, 0.0], [1.0, 0, 0, 0.0], [0, 0, -1.0, 0.05], [0, 0, 0, 1.0]],
         "width_m": 0.06, "quality": {"force_closure": True, "epsilon": 0.1}, "found_by": "anneal"}
grasps = {"gripper": "robotiq_2f85", "object": "box", "grasps": [grasp, copy.deepcopy(grasp)]}
grasp_mutations = {
    "inf_width": lambda j: inf(j, ["grasps", 0, "width_m"]),
    "negative_width": lambda j: j["grasps"][0].update(width_m=-0.01),
    "inf_pose": lambda j: inf(j, ["grasps", 1, "T_obj_grasp", 2, 3]),
    "scaled_rotation": lambda j: j["grasps"][0]["T_obj_grasp"][0].__setitem__(1, 2.0),
    "reflection": lambda j: j["grasps"][0]["T_obj_grasp"][2].__setitem__(2, 1.0),
    "no_pose": lambda j: j["grasps"][0].pop("T_obj_grasp"),
    "grasps_object": lambda j: j.update(grasps={"a": 1}),
    "no_grasps": lambda j: j.update(grasps=[]),
    "pose_strings": lambda j: j["grasps"][0].update(T_obj_grasp=[["1"] * 4] * 4),
}
json_variants("grasps", grasps, grasp_mutations)
exemplar = {"rule": "box", "object": "box", "gripper": "robotiq_2f85", "grasp": grasp}
json_variants("exemplar", exemplar, {
    "inf_width": lambda j: inf(j, ["grasp", "width_m"]),
    "scaled_rotation": lambda j: j["grasp"]["T_obj_grasp"][0].__setitem__(1, 2.0),
    "no_grasp": lambda j: j.pop("grasp"),
    "grasp_list": lambda j: j.update(grasp=[grasp]),
    "rule_number": lambda j: j.update(rule=3),
})

# sim.json for the harness's fixed two grasps
sim = {"object": "box", "results": [{"index": i, "lifted_m": 0.2, "reason": "", "slip_m": 0.001, "success": True,
                                     "width_m": 0.06} for i in range(2)],
       "settings": {"gripper": "robotiq_2f85", "mass_kg": 0.3, "options": {"object_friction": "0.8"}}}
json_variants("sim_json", sim, {
    "inf_mass": lambda j: inf(j, ["settings", "mass_kg"]),
    "mass_string_word": lambda j: j["settings"].update(mass_kg="heavy"),
    "friction_word": lambda j: j["settings"]["options"].update(object_friction="slippery"),
    "friction_huge": lambda j: j["settings"]["options"].update(object_friction="1e999"),
    "three_results": lambda j: j["results"].append(copy.deepcopy(j["results"][0])),
    "index_order": lambda j: j["results"][0].update(index=1),
    "success_number": lambda j: j["results"][0].update(success=1),
    "other_gripper": lambda j: j["settings"].update(gripper="franka_panda"),
    "index_float": lambda j: j["results"][0].update(index=0.5),
})

# manifest.jsonl: the committed runtime fixture's first lines, and bad lines
with open(os.path.join(root, "tests/fixtures/runtime/labels/box_a/labels/manifest.jsonl")) as f:
    lines = f.read().splitlines()[:2]
valid = "\n".join(lines) + "\n"
variants("manifest", valid, ".jsonl")
first = json.loads(lines[0])
for name, fn in {
    "inf_pose": lambda j: inf(j, ["T_cam_obj", 0, 3]),
    "inf_fx": lambda j: inf(j, ["intrinsics", "fx"]),
    "scaled_rotation": lambda j: j["T_cam_grasp"][1].__setitem__(1, 3.0),
    "no_id": lambda j: j.pop("id"),
    "id_object": lambda j: j.update(id={"a": [1]}),
    "label12_short": lambda j: j.update(label12=[0.0] * 5),
    "label12_inf": lambda j: inf(j, ["label12", 0]) if "label12" in j else json.dumps(j),
    "depth_scale_zero": lambda j: j.update(depth_scale=0),
}.items():
    j = copy.deepcopy(first)
    t = fn(j)
    put("manifest", name + ".jsonl", (t if isinstance(t, str) else json.dumps(j)) + "\n")
put("manifest", "duplicate_id.jsonl", lines[0] + "\n" + lines[0] + "\n")
put("manifest", "blank_lines.jsonl", "\n\n" + lines[0] + "\n\n")

# YAML files: the shipped configs, truncated and with wrong types
for harness, files in {"gripper": ["configs/grippers/robotiq_2f85.yaml", "configs/grippers/franka_panda.yaml"],
                       "category": ["configs/categories/box.yaml", "configs/categories/mug.yaml",
                                    "configs/categories/shoe.yaml"],
                       "rig": ["configs/rigs/turntable_3x_d435.yaml", "configs/rigs/bigbird_5x_carmine.yaml"],
                       "object_spec": ["configs/objects/ycb_boxes.yaml", "configs/objects/families.yaml"]}.items():
    for i, path in enumerate(files):
        with open(os.path.join(root, path)) as f:
            text = f.read()
        stem = os.path.splitext(os.path.basename(path))[0]
        put(harness, stem + ".yaml", text)
        if i == 0:
            variants(harness, text, ".yaml")
            put(harness, "list.yaml", "- 1\n- 2\n")
            put(harness, "scalar.yaml", "just words\n")
            put(harness, "inf_values.yaml", text.replace(": 0.", ": .inf # ").replace(": 1", ": .nan # "))
            put(harness, "anchors.yaml", "a: &a [*a]\n")
            put(harness, "unknown_key.yaml", text + "\nno_such_key_here: 3\n")
            put(harness, "negatives.yaml", text.replace(": 0.", ": -0.").replace(": 1", ": -1"))

# weights contract JSON: the committed fixtures
for name in ["gpnet", "srnet"]:
    with open(os.path.join(root, "tests/fixtures/runtime/weights", name + ".json")) as f:
        contract = json.load(f)
    if name == "gpnet":
        json_variants("weights", contract, {
            "drop_first_key": lambda j: j.pop(next(iter(j))),
            "all_strings": lambda j: json.dumps({k: str(v) for k, v in j.items()}),
            "all_negative": lambda j: json.dumps({k: (-1 if isinstance(v, (int, float)) else v) for k, v in j.items()}),
            "all_inf": lambda j: json.dumps({k: v for k, v in j.items()}).replace(": 0", ": 1e999"),
            # A mask threshold of 2.2e89 reached nlohmann's get<int> (fuzz_weights, an hour's run).
            "float_mask_threshold": lambda j: j["inputs"][-1].update(mask_threshold=2.2e89),
        })
    put("weights", name + "_valid.json", json.dumps(contract, indent=1))
    if name == "srnet":
        # Layer widths whose products overflow an int (found by reading the reader, now rejected).
        j = copy.deepcopy(contract)
        j["mlp"]["layers"] = [3, 70000, 70000, 3]
        put("weights", "mlp_overflow.json", json.dumps(j))
        j["mlp"]["layers"] = [3, 0, 3]
        j["output"]["size"] = 3
        put("weights", "mlp_zero_width.json", json.dumps(j))
        j = copy.deepcopy(contract)
        j["mlp"]["layers"] = [3, 1e40, 3]
        put("weights", "float_mlp_width.json", json.dumps(j))

# ONNX graph signatures (ReadOnnxSignature): protobuf written field by field, a graph with two image
# inputs, one initializer listed as an input too (old exporters do that) and a 12-vector output.
def varint(n):
    b = b""
    while True:
        byte = n & 0x7F
        n >>= 7
        if n:
            b += bytes([byte | 0x80])
        else:
            return b + bytes([byte])

def field(num, payload):
    """A length-delimited field (wire type 2)."""
    return varint(num << 3 | 2) + varint(len(payload)) + payload

def value_info(name, dims):
    shape = b"".join(field(1, varint(1 << 3 | 0) + varint(d)) for d in dims)
    tensor = varint(1 << 3 | 0) + varint(1) + field(2, shape)  # elem_type FLOAT, shape
    return field(1, name.encode()) + field(2, field(1, tensor))

graph = (field(5, field(8, b"fc.weight")) + field(11, value_info("gray", [1, 1, 8, 8])) +
         field(11, value_info("depth", [1, 1, 8, 8])) + field(11, value_info("fc.weight", [12, 64])) +
         field(12, value_info("pose", [1, 12])))
model = varint(1 << 3 | 0) + varint(7) + field(7, graph)  # ir_version 7, graph
variants("onnx", model, ".onnx")
put("onnx", "no_outputs.onnx", varint(1 << 3 | 0) + varint(7) + field(7, field(11, value_info("gray", [1, 1, 8, 8]))))
put("onnx", "no_graph.onnx", varint(1 << 3 | 0) + varint(7))
put("onnx", "huge_length.onnx", varint(7 << 3 | 2) + varint(1 << 40) + graph[:16])
put("onnx", "fixed64_at_end.onnx", model + varint(9 << 3 | 1) + b"\x01\x02")
put("onnx", "fixed32_at_end.onnx", model + varint(9 << 3 | 5) + b"\x01")
put("onnx", "endless_varint.onnx", b"\xff" * 12)
# BOP import: the first byte picks the file (0 scene_camera.json, 1 scene_gt.json, 2 models_info.json)
# that the rest replaces in the harness's one-image dataset (fuzz_bop.cc).
bop = [{"0": {"cam_K": [30, 0, 15.5, 0, 30, 11.5, 0, 0, 1], "depth_scale": 0.1}},
       {"0": [{"obj_id": 1, "cam_R_m2c": [1, 0, 0, 0, 1, 0, 0, 0, 1], "cam_t_m2c": [0, 0, 500]}]},
       {"1": {"diameter": 60, "min_x": -30, "min_y": -30, "min_z": -30, "size_x": 60, "size_y": 60,
              "size_z": 60, "symmetries_continuous": [{"axis": [0, 0, 1], "offset": [0, 0, 0]}],
              "symmetries_discrete": [[-1, 0, 0, 0, 0, -1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1]]}}]
for k, (name, j) in enumerate(zip(["camera", "gt", "models"], bop)):
    text = json.dumps(j, indent=1).encode()
    sel = bytes([k])
    put("bop", name + "_valid.json", sel + text)
    put("bop", name + "_half.json", sel + text[: len(text) // 2])
    put("bop", name + "_python_nan.json", sel + text.replace(b"500", b"NaN").replace(b"60", b"-Infinity"))
    put("bop", name + "_array.json", sel + b"[1, 2]")
    put("bop", name + "_huge_key.json", sel + text.replace(b'"0"', b'"99999999999999999999"').replace(b'"1"', b'"1e9"'))
put("bop", "gt_not_rotation.json", b"\x01" + json.dumps({"0": [{"obj_id": 1, "cam_R_m2c": [2, 0, 0, 0, 1, 0, 0, 0, 1],
                                                              "cam_t_m2c": [0, 0, 500]}]}).encode())
put("bop", "camera_not_pinhole.json", b"\x00" + json.dumps({"0": {"cam_K": [30, 1, 15.5, 0, 30, 11.5, 0, 0, 2],
                                                                "depth_scale": 0.1}}).encode())
with open(os.path.join(root, "tests/fixtures/runtime/weights/gpnet.onnx"), "rb") as f:
    put("onnx", "gpnet_head4k.onnx", f.read(4096))

# PNGs of the harness's 32 x 24 camera
def png(array, **kw):
    b = io.BytesIO()
    Image.fromarray(array).save(b, format="PNG", **kw)
    return b.getvalue()

yy, xx = np.mgrid[0:24, 0:32]
depth = (400 + 3 * xx + yy).astype(np.uint16)
mask = (((xx - 16) ** 2 + (yy - 12) ** 2) < 40).astype(np.uint8) * 255
for harness, good, other in [("depth_png", png(depth), png(mask)), ("mask_png", png(mask), png(depth))]:
    variants(harness, good, ".png")
    put(harness, "other_type.png", other)
    put(harness, "rgb.png", png(np.zeros((24, 32, 3), np.uint8)))
    put(harness, "wrong_size.png", png(np.zeros((12, 16), np.uint16 if harness == "depth_png" else np.uint8)))
    put(harness, "zeros.png", png(np.zeros((24, 32), np.uint16 if harness == "depth_png" else np.uint8)))
    put(harness, "one_pixel.png", png(np.pad(np.full((1, 1), 255, np.uint8), ((0, 23), (0, 31)))))
    put(harness, "jpeg_bytes.png", b"\xff\xd8\xff\xe0" + good[4:])
    # A DICOM preamble: imdecode gave it to GDCM, whose assertion aborted (found by mask_png).
    put(harness, "dicom_preamble.png", b"\x89" + b"\xff" * 127 + b"DICM\x1a")

# Meshes: a 5 cm box of quads (ASCII PLY), binary PLY and STL, OBJ; the bad classes of each
V = [(x, y, z) for x in (0, .05) for y in (0, .05) for z in (0, .05)]
Q = [(0, 2, 3, 1), (4, 5, 7, 6), (0, 1, 5, 4), (2, 6, 7, 3), (0, 4, 6, 2), (1, 3, 7, 5)]
T = [t for q in Q for t in ((q[0], q[1], q[2]), (q[0], q[2], q[3]))]
head = ("ply\nformat ascii 1.0\nelement vertex 8\nproperty float x\nproperty float y\nproperty float z\n"
        "element face 6\nproperty list uchar int vertex_indices\nend_header\n")
ply = head + "".join("%g %g %g\n" % v for v in V) + "".join("4 %d %d %d %d\n" % q for q in Q)
variants("mesh_ply", ply, ".ply")
put("mesh_ply", "index_out_of_range.ply", ply.replace("4 1 3 7 5", "4 1 3 7 99"))
put("mesh_ply", "negative_index.ply", ply.replace("4 1 3 7 5", "4 1 3 7 -1"))
put("mesh_ply", "nan_vertex.ply", ply.replace("0.05 0.05 0.05", "nan 0.05 0.05"))
put("mesh_ply", "huge_count.ply", ply.replace("element vertex 8", "element vertex 4000000000"))
put("mesh_ply", "big_polygon.ply", ply.replace("4 1 3 7 5", "255 " + " ".join(["1", "3", "7", "5"] * 64)[:-2]))
put("mesh_ply", "flat.ply", head.replace("vertex 8", "vertex 4").replace("face 6", "face 1")
    + "0 0 0\n1 0 0\n1 1 0\n0 1 0\n4 0 1 2 3\n")
bply = (head.replace("ascii", "binary_little_endian").encode()
        + b"".join(struct.pack("<3f", *v) for v in V)
        + b"".join(struct.pack("<B4i", 4, *q) for q in Q))
# An element declared twice: assimp sized the faces by the first and wrote the second's past them (found
# by mesh_ply; valgrind saw the writes inside libassimp): the cube's faces declared as one, then as six.
face = "element face 6\nproperty list uchar int vertex_indices\n"
put("mesh_ply", "element_declared_twice.ply", head.replace(face, face.replace("6", "1") + face) + ply[len(head):]
    + "4 0 2 3 1\n")
put("mesh_ply", "binary.ply", bply)
put("mesh_ply", "binary_cut.ply", bply[:200])
obj = "".join("v %g %g %g\n" % v for v in V) + "".join("f %d %d %d %d\n" % tuple(i + 1 for i in q) for q in Q)
variants("mesh_obj", obj, ".obj")
put("mesh_obj", "index_out_of_range.obj", obj + "f 1 2 99\n")
put("mesh_obj", "negative_relative.obj", obj + "f -1 -2 -30\n")
put("mesh_obj", "zero_index.obj", obj + "f 0 1 2\n")
put("mesh_obj", "nan_vertex.obj", obj.replace("v 0.05 0.05 0.05", "v nan 0.05 0.05"))
put("mesh_obj", "lines_points.obj", obj + "l 1 2\np 3\n")
put("mesh_obj", "scaled_1e6.obj", "".join("v %g %g %g\n" % tuple(c * 1e6 for c in v) for v in V)
    + "".join("f %d %d %d %d\n" % tuple(i + 1 for i in q) for q in Q))
put("mesh_obj", "with_mtl.obj", "mtllib missing.mtl\nusemtl m\n" + obj)
def normal(t):
    a, b, c = (np.array(V[i]) for i in t)
    n = np.cross(b - a, c - a)
    return n / np.linalg.norm(n)
stl = "solid box\n" + "".join(
    "facet normal %g %g %g\nouter loop\n" % tuple(normal(t)) + "".join("vertex %g %g %g\n" % V[i] for i in t)
    + "endloop\nendfacet\n" for t in T) + "endsolid box\n"
variants("mesh_stl", stl, ".stl")
bstl = b"\0" * 80 + struct.pack("<I", len(T)) + b"".join(
    struct.pack("<12fH", *normal(t), *V[t[0]], *V[t[1]], *V[t[2]], 0) for t in T)
put("mesh_stl", "binary.stl", bstl)
put("mesh_stl", "binary_cut.stl", bstl[:300])
put("mesh_stl", "binary_huge_count.stl", bstl[:80] + struct.pack("<I", 0xFFFFFFFF) + bstl[84:])
put("mesh_stl", "nan_vertex.stl", stl.replace("vertex 0.05 0.05 0.05", "vertex nan 0.05 0.05"))

# cloud.ply: oriented points, in both normal spellings, and the bad classes
pts = [(x * 0.01, y * 0.01, 0.0) for x in range(4) for y in range(4)]
def cloud(names, rows):
    h = "ply\nformat ascii 1.0\nelement vertex %d\n" % len(rows) + "".join(
        "property float %s\n" % n for n in ["x", "y", "z"] + names) + "end_header\n"
    return h + "".join(" ".join("%g" % c for c in r) + "\n" for r in rows)
good = cloud(["nx", "ny", "nz"], [p + (0, 0, 1) for p in pts])
variants("cloud", good, ".ply")
put("cloud", "pcl_names.ply", cloud(["normal_x", "normal_y", "normal_z"], [p + (0, 0, 1) for p in pts]))
put("cloud", "no_normals.ply", cloud([], pts))
put("cloud", "nan_point.ply", good.replace("0.03 0.03 0", "nan 0.03 0"))
put("cloud", "zero_normal.ply", good.replace("0 0 1\n", "0 0 0\n", 1))
put("cloud", "huge_count.ply", good.replace("element vertex 16", "element vertex 4000000000"))
put("mesh_ply", "magic_case.ply", "Ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\n"
    "proeprty float zer\n0 0 0\n1 0 0\n0 1 0\n")  # assimp looped for ever (fuzz_mesh_ply)
# No vertices: PCL's fromPCLPointCloud2 indexes the empty cloud (UBSan, found by fuzz_cloud)
put("cloud", "no_points.ply", cloud(["nx", "ny", "nz"], []))
print("seeds in", out)
