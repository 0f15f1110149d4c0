"""Shared CLI pieces: error handling, the --threads option, config and output options,
progress.

Only click and hydrotools' light modules are imported here and at the top of the command
modules: numba, scipy, xarray, dask and matplotlib load inside the commands that use them, so
that ``--help`` and the argument checks answer at once.
"""

from __future__ import annotations

import contextlib
import functools
import shlex
import sys
import time
from collections.abc import Callable, Iterator, Sequence
from pathlib import Path
from typing import Any, TypeVar

import click

from hydrotools import interrupt
from hydrotools.errors import ConvergenceError, InputError
from hydrotools.shipped import find_config

T = TypeVar("T")

#: exit code of a command stopped by Ctrl-C (128 + SIGINT, as shells report it)
INTERRUPTED = 130


class UserError(click.ClickException):
    """A bad input: one line on stderr, exit code 2."""

    exit_code = 2


class HydrotoolsCommand(click.Command):
    """A command with the shared ``--threads N`` option (applied before the command runs)."""

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        self.params.append(
            click.Option(
                ["--threads"],
                type=click.IntRange(min=1),
                default=None,
                metavar="N",
                help="numba threads (default: NUMBA_NUM_THREADS, else all CPUs; problems "
                "too small to share out run on one).",
            )
        )

    def invoke(self, ctx: click.Context) -> Any:
        """Set the thread count, then run the command."""
        threads = ctx.params.pop("threads", None)
        if threads is not None:
            from hydrotools.threads import use_threads

            use_threads(threads)
        return super().invoke(ctx)


class HydrotoolsGroup(click.Group):
    """A group whose commands turn hydrotools errors into clean messages and take
    ``--threads``; its sub-groups and commands are of the same classes."""

    command_class = HydrotoolsCommand
    group_class = type  # sub-groups made with @group.group() are HydrotoolsGroups too

    def invoke(self, ctx: click.Context) -> Any:
        """Run the command: InputError exits 2 and ConvergenceError 1, each with one line;
        Ctrl-C exits 130 with one line (outputs being written are discarded)."""
        if ctx.parent is None:
            interrupt.install()
        try:
            return super().invoke(ctx)
        except InputError as exc:
            raise UserError(str(exc)) from None
        except ConvergenceError as exc:
            raise click.ClickException(str(exc)) from None
        except KeyboardInterrupt:
            if ctx.parent is not None:
                raise
            click.echo("Interrupted: outputs being written were discarded.", err=True)
            ctx.exit(INTERRUPTED)


def config_options(
    func: Callable[..., Any] | None = None, *, example: str = "table.grid.T_step_dex=0.005"
) -> Any:
    """Add ``--config FILE`` and repeatable ``--set key.path=value``; ``example`` is a key of
    the command's own config, shown in the help (``@config_options(example="sh03.beta=0.2")``)."""
    if func is None:
        return functools.partial(config_options, example=example)

    @click.option(
        "--config",
        "config_path",
        type=click.Path(dir_okay=False, path_type=Path),
        default=None,
        help="YAML config file, or a shipped one by name (hydrotools configs list); defaults "
        "apply to keys it leaves out.",
    )
    @click.option(
        "--set",
        "overrides",
        multiple=True,
        metavar="KEY.PATH=VALUE",
        help=f"Override one config entry, e.g. --set {example} (repeatable).",
    )
    @functools.wraps(func)
    def wrapper(*args: Any, **kwargs: Any) -> Any:
        return func(*args, **kwargs)

    return wrapper


def output_options(func: Callable[..., Any]) -> Callable[..., Any]:
    """Add required ``-o/--output`` and ``--force``."""

    @click.option(
        "-o",
        "--output",
        type=click.Path(dir_okay=False, path_type=Path),
        required=True,
        help="Output file; parent folders are created (checked to be writable before the "
        "work starts).",
    )
    @click.option("--force", is_flag=True, help="Overwrite the output if it exists.")
    @functools.wraps(func)
    def wrapper(*args: Any, **kwargs: Any) -> Any:
        return func(*args, **kwargs)

    return wrapper


def png_option(what: str, deprecated: tuple[str, ...] = ()) -> Callable[..., Any]:
    """Add ``--png PATH``, an optional figure of ``what`` beside what the command prints or
    writes with ``-o``: the one figure option of every command (``-o`` is always the file or
    folder a command exists to write). ``deprecated`` names (``--plot``, a figure's old ``-o``)
    still work as hidden aliases for one release, with a warning on stderr."""

    def decorate(func: Callable[..., Any]) -> Callable[..., Any]:
        @functools.wraps(func)
        def wrapper(*args: Any, **kwargs: Any) -> Any:
            old = kwargs.pop("png_deprecated", None)
            if kwargs.get("png") is None:
                kwargs["png"] = old
            return func(*args, **kwargs)

        wrapper = click.option(
            "--png",
            type=click.Path(dir_okay=False, path_type=Path),
            default=None,
            help=f"Also draw {what} into this PNG file.",
        )(wrapper)
        if deprecated:
            wrapper = click.option(
                *deprecated,
                "png_deprecated",
                type=click.Path(dir_okay=False, path_type=Path),
                default=None,
                hidden=True,
                deprecated="use --png",
                help="Deprecated name of --png.",
            )(wrapper)
        return wrapper

    return decorate


