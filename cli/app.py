"""The root command and its one exit-code rule: every command's failure goes through `outcome`.

0 success; 2 a usage or config mistake (a bad option, value, device, config file); 1 any other
error (data, refs, runs, misfits between parts); 130 / 143 after SIGINT / SIGTERM. Each failure
is one line on stderr; `--debug` (anywhere before the sub-command) shows tracebacks.
"""

from __future__ import annotations

import errno
import inspect
import logging
import os
import shlex
import signal
import sys
import threading
import traceback
from collections.abc import Iterator
from typing import Any

import click
import typer
from typer.core import TyperGroup
from typer.models import ArgumentInfo

from marskit.core.runs import forget_opened_runs, last_opened_run
from marskit.errors import ConfigError, MarskitError
from marskit.version import __version__

USAGE, ERROR = 2, 1
_FULL = (errno.ENOSPC, errno.EDQUOT)


class Terminated(KeyboardInterrupt):
    """SIGTERM, raised like Ctrl-C so that the same cleanup runs (staging folders, workers, logs)."""


CLEANUP_SECONDS = 30.0  # after an interrupt, cleanup that takes longer than this is cut short
_watchdogs: list[threading.Timer] = []


def _on_signal(signum: int, frame: Any) -> None:
    """Raise the interrupt where the program is; if cleanup then hangs, end the process anyway."""
    code, name = (143, "SIGTERM") if signum == signal.SIGTERM else (130, "SIGINT")

    def give_up() -> None:
        sys.stderr.write(f"marskit: interrupted by {name}; cleanup took over {CLEANUP_SECONDS:.0f} s\n")
        sys.stderr.flush()
        os._exit(code)

    timer = threading.Timer(CLEANUP_SECONDS, give_up)
    timer.daemon = True
    timer.start()
    _watchdogs.append(timer)
    raise Terminated() if signum == signal.SIGTERM else KeyboardInterrupt()


def _install_handlers() -> dict[int, Any]:
    """SIGTERM and SIGINT raise (unless ignored, as in a background job); returns what to restore."""
    previous = {}
    for signum, default in ((signal.SIGTERM, signal.SIG_DFL), (signal.SIGINT, signal.default_int_handler)):
        if signal.getsignal(signum) in (default, None):
            previous[signum] = signal.signal(signum, _on_signal)
    return previous


def outcome(exc: BaseException, argv: list[str], group: click.Group | None = None) -> tuple[int, str]:
    """The exit code and the one line for a failure: the rule every command follows."""
    interrupt = exc if isinstance(exc, KeyboardInterrupt) else exc.__context__
    if isinstance(exc, click.Abort | KeyboardInterrupt) or (
        isinstance(exc, MarskitError) and isinstance(interrupt, KeyboardInterrupt)
    ):
        # A stage may turn the interrupt into its own error (finetune does): still an interrupt.
        terminated = isinstance(interrupt, Terminated)
        said = str(exc) if isinstance(exc, MarskitError) else None
        return (143 if terminated else 130), interrupted_line(
            "SIGTERM" if terminated else "SIGINT", argv, group, said
        )
    if isinstance(exc, click.UsageError):
        hint = f" (see '{exc.ctx.command_path} --help')" if exc.ctx else ""
        return USAGE, f"marskit: usage error: {exc.format_message()}{hint}"
    if isinstance(exc, ConfigError):
        return USAGE, f"marskit: usage error: {exc}"
    if isinstance(exc, MarskitError):
        return ERROR, f"marskit: error: {exc}"
    if _disk_full(exc):
        where = f" writing {exc.filename}" if isinstance(exc, OSError) and exc.filename else ""
        return ERROR, (
            f"marskit: error: the disk is full{where}; nothing half-written was kept: free some space "
            "(or point MARSKIT_HOME / MINARI_DATASETS_PATH at another disk) and run the command again"
        )
    return ERROR, f"marskit: unexpected {type(exc).__name__}: {exc} (rerun with --debug for the traceback)"


def _disk_full(exc: BaseException) -> bool:
    """ENOSPC or a full quota, as an OSError or inside another library's error (h5py's)."""
    if isinstance(exc, OSError) and exc.errno in _FULL:
        return True
    return any(text in str(exc) for text in ("No space left on device", "Disk quota exceeded"))


