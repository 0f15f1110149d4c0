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
from hydrotools.shipped import find_config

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
        help="Output file; parent folders are created.",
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
    """Load a config (a file, or a shipped defaults file by name: ``--config sh03``); errors
    (``InputError``) exit with 2 through :class:`HydrotoolsGroup`."""
    if config_path is not None:
        config_path = find_config(config_path)
    return load_config(cls, config_path, overrides)


def command_line() -> str:
    """The command line that is running, for provenance."""
    return shlex.join(["hydrotools", *sys.argv[1:]])
