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


def _figure_texts(fig) -> str:
    return "\n".join(t.get_text() for ax in fig.axes for t in ax.texts + [ax.title])


def test_grasp_picture_treats_an_eigenvalue_within_the_tolerance_as_zero(example1_result):
    """An eigenvalue of −1.4e-14 with eigen_tolerance 3e-6 is zero for the analyzer, so the
    picture does not call it unstable; a clearly negative one it does."""
    from graspcli import plot
    from graspcli.io.hdf5 import read_result as read_tree

    root = read_tree(example1_result)
    lam = root["sliding/grasp/eigenvalues"]
    lam.data = lam.data.copy()
    lam.data[1:] = [-1.4e-14, -1.4e-14]
    fig = plot.make_figure(root, "grasp-sliding")
    assert "unstable" not in _figure_texts(fig).replace("contact — unstable", "")
    lam.data[2] = -1.4e3
    fig = plot.make_figure(root, "grasp-sliding")
    assert "unstable λ3" in _figure_texts(fig) and "unstable λ2" not in _figure_texts(fig)


def test_sweep_picture_marks_invalid_points_and_keeps_the_sweeps_range(tmp_path):
    """4 of 5 points are out of equilibrium (invalid): the margin curve has one point, the
    invalid ones are marked, the x range is the sweep's 0…0.01 m, and the title counts them."""
    from graspcli import plot
    from graspcli.io.hdf5 import read_result as read_tree

    res = tmp_path / "gs.h5"
    code, _, err = call("sweep", str(SPECS / "gravity_spring_always_stable.yaml"), "--vary",
                        "cog.point[0]=0:0.01:5", "-o", str(res))
    assert code == 0, err
    fig = plot.make_figure(read_tree(res), "sweep-gravity-spring")
    ax = fig.axes[0]
    lo, hi = ax.get_xlim()
    assert lo < 0 < 0.01 < hi and hi - lo < 0.02
    assert any("invalid or failed (4 points)" in t.get_text() for t in ax.get_legend().get_texts())
    assert "1 stable, 0 unstable, 0 marginal, 4 invalid, 0 failed" in ax.get_title()
