"""Spec loading: file → safe YAML → schema → validated model (:mod:`graspcli.spec.model`)."""

from graspcli.spec.build import load_spec, read_source

__all__ = ["load_spec", "read_source"]
