"""Deploying and inspecting policies: export to TorchScript/ONNX, videos, SB3 models as artifacts."""
