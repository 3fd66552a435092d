"""latr: Learning with Active Teaching Request.

Deep reinforcement learning of tool force-adjustment skills that asks a teacher for help when
its rewards stop improving (see ``docs/`` and the paper's Sections II-IV).
"""

__version__ = "0.1.0"
