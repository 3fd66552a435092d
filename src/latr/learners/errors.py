"""The learners' exception, kept apart so that every learner module can raise it.

It is :class:`latr.core.loop.LATRError`, defined beside LATR's loop and config, which raise it too.
"""

from __future__ import annotations

from latr.core.loop import LATRError

__all__ = ["LATRError"]
