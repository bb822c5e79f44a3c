"""Errors of the study runner, under the ground station's GcsError.

Tree::

    GcsError                    (trisar_gcs.errors)
    └── StudyError              a study cannot run or resume as asked
        └── StudyMismatch       DIR holds a study of another seed, scenario or backend
"""

from __future__ import annotations

from trisar_gcs.errors import GcsError


class StudyError(GcsError):
    """A study cannot run or resume as asked."""


class StudyMismatch(StudyError):
    """The output directory holds records of a different study; resuming would mix them."""
