"""The root command and its error policy: one line on stderr, exit 1 (errors) or 2 (usage)."""

from __future__ import annotations

import logging
import sys
from typing import Any

import click
import typer
from typer.core import TyperGroup

from marskit.errors import MarskitError


class MarskitGroup(TyperGroup):
    """Turns every failure into one line; `--debug` (anywhere before the sub-command) shows tracebacks."""

    def main(
        self,
        args: Any = None,
        prog_name: Any = None,
        complete_var: Any = None,
        standalone_mode: bool = True,
        **extra: Any,
    ) -> Any:
        argv = list(sys.argv[1:] if args is None else args)
        debug = "--debug" in argv
        try:
            return super().main(argv, prog_name or "marskit", complete_var, standalone_mode=False, **extra)
        except click.exceptions.Exit as exc:
            sys.exit(exc.exit_code)
        except click.UsageError as exc:
            hint = f" (see '{exc.ctx.command_path} --help')" if exc.ctx else ""
            click.echo(f"marskit: usage error: {exc.format_message()}{hint}", err=True)
            sys.exit(2)
        except (KeyboardInterrupt, click.Abort):
            click.echo("marskit: interrupted; nothing half-written was kept", err=True)
            sys.exit(130)
        except MarskitError as exc:
            if debug:
                raise
            click.echo(f"marskit: error: {exc}", err=True)
            sys.exit(1)
        except Exception as exc:
            if debug:
                raise
            click.echo(
                f"marskit: unexpected {type(exc).__name__}: {exc} (rerun with --debug for the traceback)",
                err=True,
            )
            sys.exit(1)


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
) -> None:
    """Collect data, pretrain a MARS representation, finetune a policy in its latent space, evaluate."""
    logging.basicConfig(level=logging.DEBUG if debug else logging.WARNING, format="%(message)s")
    import torch

    torch.set_num_threads(threads)
