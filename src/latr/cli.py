"""``latr``: the command-line interface.

``latr train``                 one run (plain or LATR) with its logs and saved agent
``latr reproduce pendulum``    Fig. 3 and Table I of the paper (IV-A)
``latr reproduce hacksaw``     Fig. 8 and the teaching requests of the paper (IV-B)
``latr plot DIR``              figures of a run or a sweep directory
``latr evaluate DIR``          success of saved agents, greedy and epsilon-greedy
``latr bench``                 per-frame learning latency against plain SB3 DQN
``latr report teaching RUN``   the cost of teaching: the teacher's time per run and skill
``latr expert ...``            train and record the pendulum's expert teacher
``latr robot ...``             the simulated humanoid of Section II
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Annotated, Any, NoReturn

import typer

from latr.core.schedule import DemoSchedule
from latr.core.teacher import Teacher
from latr.core.trigger import TeachingTrigger
from latr.robot.robot_cli import app as robot_app
from latr.sound.sound_cli import app as sound_app

app = typer.Typer(help="Learning with Active Teaching Request (LATR).", no_args_is_help=True)
app.add_typer(robot_app, name="robot")
app.add_typer(sound_app, name="sound")
reproduce_app = typer.Typer(help="Reproduce the paper's experiments.", no_args_is_help=True)
app.add_typer(reproduce_app, name="reproduce")
report_app = typer.Typer(help="Reports over finished runs.", no_args_is_help=True)
app.add_typer(report_app, name="report")
demos_app = typer.Typer(help="Demonstration files and datasets.", no_args_is_help=True)
app.add_typer(demos_app, name="demos")

try:  # the expert's commands live with the expert
    from latr.experiments.expert_cli import app as expert_app

    app.add_typer(expert_app, name="expert")
except ImportError:  # pragma: no cover
    pass

TEACHERS = (
    "expert | recorded:PATH | policy:MODEL.zip | console[:SECONDS_PER_FRAME] | "
    "web[:SECONDS_PER_FRAME] | none"
)


def _fail(message: str) -> NoReturn:
    typer.secho(f"error: {message}", fg=typer.colors.RED, err=True)
    raise typer.Exit(2)


def _check_out(out: Path) -> None:
    """Fail unless ``out`` is, or can be created as, a writable directory (creates nothing)."""
    from latr.experiments.files import OutputError, check_writable_dir

    try:
        check_writable_dir(out, "--out")
    except OutputError as err:
        _fail(str(err))


def _check_input_dir(path: Path, what: str) -> None:
    """Fail unless ``path`` is an existing directory."""
    if not path.is_dir():
        _fail(f"{path} is not a directory; give {what}")


def _parse_ir(ir: str | None) -> float | None:
    if ir is None or ir.lower() == "none":
        return None
    try:
        value = math.inf if ir.lower() in ("inf", "infinity") else float(ir)
    except ValueError:
        _fail(f"--ir must be a number >= 0, 'inf' or 'none' (plain algorithm), got {ir!r}")
    if not value >= 0:
        _fail(f"--ir must be >= 0 (0 never asks, inf always asks), got {ir}")
    return value


ToolBackend = Annotated[
    str, typer.Option(help="sb3 (a pool of processes) | ray (the runs as Ray tasks)")
]
"""``--backend`` of the tool reproductions (see :func:`_cluster`)."""
DemoLabels = Annotated[
    str,
    typer.Option(
        help="the demonstrations' actions: estimator (Algorithm 4) | hidden (an ablation: "
        "the simulated person's true force changes, which a real person's are not)"
    ),
]
"""``--demo-labels`` of the tool reproductions (checked against ``DEMO_LABELS``)."""
RayAddress = Annotated[
    str | None, typer.Option(help="--backend ray: a Ray cluster's address (default: local)")
]
"""``--address`` of the reproductions."""


def _cluster(backend: str, address: str | None) -> str | None:
    """The ``cluster`` of a tool reproduction from ``--backend`` and ``--address``."""
    if backend not in ("sb3", "ray"):
        _fail(f"unknown --backend {backend!r}; valid: sb3, ray")
    if address is not None and backend != "ray":
        _fail("--address is for --backend ray")
    return (address or "local") if backend == "ray" else None


def _check_demo_labels(value: str) -> None:
    """Refuse a ``--demo-labels`` outside ``DEMO_LABELS``."""
    from latr.learners.sb3 import DEMO_LABELS

    if value not in DEMO_LABELS:
        _fail(f"unknown --demo-labels {value!r}; valid: {', '.join(DEMO_LABELS)}")


def make_teacher(
    spec: str, env_id: str, seed: int, web_options: dict[str, Any] | None = None
) -> Teacher | None:
    """A teacher from its command-line spelling (see ``TEACHERS``).

    ``web_options``: more fields of :class:`latr.teachers.web.WebConfig` for ``web``.
    """
    import gymnasium as gym

    from latr.teachers.policy import PolicyTeacher
    from latr.teachers.recorded import RecordedTeacher, default_pendulum_teacher

    env = gym.make(env_id)
    kind, _, arg = spec.partition(":")
    if kind == "none":
        return None
    if kind == "expert":
        if env_id != "latr/SparseCartPole-v0":
            _fail(f"the shipped expert teaches latr/SparseCartPole-v0 only, not {env_id}")
        return default_pendulum_teacher(env.observation_space, env.action_space)
    if kind == "recorded" and arg:
        return RecordedTeacher(arg, env.observation_space, env.action_space)
    if kind == "console":
        from latr.teachers.console import ConsoleConfig, ConsoleTeacher

        try:
            seconds = float(arg) if arg else ConsoleConfig().frame_seconds
        except ValueError:
            _fail(f"--teacher console:SECONDS wants a number of seconds per frame, got {arg!r}")
        return ConsoleTeacher(env_id, ConsoleConfig(frame_seconds=seconds))  # checks the range
    if kind == "web":
        import atexit

        from latr.teachers.web import WebConfig, WebTeacher

        try:
            seconds = float(arg) if arg else WebConfig().frame_seconds
        except ValueError:
            _fail(f"--teacher web:SECONDS wants a number of seconds per frame, got {arg!r}")
        web = WebTeacher(env_id, WebConfig(frame_seconds=seconds, **(web_options or {})))
        atexit.register(web.close)
        typer.echo(f"teaching console: {web.url} (open it in a browser)")
        return web
    if kind == "policy" and arg:
        from latr.learners.sb3 import load_model_file

        # pickle-free: the spaces come from the env and must match the model's
        return PolicyTeacher(load_model_file(arg, env=env, device="cpu"), env_id, seed=seed)
    _fail(f"unknown teacher {spec!r}; valid: {TEACHERS}")
    return None


def _command_line() -> str:
    """This invocation as a shell command, for the provenance line of a written table."""
    import shlex
    import sys

    return "latr " + " ".join(shlex.quote(a) for a in sys.argv[1:])


@app.command()
def train(
    out: Annotated[Path, typer.Option(help="run directory (created)")],
    env: Annotated[str, typer.Option(help="Gymnasium id")] = "latr/SparseCartPole-v0",
    algo: Annotated[str, typer.Option(help="dqn | qrdqn | ddpg | td3 | sac")] = "dqn",
    ir: Annotated[str | None, typer.Option(help="LATR's ir (number, inf); none = plain")] = "1.0",
    seed: Annotated[int, typer.Option(min=0)] = 0,
    episodes: Annotated[int, typer.Option(min=1)] = 750,
    teacher: Annotated[str, typer.Option(help=TEACHERS)] = "expert",
    window: Annotated[int, typer.Option("--k", help="k of checkTeaching")] = TeachingTrigger.window,
    interval: Annotated[
        int, typer.Option("--m", help="m: check every m-th episode")
    ] = TeachingTrigger.interval,
    rule: Annotated[str, typer.Option(help="paper | sign_aware")] = TeachingTrigger.rule,
    strict: Annotated[
        bool, typer.Option(help="request when the ratio is < ir (Algorithm 2: <=)")
    ] = TeachingTrigger.strict,
    n_demo_ini: float = DemoSchedule.n_demo_ini,
    decay_ratio: Annotated[float, typer.Option(help="r_d")] = DemoSchedule.decay_ratio,
    demo_updates_in_warmup: Annotated[
        bool, typer.Option(help="demonstration updates also during SB3's warm-up")
    ] = True,
    overwrite: Annotated[
        bool, typer.Option(help="replace the run that --out already holds")
    ] = False,
    max_requests: Annotated[
        int | None, typer.Option(min=0, help="teaching budget: most requests in the run")
    ] = None,
    max_teaching_minutes: Annotated[
        float | None,
        typer.Option(min=0.0, help="teaching budget: most minutes of the teacher's time"),
    ] = None,
    speak: Annotated[
        bool,
        typer.Option(
            help="say each request aloud (espeak-ng; shown and logged where it cannot speak)"
        ),
    ] = False,
    speak_text: Annotated[str, typer.Option(help="what the robot says with --speak")] = "Help!",
    web_host: Annotated[
        str, typer.Option(help="--teacher web: address to serve on (others than 127.0.0.1 warn)")
    ] = "127.0.0.1",
    web_port: Annotated[
        int, typer.Option(min=0, max=65535, help="--teacher web: port (0: any free one)")
    ] = 8765,
    web_timeout: Annotated[
        float,
        typer.Option(help="--teacher web: seconds without a browser before a request is rejected"),
    ] = 60.0,
) -> None:
    """Train one run; writes episodes.csv, summary.json, agent/ and tb/ (TensorBoard).

    LATR runs also write teachings.csv (each request's outcome and the teacher's time).
    """
    import gymnasium as gym
    from rich.progress import Progress

    from latr.core.teacher import TeachingError
    from latr.experiments.files import check_run_dir, clear_run_dir
    from latr.experiments.runner import TrainSpec, check_algorithm, check_env_id, run_training
    from latr.learners.sb3 import LATRConfig, LATRError

    if teacher.partition(":")[0] == "web":  # renders MuJoCo offscreen: GL before MuJoCo loads
        from latr.robot.render import ensure_gl

        ensure_gl()
    try:
        check_run_dir(out, overwrite)
        check_env_id(env)
        check_algorithm(algo, gym.make(env).action_space, env)
        ir_value = _parse_ir(ir)
        latr = (
            None
            if ir_value is None
            else LATRConfig(
                trigger=TeachingTrigger(window, ir_value, interval, rule, strict),  # type: ignore[arg-type]
                schedule=DemoSchedule(n_demo_ini, decay_ratio),
                seed=seed,
                demo_updates_in_warmup=demo_updates_in_warmup,
                max_requests=max_requests,
                max_teaching_seconds=(
                    None if max_teaching_minutes is None else 60.0 * max_teaching_minutes
                ),
            )
        )
        web_options = {"host": web_host, "port": web_port, "abandon_seconds": web_timeout}
        the_teacher = make_teacher(teacher, env, seed, web_options) if latr is not None else None
        if speak and the_teacher is not None:
            from latr.teachers.console import ConsoleTeacher
            from latr.teachers.speech import Speaker, SpeechConfig, SpokenRequests

            speaker = Speaker(SpeechConfig(text=speak_text))
            from latr.teachers.web import WebTeacher

            if isinstance(the_teacher, ConsoleTeacher | WebTeacher):  # shows its own request
                the_teacher.speaker = speaker
            else:
                the_teacher = SpokenRequests(the_teacher, speaker)
        spec = TrainSpec(env_id=env, algorithm=algo, latr=latr, seed=seed, episodes=episodes)
        if overwrite:  # every input is valid: the old run can go
            clear_run_dir(out)
        with Progress() as bar:
            task = bar.add_task(f"{algo} ir={ir} seed={seed}", total=episodes)
            summary = run_training(
                spec, out, the_teacher, on_episode=lambda n: bar.update(task, completed=n)
            )
    except (LATRError, TeachingError, ValueError) as err:
        _fail(str(err))
    typer.echo(
        f"{summary['episodes']} episodes, {summary['timesteps']} frames, "
        f"mean reward {summary['mean_reward']:.3f}, success {summary['success_rate']}, "
        f"requests {summary['requests']} -> {out}"
    )


@reproduce_app.command("pendulum")
def reproduce_pendulum(
    out: Annotated[Path, typer.Option(help="output directory (resumes what it holds)")],
    quick: Annotated[bool, typer.Option(help="small version: 2 seeds x 40 episodes")] = False,
    workers: Annotated[
        int | None, typer.Option(min=1, help="parallel processes (default: CPUs)")
    ] = None,
    seeds: Annotated[int | None, typer.Option(min=1, help="override the number of seeds")] = None,
    episodes: Annotated[int | None, typer.Option(min=1, help="override episodes")] = None,
    n_demo_ini: Annotated[float | None, typer.Option(help="override N_demo_ini")] = None,
    decay_ratio: Annotated[float | None, typer.Option(help="override r_d")] = None,
    ir: Annotated[
        list[float] | None, typer.Option(help="LATR's ir, repeatable (default 0.5, 1, 10)")
    ] = None,
    dqn: Annotated[bool, typer.Option(help="include the plain DQN baseline")] = True,
    gamma: Annotated[float | None, typer.Option(help="override the discount (0.95)")] = None,
    target_update_interval: Annotated[
        int | None, typer.Option(min=1, help="override the target copy interval in frames (100)")
    ] = None,
    demo_updates_in_warmup: Annotated[
        bool | None,
        typer.Option(help="demonstration updates also during SB3's warm-up (default: yes)"),
    ] = None,
    backend: Annotated[
        str,
        typer.Option(
            help="sb3 (one run per process) | fast (batches of runs in lockstep, "
            "latr.learners.fast) | ray (sb3's runs as Ray tasks)"
        ),
    ] = "sb3",
    address: RayAddress = None,
) -> None:
    """DQN and LATR (ir = 0.5, 1, 10) on the sparse pendulum: fig3.png, table1.csv/.md."""
    from dataclasses import replace

    from latr.experiments.pendulum_results import PendulumSettings, requests_summary
    from latr.experiments.pendulum_sweep import reproduce

    _check_out(out)
    s = PendulumSettings.quick() if quick else PendulumSettings()
    overrides: dict[str, Any] = {
        "seeds": seeds,
        "episodes": episodes,
        "irs": tuple(ir) if ir else None,
    }
    latr_overrides: dict[str, Any] = {
        "n_demo_ini": n_demo_ini,
        "decay_ratio": decay_ratio,
        "demo_updates_in_warmup": demo_updates_in_warmup,
    }
    q_overrides: dict[str, Any] = {"gamma": gamma, "target_update_interval": target_update_interval}
    try:  # the settings check themselves (ir >= 0, gamma in (0, 1], ...)
        q = replace(s.dqn, **{k: v for k, v in q_overrides.items() if v is not None})
        latr = s.latr.with_params(**{k: v for k, v in latr_overrides.items() if v is not None})
        chosen = {k: v for k, v in overrides.items() if v is not None}
        s = replace(s, include_dqn=dqn, dqn=q, latr=latr, **chosen)
    except ValueError as err:
        hint = " (give --ir or keep --dqn)" if "nothing to run" in str(err) else ""
        _fail(f"{err}{hint}")
    try:
        reproduce(out, s, workers=workers, backend=backend, address=address)
    except (FileNotFoundError, ValueError) as err:
        _fail(str(err))
    typer.echo(requests_summary(out, s))
    typer.echo(f"wrote {out / 'fig3.png'}, {out / 'table1.csv'}, {out / 'table1.md'}")


@reproduce_app.command("hacksaw")
def reproduce_hacksaw(
    out: Annotated[Path, typer.Option(help="output directory (resumes what it holds)")],
    quick: Annotated[bool, typer.Option(help="small version: 1 seed x 8 episodes")] = False,
    seeds: Annotated[int | None, typer.Option(min=1, help="runs per algorithm (3)")] = None,
    episodes: Annotated[int | None, typer.Option(min=1, help="episodes per run (110)")] = None,
    workers: Annotated[
        int | None, typer.Option(min=1, help="parallel processes (default: CPUs)")
    ] = None,
    reward: Annotated[
        str | None,
        typer.Option(
            help="the judge: classifier (the sound classifier; the default, needs its weights) "
            "| oracle (the cutting model)"
        ),
    ] = None,
    ir: Annotated[float | None, typer.Option(help="override LATR's ir (1.0)")] = None,
    n_demo_ini: Annotated[float | None, typer.Option(help="override N_demo_ini (10)")] = None,
    decay_ratio: Annotated[float | None, typer.Option(help="override r_d (2)")] = None,
    dqn: Annotated[bool, typer.Option(help="include the DQN baseline")] = True,
    demo_labels: DemoLabels = "estimator",
    backend: ToolBackend = "sb3",
    address: RayAddress = None,
) -> None:
    """LATR and DQN on the hacksaw, taught by a simulated person: fig8.png, summary.csv/.md."""
    from dataclasses import replace

    from latr.envs.tools.hacksaw import REWARDS
    from latr.experiments.hacksaw_reproduction import HacksawSettings, reproduce

    _check_out(out)
    judge = reward if reward is not None else "classifier"
    if judge not in REWARDS:
        _fail(f"unknown --reward {reward!r}; valid: {', '.join(REWARDS)}")
    s = HacksawSettings.quick() if quick else HacksawSettings()
    overrides: dict[str, Any] = {"seeds": seeds, "episodes": episodes}
    latr_overrides: dict[str, Any] = {
        "improve_threshold": ir,
        "n_demo_ini": n_demo_ini,
        "decay_ratio": decay_ratio,
    }
    _check_demo_labels(demo_labels)
    try:  # the settings check themselves (ir >= 0, N_demo_ini >= 0, ...)
        chosen = {k: v for k, v in overrides.items() if v is not None}
        latr = s.latr.with_params(
            demo_labels=demo_labels,
            **{k: v for k, v in latr_overrides.items() if v is not None},
        )
        s = replace(
            s,
            include_dqn=dqn,
            latr=latr,
            env=replace(s.env, reward=judge),
            **chosen,
        )
        reproduce(out, s, workers=workers, cluster=_cluster(backend, address))
    except (FileNotFoundError, ValueError) as err:
        _fail(str(err))
    typer.echo((out / "summary.md").read_text())
    typer.echo(f"wrote {out / 'fig8.png'}, {out / 'summary.csv'}, {out / 'summary.md'}")


@reproduce_app.command("kanna")
def reproduce_kanna(
    out: Annotated[Path, typer.Option(help="output directory (resumes what it holds)")],
    quick: Annotated[bool, typer.Option(help="small version: 1 seed x 8 episodes")] = False,
    seeds: Annotated[int | None, typer.Option(min=1, help="runs per algorithm (3)")] = None,
    episodes: Annotated[int | None, typer.Option(min=1, help="episodes per run (400)")] = None,
    workers: Annotated[
        int | None, typer.Option(min=1, help="parallel processes (default: CPUs)")
    ] = None,
    ir: Annotated[float | None, typer.Option(help="override LATR's ir (1.0)")] = None,
    dqn: Annotated[bool, typer.Option(help="include the DQN baseline")] = True,
    double_dqn: Annotated[
        bool, typer.Option(help="Double DQN's target for both algorithms (not the paper's DQN)")
    ] = False,
    n_steps: Annotated[
        int | None,
        typer.Option(min=1, help="n-step returns of the updates (20; 1: the paper's)"),
    ] = None,
    observe_plan: Annotated[
        bool,
        typer.Option(
            help="the press targets and the pull's phase in the state (not the paper's state)"
        ),
    ] = False,
    demo_labels: DemoLabels = "estimator",
    backend: ToolBackend = "sb3",
    address: RayAddress = None,
) -> None:
    """LATR and DQN on the kanna, taught by a simulated person: fig11.png, summary.csv/.md."""
    from dataclasses import replace

    from latr.experiments.kanna_reproduction import KannaSettings, reproduce

    _check_out(out)
    _check_demo_labels(demo_labels)
    s = KannaSettings.quick() if quick else KannaSettings()
    try:  # the settings check themselves
        s = replace(s, latr=s.latr.with_params(demo_labels=demo_labels))
        if ir is not None:
            s = replace(s, latr=s.latr.with_params(improve_threshold=ir))
        s = replace(
            s,
            include_dqn=dqn,
            seeds=s.seeds if seeds is None else seeds,
            episodes=s.episodes if episodes is None else episodes,
            dqn=replace(
                s.dqn, double=double_dqn, n_steps=s.dqn.n_steps if n_steps is None else n_steps
            ),
            env=replace(s.env, observe_plan=observe_plan),
        )
        reproduce(out, s, workers=workers, cluster=_cluster(backend, address))
    except (FileNotFoundError, ValueError) as err:
        _fail(str(err))
    typer.echo((out / "summary.md").read_text())
    typer.echo(f"wrote {out / 'fig11.png'}, {out / 'summary.csv'}, {out / 'summary.md'}")


@reproduce_app.command("sensitivity")
def reproduce_sensitivity(
    out: Annotated[Path, typer.Option(help="output directory (resumes what it holds)")],
    ir: Annotated[float, typer.Option(help="LATR's ir, >= 0 (or inf)")] = 1.0,
    seeds: Annotated[int, typer.Option(min=1)] = 2,
    episodes: Annotated[int, typer.Option(min=1)] = 200,
    workers: Annotated[
        int | None, typer.Option(min=1, help="parallel processes (default: CPUs)")
    ] = None,
) -> None:
    """LATR under several (N_demo_ini, r_d): sensitivity.md and sensitivity.png."""
    from latr.experiments.pendulum_sensitivity import sensitivity

    _check_out(out)
    try:
        sensitivity(out, ir=ir, seeds=seeds, episodes=episodes, workers=workers)
    except (FileNotFoundError, ValueError) as err:
        _fail(str(err))
    typer.echo((out / "sensitivity.md").read_text())


@reproduce_app.command("trigger")
def reproduce_trigger(
    out: Annotated[Path, typer.Option(help="output directory")],
    sweep: Annotated[
        Path | None, typer.Option(help="a pendulum sweep whose finished runs are replayed")
    ] = None,
    sequences: Annotated[int, typer.Option(min=1, help="random sequences per success rate")] = 500,
    episodes: Annotated[int, typer.Option(min=1)] = 750,
) -> None:
    """Requests of checkTeaching vs success rate (<= and strict <): trigger.md, trigger.png."""
    from latr.experiments.trigger_study import TriggerStudySettings, run_study

    _check_out(out)
    try:
        settings = TriggerStudySettings(episodes=episodes, sequences=sequences)
        run_study(out, sweep, settings, _command_line())
    except (FileNotFoundError, ValueError) as err:
        _fail(str(err))
    typer.echo((out / "trigger.md").read_text())
    typer.echo(f"wrote {out / 'trigger.png'}")


@app.command("bookshelf")
def bookshelf(
    out: Annotated[Path, typer.Option(help="output directory (report.md, parts.json, pictures)")],
    seed: Annotated[int, typer.Option(min=0, help="the job's only source of randomness")] = 0,
    plates: Annotated[int, typer.Option(min=0, help="plates to plane (paper: 2)")] = 2,
    bars: Annotated[int, typer.Option(min=0, help="bars to cut (paper: 2)")] = 2,
    kanna_skill: Annotated[
        Path | None, typer.Option(help="kanna skill (model.zip or agent dir); default: shipped")
    ] = None,
    hacksaw_skill: Annotated[
        Path | None, typer.Option(help="hacksaw skill (model.zip or agent dir); default: shipped")
    ] = None,
) -> None:
    """Build the bookshelf of paper IV-D with the learned skills: DIR/report.md and pictures."""
    from latr.experiments.bookshelf import BookshelfConfig, BookshelfError, build
    from latr.robot.render import ensure_gl

    ensure_gl()
    _check_out(out)
    try:
        config = BookshelfConfig(
            plates=plates,
            bars=bars,
            seed=seed,
            kanna_skill=None if kanna_skill is None else str(kanna_skill),
            hacksaw_skill=None if hacksaw_skill is None else str(hacksaw_skill),
        )
        build(out, config)
    except (BookshelfError, FileNotFoundError, ValueError) as err:
        _fail(str(err))
    typer.echo((out / "report.md").read_text().split("## The skills")[0])
    typer.echo(f"wrote {out / 'report.md'}, {out / 'parts.json'} and the pictures")


@app.command("compare")
def compare_sweeps(
    sweeps: Annotated[list[Path], typer.Argument(help="sweep directories")],
    out: Annotated[Path, typer.Option(help="output directory")],
    label: Annotated[list[str] | None, typer.Option(help="one per sweep, repeatable")] = None,
    seed: Annotated[list[int] | None, typer.Option(help="only these seeds, repeatable")] = None,
    episodes: Annotated[int | None, typer.Option(min=1, help="only the first N episodes")] = None,
    window: Annotated[int, typer.Option(min=1, help="episodes per success column")] = 150,
    algo: Annotated[
        list[str] | None, typer.Option(help="only these algorithms (dqn, latr_ir10.0, ...)")
    ] = None,
) -> None:
    """Training success of several sweeps side by side: compare.md, compare.csv, compare.png."""
    from latr.experiments.compare import compare

    _check_out(out)
    try:
        compare(sweeps, out, label, seed, episodes, window, _command_line(), algo)
    except (FileNotFoundError, ValueError) as err:
        _fail(str(err))
    typer.echo((out / "compare.md").read_text())
    typer.echo(f"wrote {out / 'compare.png'}")


@app.command()
def plot(
    run_dir: Annotated[Path, typer.Argument(help="a run directory or a sweep directory")],
    out: Annotated[
        Path | None, typer.Option(help="figure path, .png .pdf .svg ... (default: RUN_DIR/run.png)")
    ] = None,
) -> None:
    """Figures of a run (reward, requests, N_demo, estimator accuracy) or of a sweep."""
    from latr.experiments.files import check_writable_dir
    from latr.experiments.plots import plot_run

    _check_input_dir(run_dir, "a run directory (episodes.csv) or a sweep (settings.json)")
    from latr.experiments.sweep import sweep_experiment

    if sweep_experiment(run_dir) == "hacksaw":
        from latr.experiments import hacksaw_reproduction as hacksaw

        if out is not None:
            _fail(f"--out is for a run directory; the figures of the sweep {run_dir} go into it")
        try:
            check_writable_dir(run_dir, "sweep directory")
            if not hacksaw.write_results(run_dir, hacksaw.results_settings(run_dir)):
                _fail(f"no finished run in the sweep {run_dir} (no runs/*/seed*/summary.json)")
        except (FileNotFoundError, ValueError) as err:
            _fail(str(err))
        typer.echo(f"wrote {run_dir / 'fig8.png'} and {run_dir / 'summary.md'}")
        return
    if (run_dir / "settings.json").exists():
        from latr.experiments.pendulum_results import load_settings, write_results

        if out is not None:
            _fail(f"--out is for a run directory; the figures of the sweep {run_dir} go into it")
        try:
            check_writable_dir(run_dir, "sweep directory")
            if not write_results(run_dir, load_settings(run_dir)):
                _fail(f"no finished run in the sweep {run_dir} (no runs/*/seed*/summary.json)")
        except (FileNotFoundError, ValueError) as err:
            _fail(str(err))
        typer.echo(f"wrote {run_dir / 'fig3.png'} and {run_dir / 'table1.md'}")
        return
    try:
        path = plot_run(run_dir, out)
    except (FileNotFoundError, ValueError) as err:
        _fail(str(err))
    typer.echo(f"wrote {path}")


@app.command()
def evaluate(
    run_dir: Annotated[Path, typer.Argument(help="a run directory or a sweep directory")],
    episodes: Annotated[int, typer.Option(min=1)] = 50,
    env: str = "latr/SparseCartPole-v0",
    epsilon: Annotated[
        list[float] | None, typer.Option(help="repeatable; default 0 and 0.2")
    ] = None,
) -> None:
    """Success of saved agents on fresh episodes, greedy and epsilon-greedy."""
    from latr.experiments.evaluate import evaluate as run_evaluation
    from latr.learners.sb3 import LATRError

    _check_input_dir(run_dir, "a run directory (agent/) or a sweep (runs/*/seed*/agent)")
    try:
        rows = run_evaluation(run_dir, env, episodes, tuple(epsilon or (0.0, 0.2)))
    except (FileNotFoundError, LATRError, ValueError) as err:
        _fail(str(err))
    for row in rows:
        typer.echo("  ".join(f"{k}={v}" for k, v in row.items()))
    typer.echo(f"wrote {run_dir / 'evaluation.md'}")


@app.command()
def bench(
    frames: Annotated[int, typer.Option(min=10)] = 2000,
    warmup: Annotated[int, typer.Option(min=100)] = 1000,
    sweep: Annotated[
        bool,
        typer.Option(
            help="instead: update throughput of the fast backend, SB3 and raw PyTorch (seed-"
            "updates/s)"
        ),
    ] = False,
    updates: Annotated[
        int, typer.Option(min=10, help="with --sweep: timed updates per variant")
    ] = 1000,
) -> None:
    """Per-frame latency (act + store + update + N_demo updates) of both backends, beside DQN."""
    from latr.experiments.learning_bench import BenchConfig, format_bench, run_bench

    if sweep:
        from latr.experiments.sweep_bench import (
            SweepBenchConfig,
            format_sweep_bench,
            run_sweep_bench,
        )

        typer.echo(f"measuring {updates} updates per variant (150-150 tanh, batch 32) ...")
        typer.echo(format_sweep_bench(run_sweep_bench(SweepBenchConfig(updates=updates))))
        return
    typer.echo(f"measuring {frames} frames per variant after {warmup} warm-up frames ...")
    rows = run_bench(BenchConfig(frames=frames, warmup=warmup))
    typer.echo(format_bench(rows))
    typer.echo("paper's budget: 20 ms per frame (50 Hz); 'in 20 ms' judges the 99th percentile")


def _usage_errors() -> tuple[type[Exception], ...]:
    """The exception class of command-line usage errors (Typer's own Click, or Click)."""
    try:
        from typer._click.exceptions import ClickException
    except ImportError:  # pragma: no cover - Typer versions that use the click package
        from click import ClickException  # type: ignore[no-redef,assignment,unused-ignore]
    return (ClickException,)


@report_app.command("teaching")
def report_teaching(
    runs: Annotated[list[Path], typer.Argument(help="run or sweep directories")],
) -> None:
    """The cost of teaching: requests, outcomes, frames and the teacher's time, per run, skill."""
    from latr.experiments.teaching_report import TeachingLogError, teaching_report, teaching_rows

    try:
        typer.echo(teaching_report(teaching_rows(runs)))
    except TeachingLogError as err:
        _fail(str(err))


@demos_app.command("to-minari")
def demos_to_minari(
    out: Annotated[Path, typer.Option(help="the Minari dataset's directory (must not exist)")],
    source: Annotated[
        Path | None,
        typer.Option(
            "--from", help="a demonstration .npz (latr.teachers.recorded); default the shipped one"
        ),
    ] = None,
    env: Annotated[str, typer.Option(help="Gymnasium id whose spaces the dataset takes")] = (
        "latr/SparseCartPole-v0"
    ),
    dataset_id: Annotated[str, typer.Option(help="Minari's id")] = "latr/pendulum-expert-v0",
) -> None:
    """Write demonstrations as a Minari dataset (state-only where the actions are unknown)."""
    import gymnasium as gym

    from latr.core.teacher import TeachingError
    from latr.experiments.runner import check_env_id
    from latr.teachers.minari_io import load_minari, save_minari
    from latr.teachers.recorded import default_pendulum_demos_path, load_demonstrations

    try:
        check_env_id(env)
        the_env = gym.make(env)
        demos = load_demonstrations(source if source is not None else default_pendulum_demos_path())
        path = save_minari(
            demos,
            out,
            the_env.observation_space,
            the_env.action_space,
            dataset_id,
            f"converted by latr demos to-minari from {source or 'the shipped pendulum record'}",
        )
        back = load_minari(path)
    except (TeachingError, ValueError) as err:
        _fail(str(err))
    kind = "state-only" if back[0].hidden_actions is None else "with the teacher's actions"
    typer.echo(f"wrote {len(back)} episodes ({kind}) as the Minari dataset {dataset_id} in {out}")


def main() -> None:
    """Entry point of the ``latr`` script.

    A usage error that Typer itself detects (an option out of its range, a missing option) is
    printed as one ``error: ...`` line with exit status 2, like every other bad input.
    """
    try:
        code = app(standalone_mode=False)
    except _usage_errors() as err:
        message = err.format_message().strip()  # type: ignore[attr-defined]
        if message and "\n" not in message:  # (help for no arguments was printed already)
            typer.secho(f"error: {message}", fg=typer.colors.RED, err=True)
        elif message:
            typer.echo(message, err=True)
        raise SystemExit(getattr(err, "exit_code", 2)) from None
    raise SystemExit(code if isinstance(code, int) else 0)


if __name__ == "__main__":
    main()