def prepare_run_folder(
    out: Path, pattern: str, what: str, resume: bool, force: bool, also: tuple[str, ...] = ()
) -> None:
    """Refuse an output folder that holds files ``pattern`` of an earlier run (called
    ``what`` in the message) unless the run resumes or is forced; a forced fresh start deletes
    them and the files ``also``; ``resume`` and ``force`` together are refused."""
    from hydrotools.io.datasets import check_folder

    if resume and force:
        raise InputError("--resume continues the run in the folder, --force deletes it: pass one")
    check_folder(out)
    existing = sorted(out.glob(pattern))
    if existing and not (resume or force):
        raise InputError(
            f"{out} already holds {what}; pass --resume to continue or --force to start over"
        )
    if force:
        for f in [*existing, *(out / name for name in also)]:
            f.unlink(missing_ok=True)


def _interactive() -> bool:
    """Whether stderr is a terminal (a progress bar) or a log (progress lines)."""
    return sys.stderr.isatty()


def _duration(seconds: float) -> str:
    """A wall-clock duration for progress lines: ``42 s``, ``3 min 05 s``, ``2 h 10 min``."""
    s = round(seconds)
    if s < 60:
        return f"{s} s"
    if s < 3600:
        return f"{s // 60} min {s % 60:02d} s"
    return f"{s // 3600} h {s % 3600 // 60:02d} min"


class _Lines:
    """Progress lines for logs: what is done, the time elapsed and an ETA from the rate so
    far (the fraction done since the first call)."""

    def __init__(self, label: str, start: float | None = None) -> None:
        self.label = label
        self.t0 = time.perf_counter()
        #: the fraction done at the start (None: that of the first line)
        self.f0 = start

    def line(self, what: str, fraction: float) -> None:
        """Print ``label: what`` with the elapsed time and, once measurable, the ETA."""
        if self.f0 is None:
            self.f0 = fraction
        elapsed = time.perf_counter() - self.t0
        text = f"{self.label}: {what}, {_duration(elapsed)} elapsed"
        if fraction > self.f0 and fraction < 1.0:
            eta = elapsed * (1.0 - fraction) / (fraction - self.f0)
            text += f", ETA {_duration(eta)}"
        click.echo(text, err=True)


@contextlib.contextmanager
def run_progress(
    label: str, t_end: float, outputs: Sequence[float] = ()
) -> Iterator[Callable[[int, float, float], None]]:
    """Progress over simulation time 0..``t_end``; yields the ``progress(step, t, dt)``
    callback of a run.

    On a terminal: a bar in 1000 parts with an ETA and the current step. Otherwise (a log, a
    Snakemake job): one line per output time of ``outputs`` reached, with the step, the
    elapsed time and an ETA, and one at the start. Both on stderr.
    """
    if not _interactive():
        lines = _Lines(label)
        todo = sorted(float(t) for t in outputs)
        n = len(todo)

        def report(step: int, t: float, dt: float) -> None:
            interrupt.check()
            first = lines.f0 is None
            if first:  # the start, or the output a run resumes from
                lines.line(f"step {step} at t = {t:.4g} of {t_end:g}", t / t_end)
            reached = 0
            while todo and t >= todo[0] * (1 - 1e-12):
                todo.pop(0)
                reached += 1
            if reached and not first:
                k = n - len(todo)
                lines.line(f"output {k}/{n} at t = {t:.4g} of {t_end:g}, step {step}", t / t_end)

        yield report
        return
    status = {"text": ""}
    with click.progressbar(
        length=1000,
        label=label,
        show_eta=True,
        item_show_func=lambda _: status["text"],
        file=sys.stderr,
    ) as bar:
        done = 0

        def progress(step: int, t: float, dt: float) -> None:
            nonlocal done
            interrupt.check()
            k = int(1000 * t / t_end)
            if k > done:
                status["text"] = f"step {step} t={t:.4g}/{t_end:g} dt={dt:.2e}"
                bar.update(k - done)
                done = k

        yield progress


@contextlib.contextmanager
def count_progress(label: str, total: int, unit: str) -> Iterator[Callable[[int], None]]:
    """Progress over ``total`` ``unit`` (rows, points); yields ``update(n)``, called with the
    number just finished. A bar on a terminal, else a line per tenth done (stderr)."""
    if not _interactive():
        lines = _Lines(label, start=0.0)
        state = {"done": 0, "next": 1}

        def report(n: int) -> None:
            interrupt.check()
            state["done"] += n
            tenth = 10 * state["done"] // max(total, 1)
            if tenth >= state["next"]:
                state["next"] = tenth + 1
                lines.line(f"{state['done']}/{total} {unit}", state["done"] / total)

        yield report
        return
    with click.progressbar(length=total, label=label, file=sys.stderr) as bar:

        def update(n: int) -> None:
            interrupt.check()
            bar.update(n)

        yield update


def load(cls: type[T], config_path: Path | None, overrides: tuple[str, ...]) -> T:
    """Load a config (a file, or a shipped defaults file by name: ``--config sh03``); errors
    (``InputError``) exit with 2 through :class:`HydrotoolsGroup`."""
    from hydrotools.config import load_config  # astropy: only for commands that read configs

    if config_path is not None:
        config_path = find_config(config_path)
    return load_config(cls, config_path, overrides)


def command_line() -> str:
    """The command line that is running, for provenance."""
    return shlex.join(["hydrotools", *sys.argv[1:]])
