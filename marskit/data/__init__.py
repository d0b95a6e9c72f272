"""Datasets: collection into Minari, loading, the legacy D4RL import, and c-step windows."""

from marskit.data.collect import CollectConfig, collect
from marskit.data.d4rl import import_d4rl
from marskit.data.episodes import Episode
from marskit.data.sample import SAMPLE_PATH, install_sample
from marskit.data.store import (
    LoadedDataset,
    dataset_summary,
    download_dataset,
    list_datasets,
    open_dataset,
)
from marskit.data.summary import DatasetSummary
from marskit.data.windows import WindowBatch, Windows, make_windows, transition_scale

__all__ = [
    "SAMPLE_PATH",
    "CollectConfig",
    "DatasetSummary",
    "Episode",
    "LoadedDataset",
    "WindowBatch",
    "Windows",
    "collect",
    "dataset_summary",
    "download_dataset",
    "import_d4rl",
    "install_sample",
    "list_datasets",
    "make_windows",
    "open_dataset",
    "transition_scale",
]
