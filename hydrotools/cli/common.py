"""Shared CLI pieces: error handling, config and output options."""

from __future__ import annotations

import contextlib
import functools
import shlex
import sys
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any, TypeVar

import click

from hydrotools.config import load_config
from hydrotools.errors import ConvergenceError, InputError

T = TypeVar("T")


class UserError(click.ClickException):
    """A bad input: one line on stderr, exit code 2."""

    exit_code = 2


class HydrotoolsGroup(click.Group):
    """A group whose commands turn hydrotools errors into clean messages."""

    def invoke(self, ctx: click.Context) -> Any:
        """Run the command, mapping InputError to exit 2 and ConvergenceError to exit 1."""
        try:
            return super().invoke(ctx)
        except InputError as exc:
            raise UserError(str(exc)) from None
        except ConvergenceError as exc:
            raise click.ClickException(str(exc)) from None


def config_options(func: Callable[..., Any]) -> Callable[..., Any]:
    """Add ``--config FILE`` and repeatable ``--set key.path=value``."""

    @click.option(
        "--config",
        "config_path",
        type=click.Path(dir_okay=False, path_type=Path),
        default=None,
        help="YAML config file (defaults apply to keys it leaves out).",
    )
    @click.option(
        "--set",
        "overrides",
        multiple=True,
        metavar="KEY.PATH=VALUE",
        help="Override one config entry, e.g. --set table.grid.T_step_dex=0.005 (repeatable).",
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
        help="Output file; parent folders are created.",
    )
    @click.option("--force", is_flag=True, help="Overwrite the output if it exists.")
    @functools.wraps(func)
    def wrapper(*args: Any, **kwargs: Any) -> Any:
        return func(*args, **kwargs)

    return wrapper


def prepare_run_folder(
    out: Path, pattern: str, what: str, resume: bool, force: bool, also: tuple[str, ...] = ()
) -> None:
    """Refuse an output folder that holds files ``pattern`` of an earlier run (called
    ``what`` in the message) unless the run resumes or is forced; a forced fresh start deletes
    them and the files ``also``; ``resume`` and ``force`` together are refused."""
    if resume and force:
        raise InputError("--resume continues the run in the folder, --force deletes it: pass one")
    existing = sorted(out.glob(pattern)) if out.exists() else []
    if existing and not (resume or force):
        raise InputError(
            f"{out} already holds {what}; pass --resume to continue or --force to start over"
        )
    if force:
        for f in [*existing, *(out / name for name in also)]:
            f.unlink(missing_ok=True)


@contextlib.contextmanager
def run_progress(label: str, t_end: float) -> Iterator[Callable[[int, float, float], None]]:
    """A progress bar over simulation time 0..``t_end`` (in 1000 parts, with an ETA and the
    current step); yields the ``progress(step, t, dt)`` callback of a run."""
    status = {"text": ""}
    with click.progressbar(
        length=1000, label=label, show_eta=True, item_show_func=lambda _: status["text"]
    ) as bar:
        done = 0

        def progress(step: int, t: float, dt: float) -> None:
            nonlocal done
            k = int(1000 * t / t_end)
            if k > done:
                status["text"] = f"step {step} t={t:.4g}/{t_end:g} dt={dt:.2e}"
                bar.update(k - done)
                done = k

        yield progress


def load(cls: type[T], config_path: Path | None, overrides: tuple[str, ...]) -> T:
    """Load a config; errors (``InputError``) exit with 2 through :class:`HydrotoolsGroup`."""
    if config_path is not None and not config_path.is_file():
        raise InputError(f"config file {config_path} does not exist")
    return load_config(cls, config_path, overrides)


def command_line() -> str:
    """The command line that is running, for provenance."""
    return shlex.join(["hydrotools", *sys.argv[1:]])
