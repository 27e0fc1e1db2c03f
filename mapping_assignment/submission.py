"""Load a student's ``mapping.py`` and call it, reporting errors in its own terms.

The file is loaded from its path under a private module name, so any
file name works and the stub in this package never shadows it. An
exception raised while the submission runs becomes ``SubmissionError``
whose traceback lists only the submission's own lines.
"""

from __future__ import annotations

import importlib.util
import os
import traceback
from pathlib import Path
from types import ModuleType
from typing import Any

from .cells import MAPPING_ARGUMENTS
from .course_imports import install_course_modules

__all__ = ["SubmissionError", "load_submission", "make_mapping", "student_traceback"]

MODULE_NAME = "submitted_mapping"


class SubmissionError(Exception):
    """The submission failed; ``phase`` says where, ``details`` is its traceback."""

    def __init__(self, phase: str, details: str) -> None:
        super().__init__(f"{phase}:\n{details}")
        self.phase = phase
        self.details = details


def student_traceback(error: BaseException, path: Path) -> str:
    """The traceback of ``error`` cut to the frames of the file at ``path``."""
    wanted = os.path.realpath(path)
    frames = [
        frame for frame in traceback.extract_tb(error.__traceback__) if os.path.realpath(frame.filename) == wanted
    ]
    lines = ["Traceback (most recent call last):\n"] if frames else []
    lines += traceback.format_list(frames)
    lines += traceback.format_exception_only(type(error), error)
    return "".join(lines).rstrip("\n")


def load_submission(path: str | os.PathLike[str]) -> ModuleType:
    """Import the submission at ``path``; raises ``SubmissionError`` if that fails."""
    path = Path(path).resolve()
    install_course_modules()
    spec = importlib.util.spec_from_file_location(MODULE_NAME, path)
    if spec is None or spec.loader is None:
        raise SubmissionError("loading the submission", f"{path}: cannot be loaded as a Python file")
    module = importlib.util.module_from_spec(spec)
    try:
        spec.loader.exec_module(module)
    except SyntaxError as error:
        details = "".join(traceback.format_exception_only(type(error), error)).rstrip("\n")
        raise SubmissionError("importing the submission", details) from None
    except Exception as error:
        raise SubmissionError("importing the submission", student_traceback(error, path)) from None
    if not isinstance(getattr(module, "Mapping", None), type):
        raise SubmissionError("importing the submission", f"{path.name} defines no class Mapping")
    return module


def make_mapping(module: ModuleType, radius: int, optional: Any = None) -> Any:
    """``module.Mapping`` built with the course's cell values and ``radius``."""
    try:
        return module.Mapping(radius=radius, optional=optional, **MAPPING_ARGUMENTS)
    except Exception as error:
        path = Path(module.__file__ or "")
        raise SubmissionError("creating Mapping(...)", student_traceback(error, path)) from None
