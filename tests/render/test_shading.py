"""VRML97 lighting equation against hand-computed values, per light type."""

import numpy as np
import pytest

from pyafx.drawables import Material, TriangleMesh
from pyafx.draw.camera import Camera
from pyafx.draw.framebuffer import Framebuffer
from pyafx.draw.mesh_draw import draw_mesh
from pyafx.draw.shading import (DirectionalLight, PointLight, SpotLight, headlight,
                                  light_vrml97, make_point_shader, shade_points, view_vectors)

MAT = Material(diffuse=(0.8, 0.6, 0.4), ambient_intensity=0.25, specular=(0.5, 0.4, 0.3),
               emissive=(0.05, 0.1, 0.0), shininess=0.1)
P0 = np.zeros((1, 3), np.float32)
N_UP = np.array([[0, 0, 1]], np.float32)


def light(lt, p=P0, n=N_UP, v=N_UP, mat=MAT, **kw):
    d, s = light_vrml97(p, n, v, mat, [lt], **kw)
    return d[0].astype(float), s[0].astype(float)


def test_directional_diffuse_ambient_specular():
    L = np.array([1.0, 0.0, 1.0]) / np.sqrt(2)  # toward the light
    lt = DirectionalLight(direction=tuple(-L), color=(1.0, 0.5, 1.0), intensity=0.9, ambient_intensity=0.3)
    d, s = light(lt)
    OD, OS, IL = np.array(MAT.diffuse), np.array(MAT.specular), np.array(lt.color)
    NL = np.sqrt(0.5)
    exp_d = np.array(MAT.emissive) + IL * (0.3 * 0.25 * OD + 0.9 * OD * NL)
    Hv = (L + np.array([0, 0, 1.0])); Hv /= np.linalg.norm(Hv)
    exp_s = IL * 0.9 * OS * Hv[2] ** (0.1 * 128)
    np.testing.assert_allclose(d, exp_d, rtol=1e-5)
    np.testing.assert_allclose(s, exp_s, rtol=1e-4)


def test_light_from_behind_gives_ambient_only():
    lt = DirectionalLight(direction=(0, 0, 1), intensity=1.0, ambient_intensity=0.5)
    d, s = light(lt)
    np.testing.assert_allclose(d, np.array(MAT.emissive) + 0.5 * 0.25 * np.array(MAT.diffuse), rtol=1e-6)
    assert np.all(s == 0)


def test_point_light_attenuation_and_radius():
    loc = np.array([0.0, 3.0, 4.0])  # distance 5
    lt = PointLight(location=tuple(loc), color=(1, 1, 1), intensity=0.7, ambient_intensity=0.2,
                    attenuation=(1.0, 0.5, 0.25), radius=10.0)
    d, _ = light(lt, mat=Material(diffuse=(1, 1, 1), ambient_intensity=0.4))
    att = 1.0 / max(1.0 + 0.5 * 5 + 0.25 * 25, 1.0)
    NL = 4.0 / 5.0
    np.testing.assert_allclose(d, att * (0.2 * 0.4 + 0.7 * NL), rtol=1e-5)
    # attenuation below 1 is clamped: 1 / max(0.1, 1) = 1
    d2, _ = light(PointLight(location=tuple(loc), attenuation=(0.1, 0, 0)), mat=Material(diffuse=(1, 1, 1), ambient_intensity=0))
    np.testing.assert_allclose(d2, NL, rtol=1e-5)
    # outside the radius: nothing, not even ambient
    d3, _ = light(PointLight(location=tuple(loc), radius=4.9, ambient_intensity=1.0),
                  mat=Material(diffuse=(1, 1, 1), emissive=(0, 0, 0)))
    np.testing.assert_allclose(d3, 0.0)


@pytest.mark.parametrize("angle_deg,expect", [(10.0, 1.0), (30.0, None), (50.0, 0.0)])
def test_spot_light_beam_and_cut_off(angle_deg, expect):
    beam, cut = np.radians(20.0), np.radians(40.0)
    # light 2 units above the point, aimed so the point is angle_deg off its axis
    a = np.radians(angle_deg)
    loc = (0.0, 0.0, 2.0)
    direction = (np.sin(a), 0.0, -np.cos(a))
    lt = SpotLight(location=loc, direction=direction, intensity=1.0, beam_width=beam, cut_off_angle=cut)
    d, _ = light(lt, mat=Material(diffuse=(1, 1, 1), ambient_intensity=0))
    spot = expect if expect is not None else (a - cut) / (beam - cut)
    np.testing.assert_allclose(d, spot * 1.0, atol=1e-5)  # N·L = 1 (light straight above)


