"""The project's error and warning types for bad input.

Every rejection of a user's file, config value or argument is an ``InputError``: its
message names the file or field, the bad value and what would be valid. The CLI turns
it into exit status 2 with that message and no traceback. ``InputError`` derives from
``ValueError``, so code that caught ``ValueError`` before still catches it.
"""


class InputError(ValueError):
    """Bad input (a file, config value or argument), named with what would be valid."""


class MeshError(InputError):
    """A mesh file that cannot be used as an object (unreadable, empty, non-finite, too large)."""


class WeightsFileError(InputError):
    """A weights or metadata file of a policy or encoder directory that is unreadable,
    damaged or fails its recorded SHA-256 checksum."""


class OpenMeshWarning(UserWarning):
    """A mesh that is legal but not a closed volume (open, or a lone triangle): it is
    touched like any other, but its inertia is a bounding-box estimate."""


class UnverifiedWeightsWarning(UserWarning):
    """A weights file whose directory records no SHA-256 checksum, so damage to it cannot
    be detected (directories written before checksums were recorded)."""
