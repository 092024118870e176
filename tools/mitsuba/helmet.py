#!/usr/bin/env python3
"""Render a glTF figure (by default the Khronos DamagedHelmet) under an equirectangular panorama
with Mitsuba 3's CPU path tracer, framed and lit the way `game reference --model FILE --env HDR`
frames and lights it by default, and time the renders.

It is the Mitsuba half of a speed comparison with our CPU reference renderer: the same mesh,
textures, panorama, sun and camera; not a pixel match (see README.md beside this file).

Prints one JSON line for the scene load, one per run (the first includes Dr.Jit's kernel
compilation, or its load from Dr.Jit's on-disk kernel cache) and a summary (median of the warm
runs). Writes the last run as mitsuba.exr (linear) and mitsuba.png (Khronos PBR Neutral, sRGB:
the tone curve of our PNGs) into --out.
"""

import argparse
import glob
import json
import math
import os
import re
import statistics
import sys
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]
SHARED = REPO.parent / "shared" / "assets"
DEFAULT_MODEL = SHARED / "models" / "DamagedHelmet" / "glTF" / "DamagedHelmet.gltf"
DEFAULT_ENV = SHARED / "env" / "spiaggia_di_mondello_1k.hdr"

# Our engine's defaults (game/src/cli.rs, game/src/scene.rs).
OUR_FOV_Y_DEG = 45.0
OUR_LIGHT_DIR = (-1.0, -1.0, -1.0)  # direction of travel
OUR_LIGHT_COLOR = (1.0, 1.0, 1.0)
OUR_LIGHT_INTENSITY = 3.0  # lux: irradiance on a surface facing the light


def parse_args():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--out", type=Path, default=Path("/tmp/mitsuba-helmet"), help="output folder (default %(default)s)")
    p.add_argument("--spp", type=int, default=64, help="samples per pixel (default %(default)s)")
    p.add_argument("--size", type=int, default=512, help="image width and height in pixels (default %(default)s)")
    p.add_argument("--runs", type=int, default=5, help="renders in this process; the first is the cold one (default %(default)s)")
    p.add_argument("--model", type=Path, default=DEFAULT_MODEL, help="glTF 2.0 file (.gltf with its .bin; default the DamagedHelmet)")
    p.add_argument("--env", type=Path, default=DEFAULT_ENV, help="equirectangular .hdr/.exr panorama (default %(default)s)")
    p.add_argument("--max-depth", type=int, default=-1,
                   help="path integrator max_depth: -1 all bounces (default), 2 direct light only (our --bounces 1 / --occlusion)")
    p.add_argument("--rr-depth", type=int, default=5, help="depth where Russian roulette starts (default %(default)s)")
    p.add_argument("--threads", type=int, default=0, help="Dr.Jit worker threads (default 0: all cores)")
    p.add_argument("--variant", default="llvm_ad_rgb", help="Mitsuba variant (default %(default)s)")
    p.add_argument("--seed", type=int, default=0, help="sample seed, the same for every run (default %(default)s)")
    p.add_argument("--env-rotation", type=float, default=0.0, help="our --env-rotation: yaw in degrees, positive turns +Z towards +X")
    p.add_argument("--env-intensity", type=float, default=1.0, help="our --env-intensity (default %(default)s)")
    p.add_argument("--light-intensity", type=float, default=OUR_LIGHT_INTENSITY,
                   help="our --light-intensity: the sun's illuminance, 0 for none (default %(default)s)")
    p.add_argument("--no-emission", action="store_true",
                   help="leave out the area emitter that carries the emissive texture (Mitsuba then samples only the sun and the panorama)")
    args = p.parse_args()
    if args.runs < 1 or args.spp < 1 or args.size < 1:
        p.error("--runs, --spp and --size must be at least 1")
    return args


def find_libllvm():
    """A libLLVM shared library for Dr.Jit's LLVM backend, newest version first."""
    found = []
    for pattern in ("/usr/lib/x86_64-linux-gnu/libLLVM*.so*", "/usr/lib/llvm-*/lib/libLLVM*.so*", "/usr/lib64/libLLVM*.so*"):
        for path in glob.glob(pattern):
            m = re.search(r"libLLVM(?:-|\.so\.)(\d+)", os.path.basename(path))
            if m and os.path.isfile(path):
                found.append((int(m.group(1)), path))
    return max(found)[1] if found else None


