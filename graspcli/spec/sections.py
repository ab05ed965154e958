"""The model sections of the spec format, one module each.

A section module has ``KEY`` (its top-level key in a spec), ``SCHEMA`` (its JSON Schema),
``ANALYZER_OPTIONS`` (analyzer name → JSON Schema of that analyzer's options),
``build(builder, data, path, common) -> model`` and
``build_options(builder, name, options, path) -> dict``; optionally ``ANALYZER_SECTIONS``, the section
keys whose models make its analyzers available (default: its own ``KEY``). Listing a module here adds its
section to the schema, to spec loading and to the ``analyses`` keys.
"""

from graspcli.spec import closure, contact_dynamics, gravity_spring, planar, modal

SECTIONS = (planar, gravity_spring, contact_dynamics, modal, closure)
