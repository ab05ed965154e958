"""Every size limit graspcli puts on its input, in one place (README "Limits" lists them).

The limits exist so that hostile or mistaken input — a stream of zeros on stdin, a spec of a
million keys, lists nested a thousand deep, a grid of 10¹² points — ends in a clear error
(exit 2) at once instead of exhausting memory or the interpreter's stack. Each is far above
what a real grasp needs (Example 1 is 2 kB, about 150 values, nested 8 deep).
"""

from __future__ import annotations

#: Bytes of one spec (file or stdin); stdin is read in chunks and cut off past this.
MAX_SPEC_BYTES = 5_000_000
#: Chunk size of that reading (bytes).
READ_CHUNK = 1 << 16
#: YAML keys and values (scalars, mappings, lists, aliases) in the text of a spec, counted
#: while parsing and before anything is built; also the cap on values after alias expansion.
MAX_SPEC_VALUES = 100_000
#: Nesting of YAML mappings and lists (a spec needs about 8 levels).
MAX_NESTING = 64
#: Characters of one expression string ("(1 + sqrt(3)) * 0.02").
MAX_EXPRESSION_LENGTH = 10_000
#: Nesting of parentheses and signs in one expression.
MAX_EXPRESSION_DEPTH = 100
#: Fingers of a grasp (planar, gravity-spring).
MAX_FINGERS = 64
#: Joints of one finger (planar) or of one chain (modal).
MAX_JOINTS = 64
#: Bytes of one URDF file a spec names (hand.urdf), read in chunks and cut off past this.
MAX_URDF_BYTES = 5_000_000
#: XML elements of one URDF file (a 24-joint hand with meshes has a few hundred).
MAX_URDF_ELEMENTS = 100_000
#: Points of one sweep range, and of the whole sweep grid.
MAX_SWEEP_POINTS = 10_000_000

#: (name, value, what) rows of the README table, in this order.
TABLE = (
    ("spec size", f"{MAX_SPEC_BYTES:,} bytes", "file or stdin; stdin is read in chunks and cut off past it"),
    ("YAML keys and values", f"{MAX_SPEC_VALUES:,}", "counted while parsing, and again after alias expansion"),
    ("YAML nesting", str(MAX_NESTING), "levels of mappings and lists"),
    ("expression length", f"{MAX_EXPRESSION_LENGTH:,} characters", "one expression string"),
    ("expression nesting", str(MAX_EXPRESSION_DEPTH), "parentheses and signs"),
    ("fingers", str(MAX_FINGERS), "per grasp (planar, gravity-spring)"),
    ("joints", str(MAX_JOINTS), "per finger (planar) or chain (modal, hand.fingers)"),
    ("URDF size", f"{MAX_URDF_BYTES:,} bytes", "the file hand.urdf names; read in chunks and cut off past it"),
    ("URDF elements", f"{MAX_URDF_ELEMENTS:,}", "XML elements of that file"),
    ("sweep grid", f"{MAX_SWEEP_POINTS:,} points", "per range and for the whole grid"),
)
