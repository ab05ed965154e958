"""graspcli: grasp-stability analysis of YAML grasp specifications."""

__version__ = "0.1.0"

#: Version of the result-file layout (HDF5 / JSON). Bump on any incompatible change.
FORMAT_VERSION = 1

#: Version of the spec format this release reads.
SPEC_FORMAT_VERSION = 1

#: The analyzers' names, in registry order (graspcli.analyzers.ANALYZERS, which a test keeps
#: equal), for help texts that must not import the analyzers to start up.
ANALYZER_NAMES = ("sliding", "rolling", "gravity-spring", "contact-dynamics", "modal", "closure")
