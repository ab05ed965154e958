"""The pipeline's provenance: versions named without importing what the command does not use."""

from __future__ import annotations

import subprocess
import sys

from tests.conftest import ROOT


def test_h5pys_version_is_read_without_importing_it_and_equals_its_own():
    probe = ("import sys; from graspcli.pipeline import installed_version as v; got = v('h5py'); "
             "loaded = 'h5py' in sys.modules; import h5py; print(got, h5py.__version__, loaded)")
    out = subprocess.run([sys.executable, "-c", probe], cwd=ROOT, capture_output=True, text=True, check=True).stdout
    got, actual, loaded = out.split()
    assert got == actual and loaded == "False"


def test_a_loaded_module_gives_its_own_version():
    import numpy

    from graspcli.pipeline import installed_version

    assert installed_version("numpy") == numpy.__version__


def test_the_provenance_names_the_versions(tmp_path):
    import h5py
    import numpy

    from graspcli import pipeline
    from graspcli.spec import load_spec

    attrs = pipeline.provenance(load_spec(str(ROOT / "specs" / "example1.yaml")), ["graspcli", "x"]).attrs
    assert attrs["h5py"] == h5py.__version__ and attrs["numpy"] == numpy.__version__
    assert attrs["command"] == "graspcli x"