def emit(record):
    print(json.dumps(record), flush=True)


# --- glTF ------------------------------------------------------------------------------------------

COMPONENT = {5120: "i1", 5121: "u1", 5122: "i2", 5123: "u2", 5125: "u4", 5126: "f4"}
WIDTH = {"SCALAR": 1, "VEC2": 2, "VEC3": 3, "VEC4": 4, "MAT4": 16}


def read_accessor(np, gltf, buffers, index):
    acc = gltf["accessors"][index]
    dtype = np.dtype(COMPONENT[acc["componentType"]]).newbyteorder("<")
    n, width = acc["count"], WIDTH[acc["type"]]
    if "bufferView" not in acc:
        return np.zeros((n, width), dtype)
    view = gltf["bufferViews"][acc["bufferView"]]
    data = buffers[view["buffer"]]
    start = view.get("byteOffset", 0) + acc.get("byteOffset", 0)
    stride = view.get("byteStride", 0) or dtype.itemsize * width
    raw = np.frombuffer(data, np.uint8, count=stride * (n - 1) + dtype.itemsize * width, offset=start)
    rows = np.lib.stride_tricks.as_strided(raw, shape=(n, dtype.itemsize * width), strides=(stride, 1))
    out = np.ascontiguousarray(rows).view(dtype).reshape(n, width)
    if acc.get("normalized") and dtype.kind in "iu":
        out = out.astype(np.float32) / np.iinfo(dtype).max
        if dtype.kind == "i":
            out = np.maximum(out, -1.0)
    return out


def node_matrix(np, node):
    if "matrix" in node:
        return np.array(node["matrix"], np.float64).reshape(4, 4).T  # column-major in the file
    t = np.array(node.get("translation", [0, 0, 0]), np.float64)
    x, y, z, w = node.get("rotation", [0, 0, 0, 1])
    s = np.array(node.get("scale", [1, 1, 1]), np.float64)
    r = np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
        [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
        [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
    ])
    m = np.eye(4)
    m[:3, :3] = r * s
    m[:3, 3] = t
    return m


def load_gltf(np, path):
    """World-space primitives of the default scene: (positions, normals, uvs, faces, material index)."""
    gltf = json.loads(path.read_text())
    buffers = []
    for b in gltf["buffers"]:
        if "uri" not in b or b["uri"].startswith("data:"):
            sys.exit(f"{path}: only .gltf files with external .bin buffers are read")
        buffers.append((path.parent / b["uri"]).read_bytes())
    prims = []

    def visit(index, parent):
        node = gltf["nodes"][index]
        world = parent @ node_matrix(np, node)
        if "mesh" in node:
            for prim in gltf["meshes"][node["mesh"]]["primitives"]:
                if prim.get("mode", 4) != 4:
                    continue
                attrs = prim["attributes"]
                pos = read_accessor(np, gltf, buffers, attrs["POSITION"]).astype(np.float64)
                faces = (read_accessor(np, gltf, buffers, prim["indices"]).reshape(-1, 3) if "indices" in prim
                         else np.arange(len(pos)).reshape(-1, 3)).astype(np.uint32)
                nrm = read_accessor(np, gltf, buffers, attrs["NORMAL"]).astype(np.float64) if "NORMAL" in attrs else None
                uv = read_accessor(np, gltf, buffers, attrs["TEXCOORD_0"]).astype(np.float32) if "TEXCOORD_0" in attrs else None
                # Bounds as the engine takes them: the primitive's box, its 8 corners placed.
                lo, hi = pos.min(0), pos.max(0)
                corners = np.array([[(hi if k & b else lo)[i] for i, b in enumerate((1, 2, 4))] for k in range(8)])
                corners = corners @ world[:3, :3].T + world[:3, 3]
                pos = pos @ world[:3, :3].T + world[:3, 3]
                if nrm is not None:
                    nrm = nrm @ np.linalg.inv(world[:3, :3])  # inverse transpose
                    nrm /= np.maximum(np.linalg.norm(nrm, axis=1, keepdims=True), 1e-20)
                if np.linalg.det(world[:3, :3]) < 0:
                    faces = faces[:, ::-1].copy()
                prims.append(dict(pos=pos, nrm=nrm, uv=uv, faces=faces, material=prim.get("material"), corners=corners))
        for child in node.get("children", []):
            visit(child, world)

    scene = gltf["scenes"][gltf.get("scene", 0)]
    for root in scene["nodes"]:
        visit(root, np.eye(4))
    if not prims:
        sys.exit(f"{path}: no triangles in the default scene")
    return gltf, prims


