"""Building blocks of the spec schema shared by every section: quantities, transforms.

A quantity is a number or an expression string (``"pi/6"``, ``"30 deg"``); JSON Schema can
bound only the number form, so expression values are bounded again when the model is built
(:class:`graspcli.spec.build.Builder`).
"""

from __future__ import annotations

EXPR = {"type": "string", "minLength": 1,
        "description": ("an expression of numbers, + - * / ( ), pi, sqrt sin cos tan asin acos atan "
                        "atan2(y, x) exp log (radians), optionally ending in a unit")}


def quantity(description: str, unit_hint: str | None = None, **bounds) -> dict:
    """A number, or a string expression (checked, bounds included, when the model is built)."""
    desc = description + (f" Strings may carry a unit: {unit_hint}." if unit_hint else
                          " May be an expression string such as \"2*pi\".")
    return {"description": desc, "type": ["number", "string"], **bounds}


def obj(properties: dict, required: tuple[str, ...] = (), description: str = "") -> dict:
    out = {"type": "object", "additionalProperties": False, "properties": properties}
    if required:
        out["required"] = list(required)
    if description:
        out["description"] = description
    return out


LENGTH = quantity("Length in m.", "m, cm, mm")
ANGLE = quantity("Angle in rad.", "rad, deg (e.g. \"30 deg\", \"pi/6\")")

STEP = {
    "description": "One elementary step of a transform, applied left to right as in the paper: "
                   "tx/ty translate along the current x/y axis (m), rz rotates (rad), t: [x, y].",
    "type": "object", "minProperties": 1, "maxProperties": 1, "additionalProperties": False,
    "properties": {"tx": LENGTH, "ty": LENGTH, "rz": ANGLE,
                   "t": {"type": "array", "items": LENGTH, "minItems": 2, "maxItems": 2}},
}
TRANSFORM = {"description": "A planar transform as a list of steps, e.g. [{tx: 0.02}, {rz: 30 deg}].",
             "type": "array", "items": STEP}

POINT2 = {"type": "array", "items": LENGTH, "minItems": 2, "maxItems": 2, "description": "A point [x, y] in m."}



def vector(n: int, description: str, item: dict | None = None) -> dict:
    """A list of exactly ``n`` quantities."""
    return {"type": "array", "items": item or {"type": ["number", "string"]}, "minItems": n, "maxItems": n,
            "description": description}


def matrix(n: int, m: int, description: str) -> dict:
    """An ``n`` × ``m`` matrix as a list of rows of quantities."""
    return {"type": "array", "items": vector(m, "a row"), "minItems": n, "maxItems": n, "description": description}


def square_or_diagonal(n: int, description: str) -> dict:
    """An ``n`` × ``n`` matrix as ``n`` rows, or as its diagonal: ``n`` quantities (all rows or
    all numbers; :meth:`graspcli.spec.build.Builder.square_or_diagonal` checks the mix)."""
    row = {"type": ["array", "number", "string"], "items": {"type": ["number", "string"]},
           "minItems": n, "maxItems": n, "description": "a row, or a diagonal entry"}
    return {"type": "array", "items": row, "minItems": n, "maxItems": n,
            "description": description + f" As {n} rows, or as the diagonal [d1, …, d{n}]."}


#: A name that becomes a group name in the result files: not empty, no "/", not "." or "..",
#: and not a word the JSON layout reserves.
NAME = {"type": "string", "pattern": r"^(?!\.{1,2}$)(?!(attrs|description|nonfinite)$)[^/]+$",
        "description": "A name (it names a group in the result file): no '/', not '.', 'attrs', "
                       "'description' or 'nonfinite'."}
