"""Deploying and inspecting policies: export to TorchScript/ONNX, videos, SB3 models as artifacts."""

from marskit.deploy.export import ExportResult, SequenceModule, export_policy
from marskit.deploy.sb3 import from_sb3, save_actor_policy
from marskit.deploy.video import VideoResult, record_video

__all__ = [
    "ExportResult",
    "SequenceModule",
    "VideoResult",
    "export_policy",
    "from_sb3",
    "record_video",
    "save_actor_policy",
]