def interrupted_line(
    signal_name: str, argv: list[str], group: click.Group | None = None, said: str | None = None
) -> str:
    """What an interrupt kept, and the command that continues where there is one.

    `said` is the message of a stage that turned the interrupt into its own error (a sweep
    says which trials stopped); it is used when no run of this process can be named instead.
    """
    run = last_opened_run()
    if run is None:
        kept = said or "nothing was saved and nothing half-written was left"
    elif run.checkpoint.is_dir():
        command = resume_command(argv, run.id, group, _stage(run))
        kept = f"run {run.id} keeps its last checkpoint; continue with: {command}"
    else:
        kept = f"run {run.id} had no checkpoint yet, so nothing can be resumed: start the command again"
    return f"marskit: interrupted by {signal_name}; {kept}"


def _stage(run: Any) -> str:
    try:
        return str(run.recorded().get("stage", ""))
    except (OSError, ValueError):
        return ""


def resume_command(argv: list[str], run_id: str, group: click.Group | None = None, stage: str = "") -> str:
    """`marskit [root options] COMMAND [its required arguments] --resume RUN`: a run id suffices.

    A command without --resume (quickstart) points at the stage that made the run instead.
    """
    at = next((i for i, arg in enumerate(argv) if group is not None and arg in group.commands), None)
    if group is None or at is None:
        return shlex.join(["marskit", *argv, "--resume", run_id])
    command = group.commands[argv[at]]
    if not any("--resume" in getattr(p, "opts", ()) for p in command.params):
        return shlex.join(["marskit", *argv[:at], stage or argv[at], "--resume", run_id])
    required = [p for p in command.params if isinstance(p, click.Argument) and p.required]
    try:
        params = command.make_context(argv[at], argv[at + 1 :], resilient_parsing=True).params
    except click.ClickException:
        params = {}
    values = [str(params[p.name]) for p in required if p.name and params.get(p.name) is not None]
    return shlex.join(["marskit", *argv[: at + 1], *values, "--resume", run_id])


def _commands(group: click.Group) -> Iterator[click.Command]:
    for command in group.commands.values():
        yield command
        if isinstance(command, click.Group):
            yield from _commands(command)


def restore_argument_help(group: click.Group) -> None:
    """Give typer arguments back the help that click >= 8.3 resets to None when it builds them."""
    for command in _commands(group):
        if command.callback is None:
            continue
        defaults = {
            name: p.default
            for name, p in inspect.signature(command.callback).parameters.items()
            if isinstance(p.default, ArgumentInfo)
        }
        for param in command.params:
            info = defaults.get(param.name or "")
            if isinstance(param, click.Argument) and info is not None and info.help:
                param.help = info.help  # type: ignore[attr-defined]


class MarskitGroup(TyperGroup):
    """Runs a command and turns every way it can end into `outcome`'s exit code and line."""

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        restore_argument_help(self)

    def main(self, args: Any = None, prog_name: Any = None, *unused: Any, **extra: Any) -> Any:
        argv = list(sys.argv[1:] if args is None else args)
        debug = "--debug" in argv
        previous = _install_handlers() if threading.current_thread() is threading.main_thread() else {}
        forget_opened_runs()
        try:
            with self.make_context(prog_name or "marskit", argv) as ctx:
                self.invoke(ctx)
        except click.exceptions.Exit as exc:
            sys.exit(exc.exit_code)
        except click.exceptions.NoArgsIsHelpError as exc:  # the help is the message (rich prints it)
            if exc.format_message().strip():
                click.echo(exc.format_message())
            sys.exit(USAGE)
        except SystemExit:
            raise
        except BaseException as exc:
            if debug and isinstance(exc, Exception) and not isinstance(exc, click.ClickException):
                traceback.print_exc()
            code, line = outcome(exc, argv, self)
            click.echo(line, err=True)
            sys.exit(code)
        finally:
            for signum, handler in previous.items():
                signal.signal(signum, handler)
            while _watchdogs:
                _watchdogs.pop().cancel()
        sys.exit(0)


def _version(value: bool) -> None:
    if value:
        click.echo(f"marskit {__version__}")
        raise typer.Exit()


app = typer.Typer(
    cls=MarskitGroup,
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
    help="marskit: reinforcement learning under fragmentary interaction (MARS).",
)


@app.callback()
def root(
    debug: bool = typer.Option(False, "--debug", help="Show full tracebacks and debug logging."),
    threads: int = typer.Option(
        1, "--threads", min=1, help="CPU threads for torch. Small networks run fastest on one."
    ),
    version: bool = typer.Option(
        False, "--version", callback=_version, is_eager=True, help="Print marskit's version and exit."
    ),
) -> None:
    """Collect data, pretrain a MARS representation, finetune a policy in its latent space, evaluate."""
    logging.basicConfig(level=logging.DEBUG if debug else logging.WARNING, format="%(message)s")
    import torch

    torch.set_num_threads(threads)
