"""Tool environments of paper IV-B/IV-C on the simulated humanoid (:mod:`latr.robot`).

- :mod:`~latr.envs.tools.hacksaw`: :class:`~latr.envs.tools.hacksaw.HacksawEnv`, one
  reciprocation of a hacksaw per episode, rewarded by the sound of each frame
  (``latr/Hacksaw-v0``).
- :mod:`~latr.envs.tools.kanna`: :class:`~latr.envs.tools.kanna.KannaEnv`, one pull of a
  Japanese planer per episode, +1/-1 by a simulated expert at the stroke's end
  (``latr/Kanna-v0``).
- :mod:`~latr.envs.tools.base`: :class:`~latr.envs.tools.base.ToolEnv`, what the two share
  (per-hand target forces on the simulator, the state, stepping, teaching).
- :mod:`~latr.envs.tools.hacksaw_data`: scripted strokes (expert, too light, too hard, uneven)
  recorded in that environment, the data set of the sound classifier.
"""

from latr.envs.tools.hacksaw import (
    FrameJudge,
    HacksawConfig,
    HacksawEnv,
    HacksawError,
    HacksawMotion,
    OracleConfig,
    TeachingRun,
)
from latr.envs.tools.kanna import ExpertConfig, KannaConfig, KannaEnv, KannaError, KannaMotion

__all__ = [
    "ExpertConfig",
    "FrameJudge",
    "HacksawConfig",
    "HacksawEnv",
    "HacksawError",
    "HacksawMotion",
    "KannaConfig",
    "KannaEnv",
    "KannaError",
    "KannaMotion",
    "OracleConfig",
    "TeachingRun",
]
