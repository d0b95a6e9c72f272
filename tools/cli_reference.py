"""Writes docs/cli.md from the commands themselves, so the reference always matches `--help`.

python tools/cli_reference.py > docs/cli.md
"""

from __future__ import annotations

import click
import typer

from marskit_cli.main import app

EXIT_CODES = [
    "Every command follows one exit-code rule and ends a failure with one line on stderr (a traceback",
    "only with `marskit --debug ...`):",
    "",
    "| code | meaning |",
    "| --- | --- |",
    "| 0 | success |",
    "| 2 | a usage or config mistake: an unknown option, a bad value (`--algo`, `--reduction`,"
    " `--schedule`, `--device`, `--device cuda` without a GPU), a malformed TOML file |",
    "| 1 | anything else: a missing or corrupt artifact or dataset, a run that cannot be resumed,"
    " a misfit between parts, a full disk |",
    "| 130 / 143 | interrupted by SIGINT / SIGTERM; the line says what was kept and the command that"
    " continues (`marskit STAGE --resume RUN`) where there is one |",
    "",
    "The `--json` output of `artifacts list | verify | show | lineage` and `datasets list | show`, the",
    "interrupt messages and what a failed write leaves are described in [scripting.md](scripting.md).",
]


def option_line(param: click.Parameter) -> str:
    if isinstance(param, click.Argument):
        return f"| `{param.human_readable_name}` | argument | {getattr(param, 'help', '') or ''} |"
    names = ", ".join(f"`{n}`" for n in param.opts)
    default = "" if param.default in (None, False) or param.is_flag else f" (default: `{param.default}`)"
    return f"| {names} | option | {(param.help or '').strip()}{default} |"


def command_section(path: str, command: click.Command) -> list[str]:
    lines = [f"## `{path}`", "", (command.help or "").strip(), ""]
    params = [p for p in command.params if p.name != "help"]
    if params:
        lines += ["| name | kind | meaning |", "| --- | --- | --- |"]
        lines += [option_line(p) for p in params]
        lines.append("")
    return lines


def walk(group: click.Group, prefix: str) -> list[str]:
    lines: list[str] = []
    for name in sorted(group.commands):
        command = group.commands[name]
        path = f"{prefix} {name}"
        if isinstance(command, click.Group):
            lines += walk(command, path)
        else:
            lines += command_section(path, command)
    return lines


def reference() -> str:
    root = typer.main.get_command(app)
    assert isinstance(root, click.Group)
    lines = [
        "# CLI reference",
        "",
        "Generated from the commands by `python tools/cli_reference.py > docs/cli.md`; a test keeps it",
        "in step with `--help`.",
        "",
        *EXIT_CODES,
        "",
        *command_section("marskit", root),
        *walk(root, "marskit"),
    ]
    return "\n".join(lines).rstrip() + "\n"


if __name__ == "__main__":
    print(reference(), end="")
