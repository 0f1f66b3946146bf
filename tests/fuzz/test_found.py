"""What the fuzz targets found, each kept as the smallest input that showed
it and the message it now gets."""

from __future__ import annotations

import dataclasses
import warnings

import pytest

from mop.runtime.camera import Camera
from mop.runtime.errors import MopError
from mop.runtime.raster import Renderer

from .harness import bodies_into
from .targets import lsp_target

CAMERA = Camera(eye=(0.0, -10.0, 0.0), center=(0.0, 0.0, 0.0), up=(0.0, 0.0, 1.0), fov=30.0, near=0.1,
                far=100.0, width=4, height=3)
TRIANGLE = dict(points=[(0.0, 0.0, 0.0), (1.0, 0.0, 0.0), (0.0, 0.0, 1.0)], normals=None,
                poly_vertices=[0, 1, 2], poly_start=[0, 3], poly_colors=[(1.0, 1.0, 1.0)], camera=CAMERA)


@pytest.mark.parametrize("settings, says", [
    # Once a TypeError: the key the lighting is remembered by iterated the background before it was checked.
    ({"background": None}, "the background must be three numbers, not None"),
    ({"light": 3}, "the light direction must be three numbers, not 3"),
    ({"light": (0.0, 0.0, 0.0)}, "the light direction is zero"),
    ({"ambient": "x"}, "the ambient must be a number, not 'x'"),
])
def test_the_renderer_refuses_bad_lighting(settings, says):
    with pytest.raises(MopError) as refused:
        Renderer().render(**TRIANGLE, shading="FLAT", **settings)
    assert says in str(refused.value)


def test_a_refused_lighting_leaves_the_next_frame_as_it_would_be():
    renderer = Renderer()
    before, _ = renderer.render(**TRIANGLE, shading="FLAT")
    with pytest.raises(MopError):
        renderer.render(**TRIANGLE, shading="FLAT", background=None)
    after, _ = renderer.render(**TRIANGLE, shading="FLAT")
    assert after.tobytes() == before.tobytes()


def test_the_editor_answers_about_a_body_name_too_long_to_look_up(tmp_path):
    """Found by the fuzzing: Path.is_file raises for a name past NAME_MAX, so
    hover, go-to-definition and the document's links failed on such a LOAD."""
    from mop.lsp.analysis import analyse

    name = "x" * 300 + ".body"
    a = analyse(f'LOAD "{name}"\n', str(tmp_path / "prog.mop"), tmp_path)
    assert a.internal_error is None
    assert f"cannot read body file '{name}'" in a.diagnostics()[str(tmp_path / "prog.mop")][0].message
    assert "body file, not found" in a.hover(1, 8)
    assert a.definition(1, 8) == []
    assert a.document_links() == []


@pytest.mark.parametrize("eye, up, says", [
    # Found by the fuzzing: the length of an up of 1e308 overflowed in numpy (a RuntimeWarning).
    ((0.0, -10.0, 0.0), (0.0, 1e308, 0.0), "the camera up vector is zero or along the line of sight"),
    ((0.0, -1e308, 0.0), (0.0, 0.0, 1.0), "the camera's position is too far out to project"),
])
def test_a_camera_of_huge_numbers_is_refused_without_a_warning(eye, up, says):
    camera = Camera(eye=eye, center=(0.0, 1e308 if eye[1] < -1e300 else 0.0, 0.0), up=up, fov=30.0, near=0.1,
                    far=100.0, width=4, height=3)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        with pytest.raises(MopError) as refused:
            Renderer().render(**{**TRIANGLE, "camera": camera}, shading="FLAT")
    assert says in str(refused.value)



def test_a_lone_surrogate_in_the_editor_text_leaves_every_answer(tmp_path):
    """Found by the fuzzing: a lone surrogate (JSON lets a client send one)
    could not be counted in UTF-16, and every request on the document failed."""
    bodies_into(tmp_path)
    for text in (b"\xb7", b'LOAD "finger.body"\n1, 10 ROTATE "F\xb7", 1, 30 # \xed\xa0\x80\n'):
        lsp_target(text, tmp_path)  # raises BrokenPromise, naming what failed, if any answer does


def test_a_field_of_view_of_no_radians_is_refused():
    """Found by the fuzzing: 5e-324 degrees passed 0 < fov < 180, and the
    projection divided by its tangent, which is 0."""
    camera = dataclasses.replace(CAMERA, fov=5e-324)
    with pytest.raises(MopError, match="the field of view 5e-324 is too narrow to project"):
        Renderer().render(**{**TRIANGLE, "camera": camera}, shading="FLAT")
