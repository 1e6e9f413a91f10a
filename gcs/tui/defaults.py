"""The profile the TUI (and ``gcs preflight``) start from when none is given, without Textual."""

from __future__ import annotations

from importlib import resources
from pathlib import Path

from gcs.profile import Profile, load_profile

__all__ = ["DEFAULT_PROFILE", "default_profile"]

#: The profile the TUI starts from when none is given: shipped in the package
#: (gcs/data/profiles; ``profiles/tuned-smcft-50hz.yaml`` in the source tree links to it).
DEFAULT_PROFILE = "tuned-smcft-50hz.yaml"


def default_profile(path: str | Path | None = None) -> Profile:
    """``path``, else the shipped :data:`DEFAULT_PROFILE` (package data, whatever the cwd).

    Raises
    ------
    ProfileError
        The given file is not a valid profile.
    """
    if path is not None:
        return load_profile(path)
    shipped = resources.files("gcs").joinpath("data", "profiles", DEFAULT_PROFILE)
    with resources.as_file(shipped) as file:
        return load_profile(file)
