"""`marskit inspect REF`: how expressive a representation is, in seconds, with no RL."""

from __future__ import annotations

import json
import math

import typer
from rich.table import Table

from marskit.finetune import load_policy
from marskit.representation import load_representation
from marskit.representation.measure import format_number, measure_quality
from marskit.representation.quality import Quality
from marskit_cli.common import console


def inspect_command(
    ref: str = typer.Argument(..., help="Representation: NAME, NAME:vK or an artifact folder."),
    dataset: str | None = typer.Option(
        None, "--dataset", help="Dataset id or folder (default: the representation's parent dataset)."
    ),
    policy: str | None = typer.Option(
        None, "--policy", help="Policy artifact of the same env: replay its sequences through REF."
    ),
    episodes: int = typer.Option(2, "--episodes", min=1, help="Episodes per replay (with --policy)."),
    seed: int = typer.Option(0, "--seed", help="Seeds the probe states, latent actions and families."),
    as_json: bool = typer.Option(False, "--json", help="Print the report as JSON."),
) -> None:
    """Reach, eta response, reconstruction per family and (with --policy) replay of a representation."""
    rep = load_representation(ref)
    loaded_policy = load_policy(policy) if policy else None
    quality = measure_quality(rep, dataset=dataset, seed=seed, policy=loaded_policy, episodes=episodes)
    if as_json:
        values = json.loads(json.dumps(quality.to_dict(), default=float).replace("NaN", "null"))
        console.print_json(json.dumps({"ref": rep.artifact.ref if rep.artifact else ref, **values}))
        return
    render(rep.artifact.ref if rep.artifact else ref, quality)


def render(ref: str, quality: Quality) -> None:
    reach, eta = quality.reach, quality.eta
    dataset = quality.extra.get("dataset")
    console.print(f"[bold cyan]{ref}[/bold cyan] on {dataset} ({quality.windows} held-out windows)")
    table = Table("reach (uniform latent actions at data states)", "decoded", "data")
    f = format_number
    table.add_row("mean |a| (of the bound)", f(reach.decoded_abs_action), f(reach.data_abs_action))
    table.add_row("share |a| > 0.8", f(reach.decoded_strong_share), f(reach.data_strong_share))
    table.add_row("spread over latents", format_number(reach.spread), "")
    console.print(table)
    table = Table("a_eta", *(f"{v:+.1f}" for v in eta.a_eta[::2]))
    table.add_row("decoded eta", *(format_number(v) for v in eta.decoded_eta[::2]))
    console.print(table)
    p = eta.data_eta_percentiles
    console.print(
        f"eta range {format_number(eta.range)} against the data's p5-p95 span {format_number(eta.data_span)}"
        f" (p5 {p['p5']:.3f}, p50 {p['p50']:.3f}, p95 {p['p95']:.3f})"
    )
    table = Table("reconstruction family", "relative error")
    for family, value in quality.reconstruction.items():
        table.add_row(family, format_number(value))
    console.print(table)
    if quality.replay is not None:
        table = Table("replay of " + str(quality.extra.get("policy")), "value")
        for key, value in quality.replay.items():
            table.add_row(key, "nan" if math.isnan(value) else f"{value:.3f}")
        console.print(table)
