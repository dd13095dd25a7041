"""Runs a bake's Blender script in Blender's Python (the `bpy` module from PyPI, for Python
3.11) on a new plane, and checks what it built: two materials, front and back, the front on the
plane, and the Principled BSDF's inputs linked to the maps.

    python -m pip install bpy        # about 1 GB: not in CI
    drawloom bake -o out && python tests/blender/check.py out/drawloom-blender.py
"""
import sys, bpy
script = sys.argv[1]
bpy.ops.wm.read_factory_settings(use_empty=True)
bpy.ops.mesh.primitive_plane_add()
exec(compile(open(script).read(), script, "exec"), {"__file__": script, "__name__": "__main__"})
obj = bpy.context.active_object
mats = [m for m in bpy.data.materials if m.name.startswith("drawloom")]
print("materials", [m.name for m in mats], "on object", [m.name for m in obj.data.materials])
front = bpy.data.materials["drawloom front"]
bsdf = front.node_tree.nodes["Principled BSDF"]
linked = sorted(i.name for i in bsdf.inputs if i.is_linked)
print("linked", linked)
want = {"Base Color", "Alpha", "Roughness", "Normal"}
assert want <= set(linked), f"unlinked: {want - set(linked)}"
assert [m.name for m in obj.data.materials] == ["drawloom front"]
assert all(i.size[0] > 0 for i in bpy.data.images), "an image did not load"
print(len(bpy.data.images), "images loaded; ok")
