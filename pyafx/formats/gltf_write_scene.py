"""Lights, Viewpoints and the bound environment nodes → glTF (the glTF writer's scene parts).

- DirectionalLight, PointLight, SpotLight → ``KHR_lights_punctual`` lights on
  nodes placed at the light's ``location`` and turned so their −Z is its
  ``direction`` (the extension's convention); the VRML values glTF lacks
  (ambientIntensity, attenuation, the exact cone) ride in the light's ``extras.pyafx``.
- Viewpoint → a perspective camera on a node at ``position`` / ``orientation``;
  ``yfov`` is ``fieldOfView`` (VRML's angle spans the shorter image side,
  glTF's the height: equal for square and landscape images).
- The first Background, Fog and NavigationInfo have no glTF counterpart: their
  plain field values go to ``scenes[0].extras.pyafx`` so pyafx reads them back.
"""

from __future__ import annotations

import math

import numpy as np

from pyafx.base.geometry import quaternion_from_axis_angle
from pyafx.scene.node import Node

_LIGHTS = ("DirectionalLight", "PointLight", "SpotLight")
_ENVIRONMENT = ("Background", "Fog", "NavigationInfo")
_KHR_TYPE = {"DirectionalLight": "directional", "PointLight": "point", "SpotLight": "spot"}


def quaternion_turning_minus_z_to(direction) -> list[float]:
    """Unit quaternion ``(x, y, z, w)`` that turns −Z onto ``direction`` (shortest arc).

    Examples
    --------
    >>> [round(v, 6) for v in quaternion_turning_minus_z_to([0, 0, -1])]
    [0.0, 0.0, 0.0, 1.0]
    >>> [round(v, 6) for v in quaternion_turning_minus_z_to([1, 0, 0])]
    [0.0, -0.707107, 0.0, 0.707107]
    """
    d = np.asarray(direction, np.float64)
    n = np.linalg.norm(d)
    d = d / n if n > 0 else np.array([0.0, 0.0, -1.0])
    a = np.array([0.0, 0.0, -1.0])
    dot = float(a @ d)
    if dot < -1 + 1e-12:                       # opposite: half a turn about Y
        return [0.0, 1.0, 0.0, 0.0]
    axis = np.cross(a, d)
    q = np.array([*axis, 1.0 + dot])
    q /= np.linalg.norm(q)
    return [float(v) for v in q]


def plain_values(n: Node, skip=()) -> dict:
    """The set, plain (number, boolean, string) fields of a node as JSON values.

    Examples
    --------
    >>> plain_values(Node("Fog", visibilityRange=5.0))
    {'visibilityRange': 5.0}
    """
    out = {}
    for name, f in n.decl.fields.items():
        if f.is_event or name in skip or not n.is_set(name) or f.type.kind not in ("float", "int", "bool",
                                                                                  "string"):
            continue
        v = n.get(name)
        out[name] = np.asarray(v).tolist() if isinstance(v, np.ndarray) else (
            list(v) if isinstance(v, (list, tuple)) else v)
        if isinstance(out[name], np.generic):
            out[name] = out[name].item()
    return out


def light_node(w, n: Node) -> dict:
    """A glTF node holding a ``KHR_lights_punctual`` light for a VRML light node."""
    t = n.decl.name
    light: dict = {"type": _KHR_TYPE[t], "color": [float(v) for v in n.get("color")],
                   "intensity": float(n.get("intensity"))}
    g: dict = {}
    if n.def_name:
        light["name"] = g["name"] = n.def_name
    if t in ("PointLight", "SpotLight"):
        if np.any(n.get("location") != 0):
            g["translation"] = [float(v) for v in n.get("location")]
        if float(n.get("radius")) > 0:
            light["range"] = float(n.get("radius"))
    if t in ("DirectionalLight", "SpotLight"):
        q = quaternion_turning_minus_z_to(n.get("direction"))
        if q != [0.0, 0.0, 0.0, 1.0]:
            g["rotation"] = q
    if t == "SpotLight":
        outer = float(np.clip(n.get("cutOffAngle"), 1e-4, math.pi / 2))
        inner = float(np.clip(n.get("beamWidth"), 0.0, outer * 0.999))
        light["spot"] = {"innerConeAngle": inner, "outerConeAngle": outer}
    light["extras"] = {"pyafx": plain_values(n, skip=("location", "direction", "on"))}
    ext = w.doc.setdefault("extensions", {}).setdefault("KHR_lights_punctual", {"lights": []})
    ext["lights"].append(light)
    w.uses("KHR_lights_punctual")
    g["extensions"] = {"KHR_lights_punctual": {"light": len(ext["lights"]) - 1}}
    return g


def camera_node(w, n: Node) -> dict:
    """A glTF node holding a perspective camera for a Viewpoint."""
    cam: dict = {"type": "perspective",
                 "perspective": {"yfov": float(np.clip(n.get("fieldOfView"), 1e-3, math.pi - 1e-3)),
                                 "znear": float(w.znear)},
                 "extras": {"pyafx": plain_values(n, skip=("position", "orientation"))}}
    g: dict = {}
    name = n.def_name or (str(n.get("description")) if n.get("description") else None)
    if name:
        cam["name"] = g["name"] = name
    w.doc.setdefault("cameras", []).append(cam)
    g["camera"] = len(w.doc["cameras"]) - 1
    if np.any(n.get("position") != 0):
        g["translation"] = [float(v) for v in n.get("position")]
    if n.get("orientation")[3] != 0:
        g["rotation"] = quaternion_from_axis_angle(n.get("orientation")).tolist()
    return g


def environment_values(w, n: Node) -> dict:
    """The plain fields of a Background, Fog or NavigationInfo (image URLs are not carried)."""
    vals = plain_values(n)
    urls = [k for k in vals if k.endswith("Url") and vals[k]]
    if urls:
        w.warn(f"{n.label()}: Background images ({', '.join(urls)}) are not exported to glTF")
        for k in urls:
            del vals[k]
    return vals


__all__ = ["light_node", "camera_node", "environment_values", "plain_values",
           "quaternion_turning_minus_z_to"]
