"""The spoken request: the robot says "Help!" when it asks for teaching (paper II-B).

"When the robot determines that teaching is necessary, it asks humans for help by voice." A
:class:`Speaker` says a text through an offline text-to-speech engine (espeak-ng, a Debian
package: ``apt-get install espeak-ng``), shows it on screen and logs it. Where the engine or an
audio device is missing it degrades to the printed message with one warning, never an error:
a training run must not stop because a laptop has no speakers.

:class:`SpokenRequests` wraps any teacher (:class:`latr.core.teacher.Teacher`) so that each
request is spoken before the teaching starts (``latr train --speak``).
"""

from __future__ import annotations

import logging
import shutil
import subprocess
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from latr.core.teacher import Demonstration, Teacher

logger = logging.getLogger(__name__)

INSTALL_HINT = "install espeak-ng (Debian/Ubuntu: apt-get install espeak-ng)"
"""What to do when the engine is missing."""


class SpeechError(RuntimeError):
    """Speech could not be synthesised to a file (the message says why and what to do)."""


@dataclass(frozen=True)
class SpeechConfig:
    """What the robot says and how."""

    text: str = "Help!"
    """The request (paper II-B: the robot asks for help by voice)."""
    engine: str = "espeak-ng"
    """The text-to-speech program (espeak-ng's command line: ``-v``, ``-s``, ``-w``)."""
    voice: str = "en"
    """The engine's voice."""
    words_per_minute: int = 150
    """Speaking rate."""
    timeout: float = 10.0
    """Longest wait for the engine [s]."""
    audio: bool = True
    """Play through the audio device (False: only show and log the text)."""

    def __post_init__(self) -> None:
        if not isinstance(self.text, str) or not self.text.strip():
            raise ValueError(f"SpeechConfig.text must be a non-empty string, got {self.text!r}")
        if not (isinstance(self.words_per_minute, int) and 80 <= self.words_per_minute <= 450):
            raise ValueError(
                f"SpeechConfig.words_per_minute must be an int in [80, 450], got "
                f"{self.words_per_minute!r}"
            )
        if not self.timeout > 0:
            raise ValueError(f"SpeechConfig.timeout must be > 0, got {self.timeout!r}")


class Speaker:
    """Says texts aloud where it can, and always shows and logs them.

    Args:
        config: what to say and how (default :class:`SpeechConfig`).
        echo: where the text is shown (default ``print``; None: not shown, only logged).
    """

    def __init__(
        self, config: SpeechConfig | None = None, echo: Callable[[str], None] | None = print
    ) -> None:
        self.config = config if config is not None else SpeechConfig()
        self.echo = echo
        self.warned = False
        self.spoken = 0

    def _command(self, text: str, wav: Path | None = None) -> list[str]:
        c = self.config
        cmd = [c.engine, "-v", c.voice, "-s", str(c.words_per_minute)]
        if wav is not None:
            cmd += ["-w", str(wav)]
        return [*cmd, "--", text]

    def say(self, text: str | None = None) -> bool:
        """Show, log and (where possible) speak ``text`` (default the configured request).

        Returns:
            True if the engine played it; False if it was only shown (no engine, no audio
            device, or ``audio=False``). The first failure to play is warned about, once.
        """
        words = self.config.text if text is None else text
        if self.echo is not None:
            self.echo(f"robot: {words}")
        logger.info("robot says: %s", words)
        if not self.config.audio:
            return False
        problem = self._play(words)
        if problem is None:
            self.spoken += 1
            return True
        if not self.warned:
            self.warned = True
            logger.warning("the request is shown, not spoken: %s", problem)
        return False

    def _run(self, words: str, wav: Path | None = None) -> subprocess.CompletedProcess[str]:
        """Run the engine on ``words`` (into ``wav`` if given).

        Raises:
            SpeechError: no engine (with how to install it), or it could not run or timed out.
        """
        if shutil.which(self.config.engine) is None:
            raise SpeechError(f"no speech engine {self.config.engine!r}; {INSTALL_HINT}")
        try:
            return subprocess.run(
                self._command(words, wav),
                capture_output=True,
                text=True,
                timeout=self.config.timeout,
                check=False,
            )
        except (OSError, subprocess.TimeoutExpired) as err:
            raise SpeechError(f"{self.config.engine} failed ({type(err).__name__}: {err})") from err

    def _play(self, words: str) -> str | None:
        """Play ``words``; None on success, else why it could not."""
        try:
            done = self._run(words)
        except SpeechError as err:
            return str(err)
        # espeak-ng exits 0 when the audio device is missing but says so on stderr
        err_text = done.stderr.strip()
        if done.returncode != 0 or "error" in err_text.lower():
            last = err_text.splitlines()[-1] if err_text else f"exit status {done.returncode}"
            return f"no usable audio device ({self.config.engine}: {last})"
        return None

    def synthesize(self, path: str | Path, text: str | None = None) -> Path:
        """Write the spoken ``text`` (default the request) to a WAV file.

        Raises:
            SpeechError: no engine (with how to install it), or the engine failed.
        """
        words = self.config.text if text is None else text
        out = Path(path)
        done = self._run(words, out)
        if done.returncode != 0 or not out.is_file() or out.stat().st_size <= 44:
            raise SpeechError(
                f"{self.config.engine} wrote no speech to {out} (exit status "
                f"{done.returncode}: {done.stderr.strip()[-200:]})"
            )
        return out


class SpokenRequests:
    """A teacher whose every request is first spoken (:class:`Speaker`), then taught.

    Implements :class:`latr.core.teacher.Teacher` by delegation: the spaces, the teaching and
    ``describe`` are the wrapped teacher's.
    """

    def __init__(self, teacher: Teacher, speaker: Speaker | None = None) -> None:
        self.teacher = teacher
        self.speaker = speaker if speaker is not None else Speaker()
        self.observation_space = teacher.observation_space
        self.action_space = teacher.action_space

    def demonstrate(self, rng: np.random.Generator) -> Demonstration | None:
        """Say the request, then let the wrapped teacher teach."""
        self.speaker.say()
        return self.teacher.demonstrate(rng)

    def describe(self) -> dict[str, Any]:
        """The wrapped teacher's description, with the spoken request."""
        inner = getattr(self.teacher, "describe", None)
        desc: dict[str, Any] = dict(inner()) if callable(inner) else {}
        desc["spoken_request"] = {
            "text": self.speaker.config.text,
            "engine": self.speaker.config.engine,
            "spoken": self.speaker.spoken,
        }
        return desc


__all__ = ["Speaker", "SpeechConfig", "SpeechError", "SpokenRequests"]