def fit_unit(np, prims):
    """Scale and move so the bounding sphere of the world box is the unit sphere (our --fit unit)."""
    corners = np.concatenate([p["corners"] for p in prims])
    lo, hi = corners.min(0), corners.max(0)
    centre, radius = (lo + hi) * 0.5, np.linalg.norm(hi - lo) * 0.5
    if not (np.isfinite(radius) and radius > 1e-12):
        return
    for p in prims:
        p["pos"] = (p["pos"] - centre) / radius


# --- textures --------------------------------------------------------------------------------------

def srgb_to_linear(np, c):
    return np.where(c <= 0.04045, c / 12.92, ((c + 0.055) / 1.055) ** 2.4)


class Textures:
    """The glTF's images as float arrays (cached per image), made into Mitsuba bitmap textures."""

    def __init__(self, np, mi, gltf, folder):
        self.np, self.mi, self.gltf, self.folder, self.cache = np, mi, gltf, folder, {}

    def image(self, texinfo):
        """Pixels in [0, 1] (H, W, C) of a textureInfo, or None."""
        if texinfo is None:
            return None
        if texinfo.get("texCoord", 0) != 0:
            print(f"warning: texture on TEXCOORD_{texinfo['texCoord']} read with TEXCOORD_0", file=sys.stderr)
        source = self.gltf["textures"][texinfo["index"]]["source"]
        if source not in self.cache:
            uri = self.gltf["images"][source]["uri"]
            bmp = self.mi.Bitmap(str(self.folder / uri))
            self.cache[source] = self.np.array(bmp).astype(self.np.float32) / 255.0
        return self.cache[source]

    def texture(self, pixels):
        """A raw (no sRGB decoding: the pixels are already what the BSDF takes) bitmap texture."""
        pixels = self.np.ascontiguousarray(pixels, dtype=self.np.float32)
        if pixels.ndim == 2:
            pixels = pixels[:, :, None]
        return {"type": "bitmap", "bitmap": self.mi.Bitmap(pixels), "raw": True, "filter_type": "bilinear", "wrap_mode": "repeat"}


def material_dicts(np, mi, textures, gltf, index, emission):
    """The BSDF (principled, in a normalmap wrapper when the material has a normal texture) and,
    when it emits, the area emitter's radiance."""
    m = gltf["materials"][index] if index is not None else {}
    pbr = m.get("pbrMetallicRoughness", {})
    base_factor = np.array(pbr.get("baseColorFactor", [1, 1, 1, 1]), np.float32)
    base = textures.image(pbr.get("baseColorTexture"))
    base_color = (textures.texture(srgb_to_linear(np, base[:, :, :3]) * base_factor[:3]) if base is not None
                  else {"type": "rgb", "value": base_factor[:3].tolist()})
    metallic_f, rough_f = pbr.get("metallicFactor", 1.0), pbr.get("roughnessFactor", 1.0)
    mr = textures.image(pbr.get("metallicRoughnessTexture"))
    bsdf = {
        "type": "principled",
        "base_color": base_color,
        # glTF packs roughness in G and metallic in B.
        "roughness": textures.texture(mr[:, :, 1] * rough_f) if mr is not None else float(rough_f),
        "metallic": textures.texture(mr[:, :, 2] * metallic_f) if mr is not None else float(metallic_f),
        "specular": 0.5,  # F0 = 0.08 * 0.5 = 0.04, glTF's dielectric
    }
    normal = textures.image(m.get("normalTexture"))
    if normal is not None:
        scale = m["normalTexture"].get("scale", 1.0)
        if scale != 1.0:
            n = normal[:, :, :3] * 2.0 - 1.0
            n[:, :, :2] *= scale
            n /= np.maximum(np.linalg.norm(n, axis=2, keepdims=True), 1e-8)
            normal = n * 0.5 + 0.5
        bsdf = {"type": "normalmap", "normalmap": textures.texture(normal[:, :, :3]), "bsdf": bsdf}
    radiance = None
    factor = np.array(m.get("emissiveFactor", [0, 0, 0]), np.float32)
    factor *= m.get("extensions", {}).get("KHR_materials_emissive_strength", {}).get("emissiveStrength", 1.0)
    if emission and factor.max() > 0:
        em = textures.image(m.get("emissiveTexture"))
        radiance = (textures.texture(srgb_to_linear(np, em[:, :, :3]) * factor) if em is not None
                    else {"type": "rgb", "value": factor.tolist()})
    return bsdf, radiance