def test_spot_beam_wider_than_cut_off_is_hard_edged():
    lt = SpotLight(location=(0, 0, 2), direction=(np.sin(0.3), 0, -np.cos(0.3)), beam_width=1.0, cut_off_angle=0.5)
    d, _ = light(lt, mat=Material(diffuse=(1, 1, 1), ambient_intensity=0))
    np.testing.assert_allclose(d, 1.0, atol=1e-6)


def test_two_sided_flips_normal_toward_viewer():
    lt = DirectionalLight(direction=(0, 0, 1))  # light travelling +z: lights the -z side
    v = -N_UP
    d1, _ = light(lt, v=v, mat=Material(diffuse=(1, 1, 1), ambient_intensity=0))
    d2, _ = light(lt, v=v, mat=Material(diffuse=(1, 1, 1), ambient_intensity=0), two_sided=True)
    assert np.all(d1 == 0) and np.allclose(d2, 1.0)


def test_per_pixel_diffuse_colour_and_headlight():
    cam = Camera(position=(0, 0, 5), orientation=(0, 1, 0, 0.3))
    hl = headlight(cam)
    np.testing.assert_allclose(hl.direction, cam.rotation @ [0, 0, -1])
    od = np.array([[0.2, 0.4, 0.6]], np.float32)
    n = -np.asarray(hl.direction, np.float32)[None]
    d, _ = light_vrml97(P0, n, n, Material(ambient_intensity=0), [hl], od)
    np.testing.assert_allclose(d, od, rtol=1e-5)


def test_view_vectors_perspective_and_ortho():
    p = np.array([[0, 0, 0], [3, 0, 1]], np.float32)
    v = view_vectors(p, (0, 0, 5))
    np.testing.assert_allclose(v[0], [0, 0, 1]); np.testing.assert_allclose(v[1], np.array([-3, 0, 4]) / 5, rtol=1e-6)
    np.testing.assert_allclose(view_vectors(p, None, (0, 0, -1)), [[0, 0, 1]] * 2)


def test_shade_points_for_splatter():
    lt = DirectionalLight(direction=(0, 0, -1), ambient_intensity=0.5)
    col = np.array([[0.5, 0.2, 1.0, 0.7]], np.float32)
    out = shade_points(P0, -N_UP, col, [lt], eye=(0, 0, 5))  # normal away: two-sided flips it
    np.testing.assert_allclose(out[0, :3], np.clip(col[0, :3] * (1 + 0.5 * 0.2), 0, 1), rtol=1e-5)
    assert out[0, 3] == pytest.approx(0.7)
    shade = make_point_shader([lt], eye=(0, 0, 5))
    np.testing.assert_allclose(shade(P0, N_UP, col), out)


def test_lit_mesh_pixel_matches_equation():
    # A flat quad at z=0 facing +z, point light above: check one pixel in the image.
    cam = Camera(position=(0, 0, 4), width_px=32, height_px=32)
    q = np.array([[-2, -2, 0], [2, -2, 0], [2, 2, 0], [-2, -2, 0], [2, 2, 0], [-2, 2, 0]], np.float32)
    mat = Material(diffuse=(0.9, 0.5, 0.2), ambient_intensity=0.2, specular=(0.3, 0.3, 0.3), shininess=0.2)
    lt = PointLight(location=(1.0, 0.5, 2.0), intensity=0.8, ambient_intensity=0.1, attenuation=(0.5, 0.2, 0.0))
    fb = Framebuffer.create(32, 32)
    draw_mesh(TriangleMesh(q, material=mat), cam, fb, [lt])
    x, y = 20, 13  # pixel centre → point on the plane by the ray
    f = cam.focal_px
    X, Y = (x + 0.5 - 16) / f * 4, -(y + 0.5 - 16) / f * 4
    p = np.array([X, Y, 0.0]); to = np.array(lt.location) - p; dl = np.linalg.norm(to); L = to / dl
    V = (np.array(cam.position) - p); V /= np.linalg.norm(V)
    att = 1 / max(0.5 + 0.2 * dl, 1.0)
    Hv = (L + V) / np.linalg.norm(L + V)
    OD = np.array(mat.diffuse)
    exp = att * (0.1 * 0.2 * OD + 0.8 * OD * L[2] + 0.8 * 0.3 * Hv[2] ** (0.2 * 128))
    np.testing.assert_allclose(fb.color[y, x, :3], np.clip(exp, 0, 1), atol=2e-4)
