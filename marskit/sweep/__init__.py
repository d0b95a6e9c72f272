"""Sweeps: a grid of finetune trials (and the datasets and representations they share) on a backend."""

from marskit.sweep.local import LocalBackend
from marskit.sweep.plan import Plan, Task, plan_sweep
from marskit.sweep.run import SweepInterrupted, SweepProgress, SweepResult, run_sweep
from marskit.sweep.spec import PretrainSpec, SweepSpec, load_spec, spec_from_dict

__all__ = [
    "LocalBackend",
    "Plan",
    "PretrainSpec",
    "SweepInterrupted",
    "SweepProgress",
    "SweepResult",
    "SweepSpec",
    "Task",
    "load_spec",
    "plan_sweep",
    "run_sweep",
    "spec_from_dict",
]