def make_mesh(np, mi, dr, name, prim, bsdf, radiance):
    props = mi.Properties()
    props["bsdf"] = mi.load_dict(bsdf)
    if radiance is not None:
        props["emitter"] = mi.load_dict({"type": "area", "radiance": radiance})
    has_n, has_uv = prim["nrm"] is not None, prim["uv"] is not None
    mesh = mi.Mesh(name, vertex_count=len(prim["pos"]), face_count=len(prim["faces"]), props=props,
                   has_vertex_normals=has_n, has_vertex_texcoords=has_uv)
    params = mi.traverse(mesh)
    params["vertex_positions"] = mi.Float(prim["pos"].astype(np.float32).ravel())
    params["faces"] = mi.UInt32(prim["faces"].ravel())
    if has_n:
        params["vertex_normals"] = mi.Float(prim["nrm"].astype(np.float32).ravel())
    if has_uv:
        params["vertex_texcoords"] = mi.Float(prim["uv"].ravel())
    params.update()
    return mesh


# --- scene ------------------------------------------------------------------------------------------

def build_scene(np, mi, dr, args):
    gltf, prims = load_gltf(np, args.model)
    fit_unit(np, prims)
    textures = Textures(np, mi, gltf, args.model.parent)
    # Our default orbit camera: theta 0, phi 90 (on +Z, looking down -Z at the origin), at the
    # radius whose view holds the unit sphere with a 10% margin (game/src/scene.rs, frame_sphere).
    half_fov = min(max(math.radians(OUR_FOV_Y_DEG) * 0.5, 0.01), 1.5)
    radius = 1.0 / math.sin(half_fov) * 1.1
    T = mi.ScalarTransform4f
    scene = {
        "type": "scene",
        "integrator": {"type": "path", "max_depth": args.max_depth, "rr_depth": args.rr_depth},
        "sensor": {
            "type": "perspective",
            "fov": OUR_FOV_Y_DEG,
            "fov_axis": "y",
            "near_clip": 0.01,
            "far_clip": 1000.0,
            "to_world": T().look_at(origin=[0, 0, radius], target=[0, 0, 0], up=[0, 1, 0]),
            "film": {"type": "hdrfilm", "width": args.size, "height": args.size, "pixel_format": "rgb",
                     "rfilter": {"type": "box"}},  # our reference: a uniformly jittered point per pixel
            "sampler": {"type": "independent", "sample_count": args.spp},
        },
        # Mitsuba's envmap looks up u = atan2(x, -z) / 2pi (centre column along +Z), ours
        # u = 0.5 + atan2(z, x) / 2pi (centre along +X): a yaw of +90 degrees (+Z towards +X)
        # takes Mitsuba's local directions to ours; our --env-rotation is a further yaw the same way.
        "env": {"type": "envmap", "filename": str(args.env), "scale": args.env_intensity,
                "to_world": T().rotate(axis=[0, 1, 0], angle=90.0 + args.env_rotation)},
    }
    if args.light_intensity > 0:
        d = np.array(OUR_LIGHT_DIR) / np.linalg.norm(OUR_LIGHT_DIR)
        scene["sun"] = {"type": "directional", "direction": d.tolist(),
                        "irradiance": {"type": "rgb", "value": [c * args.light_intensity for c in OUR_LIGHT_COLOR]}}
    for i, prim in enumerate(prims):
        bsdf, radiance = material_dicts(np, mi, textures, gltf, prim["material"], not args.no_emission)
        scene[f"mesh{i}"] = make_mesh(np, mi, dr, f"mesh{i}", prim, bsdf, radiance)
    triangles = sum(len(p["faces"]) for p in prims)
    return mi.load_dict(scene), triangles, radius


def pbr_neutral(np, c):
    """Khronos PBR Neutral, as engine/src/tonemap.rs has it."""
    start, desat = 0.8 - 0.04, 0.15
    x = c.min(axis=2, keepdims=True)
    c = c - np.where(x < 0.08, x - 6.25 * x * x, 0.04)
    peak = c.max(axis=2, keepdims=True)
    d = 1.0 - start
    new_peak = 1.0 - d * d / (peak + d - start)
    g = 1.0 - 1.0 / (desat * (peak - new_peak) + 1.0)
    rolled = c * (new_peak / np.maximum(peak, 1e-12)) * (1 - g) + new_peak * g
    return np.clip(np.where(peak < start, c, rolled), 0.0, 1.0)


