"""The one error family of hexlab.

Every error a user can cause (a bad file, a bad argument, bad geometry) is a
:class:`HexlabError` whose message names what is wrong, what was expected and
what came. Front ends (the CLI, the app) catch :class:`HexlabError` and show
its message as one line; anything else is a bug and keeps its traceback.
"""

from __future__ import annotations


class HexlabError(Exception):
    """Base class of every error hexlab raises on purpose."""


class InvalidInputError(HexlabError, ValueError):
    """An argument has the wrong shape, type or range."""


class RobotFileError(InvalidInputError):
    """A robot geometry file (TOML) is missing, malformed or invalid."""


class GaitFileError(InvalidInputError):
    """A gait file (CSV or JSON) is missing, malformed or invalid."""


class RunRecordError(HexlabError):
    """A run record folder is missing, incomplete or inconsistent."""


class FolderLockedError(RunRecordError):
    """A run or study folder is being written by another live process."""


class FileWriteError(HexlabError, OSError):
    """A file could not be written (read-only folder, full disk, ...); the old file is unchanged.

    Its message names the file and the reason; the ``errno`` is kept as an attribute, not
    printed (``[Errno 28]`` told a user nothing the words do not).
    """

    def __str__(self) -> str:
        return self.strerror if self.strerror else super().__str__()
