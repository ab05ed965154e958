"""Each picture renders to a real, non-trivial file from the example results."""

import io

import pytest
from rich.console import Console

from graspcli.cli import Environment, run
from conftest import ROOT, SPECS

pytest.importorskip("matplotlib")


def call(*argv):
    env = Environment(stdout=Console(file=io.StringIO(), width=120), stderr=Console(file=io.StringIO(), width=120))
    return run(list(argv), env), env.stdout.file.getvalue(), env.stderr.file.getvalue()


@pytest.fixture(scope="module")
def example1_result(tmp_path_factory):
    out = tmp_path_factory.mktemp("plot") / "ex1.h5"
    assert call("analyze", str(SPECS / "example1.yaml"), "-o", str(out))[0] == 0
    return out


def png_size(path):
    from PIL import Image  # matplotlib depends on pillow

    with Image.open(path) as im:
        return im.size


@pytest.mark.parametrize("which", ["grasp-sliding", "grasp-rolling"])
def test_grasp_pictures_render(tmp_path, example1_result, which):
    out = tmp_path / f"{which}.png"
    code, _, err = call("plot", str(example1_result), "--plot", which, "-o", str(out))
    assert code == 0, err
    assert out.stat().st_size > 20_000
    assert png_size(out) == (825, 660)


@pytest.mark.parametrize("suffix", [".svg", ".pdf"])
def test_vector_formats_render(tmp_path, example1_result, suffix):
    out = tmp_path / f"g{suffix}"
    assert call("plot", str(example1_result), "-o", str(out))[0] == 0
    head = out.read_bytes()[:5]
    assert head.startswith(b"%PDF") if suffix == ".pdf" else b"<?xml" in out.read_bytes()[:100]


def test_sweep_maps_render_for_one_and_two_axes(tmp_path):
    for n, extra in ((1, []), (2, ["--vary", "fingers[*].contact.normal_force=5:60:6"])):
        res = tmp_path / f"s{n}.h5"
        code, _, err = call("sweep", str(SPECS / "example1.yaml"), "--vary",
                            "fingers[*].contact.kappa_object=-100:100:9", *extra, "-o", str(res))
        assert code == 0, err
        code, listed, _ = call("plot", str(res), "--list")
        assert "sweep-sliding" in listed and "sweep-rolling" in listed
        out = tmp_path / f"s{n}.png"
        assert call("plot", str(res), "--plot", "sweep-rolling", "-o", str(out))[0] == 0
        assert out.stat().st_size > 10_000


def test_unknown_picture_and_bad_suffix_exit_2(tmp_path, example1_result):
    assert call("plot", str(example1_result), "--plot", "nope", "-o", str(tmp_path / "x.png"))[0] == 2
    assert call("plot", str(example1_result), "-o", str(tmp_path / "x.gif"))[0] == 2
    assert not list(tmp_path.iterdir())


def test_gravity_spring_cone_picture_renders(tmp_path):
    res = tmp_path / "gs.h5"
    assert call("analyze", str(SPECS / "gravity_spring_cone.yaml"), "-o", str(res))[0] == 0
    out = tmp_path / "cone.png"
    code, _, err = call("plot", str(res), "--plot", "cone-gravity-spring", "-o", str(out))
    assert code == 0, err
    assert out.stat().st_size > 20_000


def test_contact_dynamics_eigenvalue_picture_renders(tmp_path):
    res = tmp_path / "cd.h5"
    assert call("analyze", str(SPECS / "contact_dynamics_example5_ellipsoid.yaml"), "-o", str(res))[0] == 0
    out = tmp_path / "eig.png"
    code, _, err = call("plot", str(res), "--plot", "eigenvalues-contact-dynamics", "-o", str(out))
    assert code == 0, err
    assert out.stat().st_size > 20_000


def test_modal_eigenvalue_and_response_pictures_render(tmp_path):
    res = tmp_path / "modal.h5"
    assert call("analyze", str(SPECS / "modal_three_finger_cylinder.yaml"), "-o", str(res))[0] == 0
    for which in ("eigenvalues-modal", "response-modal"):
        out = tmp_path / f"{which}.png"
        code, _, err = call("plot", str(res), "--plot", which, "-o", str(out))
        assert code == 0, err
        assert out.stat().st_size > 20_000