def write_png(np, mi, path, img):
    lin = np.clip(np.nan_to_num(np.asarray(img, np.float32)[:, :, :3]), 0.0, 65504.0)
    t = pbr_neutral(np, lin)
    srgb = np.where(t <= 0.0031308, t * 12.92, 1.055 * np.power(t, 1 / 2.4) - 0.055)
    mi.Bitmap(np.ascontiguousarray(np.round(srgb * 255).astype(np.uint8)), mi.Bitmap.PixelFormat.RGB).write(str(path))


def jit_stats(dr):
    """Kernel compilation and execution time (ms) Dr.Jit recorded since the last call."""
    stats = {"kernels": 0, "compiled": 0, "cache_hits": 0, "codegen_ms": 0.0, "backend_ms": 0.0, "execution_ms": 0.0}
    for k in dr.kernel_history():
        stats["execution_ms"] += k.get("execution_time", 0.0)
        if k.get("type") == dr.KernelType.JIT:
            stats["kernels"] += 1
            stats["codegen_ms"] += k.get("codegen_time", 0.0)
            stats["backend_ms"] += k.get("backend_time", 0.0)
            stats["cache_hits" if k.get("cache_hit") else "compiled"] += 1
    return {key: round(v, 2) if isinstance(v, float) else v for key, v in stats.items()}


def main():
    args = parse_args()
    for path in (args.model, args.env):
        if not path.is_file():
            sys.exit(f"not found: {path}")
    if "llvm" in args.variant and not os.environ.get("DRJIT_LIBLLVM_PATH"):
        lib = find_libllvm()
        if lib:
            os.environ["DRJIT_LIBLLVM_PATH"] = lib
    import numpy as np
    import drjit as dr
    import mitsuba as mi

    mi.set_variant(args.variant)
    mi.set_log_level(mi.LogLevel.Warn)
    if args.threads > 0:
        dr.set_thread_count(args.threads)
    args.out.mkdir(parents=True, exist_ok=True)

    t0 = time.perf_counter()
    scene, triangles, radius = build_scene(np, mi, dr, args)
    dr.eval()
    dr.sync_thread()
    load_s = time.perf_counter() - t0
    samples = args.size * args.size * args.spp
    emit({"event": "load", "seconds": round(load_s, 3), "triangles": triangles, "camera_radius": round(radius, 4),
          "variant": args.variant, "threads": dr.thread_count(), "libllvm": os.environ.get("DRJIT_LIBLLVM_PATH"),
          "mitsuba": mi.__version__, "drjit": dr.__version__})

    dr.set_flag(dr.JitFlag.KernelHistory, True)
    dr.kernel_history()  # drop what the load recorded
    times, img = [], None
    for run in range(args.runs):
        t0 = time.perf_counter()
        img = mi.render(scene, spp=args.spp, seed=args.seed)
        dr.eval(img)
        dr.sync_thread()
        seconds = time.perf_counter() - t0
        times.append(seconds)
        emit({"event": "run", "run": run, "cold": run == 0, "seconds": round(seconds, 3),
              "samples_per_s": round(samples / seconds), "jit": jit_stats(dr)})

    exr, png = args.out / "mitsuba.exr", args.out / "mitsuba.png"
    pixels = np.array(img)
    mi.util.write_bitmap(str(exr), img)
    write_png(np, mi, png, pixels)
    warm = times[1:]
    summary = {"event": "summary", "width": args.size, "height": args.size, "spp": args.spp,
               "max_depth": args.max_depth, "rr_depth": args.rr_depth, "variant": args.variant,
               "threads": dr.thread_count(), "emission": not args.no_emission, "load_seconds": round(load_s, 3),
               "cold_seconds": round(times[0], 3), "cold_samples_per_s": round(samples / times[0]),
               "runs": len(times), "exr": str(exr), "png": str(png)}
    if warm:
        med = statistics.median(warm)
        summary.update({"warm_runs": len(warm), "warm_median_seconds": round(med, 3),
                        "warm_min_seconds": round(min(warm), 3), "warm_samples_per_s": round(samples / med)})
    emit(summary)


if __name__ == "__main__":
    main()
