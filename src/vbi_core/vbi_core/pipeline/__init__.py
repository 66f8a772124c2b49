"""The pipeline's shared configuration and its ROS-free steps: crossings → estimates.

The nodes (thin rclpy adapters), ``vbi identify BAG`` and the tests all go through
:class:`PipelineConfig` and :func:`identify_crossing`.
"""

from __future__ import annotations

from .config import PIPELINE_KEYS, PipelineConfig
from .offline import identify_bag, identify_crossing, rejected
from .parameters import ParameterSpec, parameter_specs

__all__ = [
    "PIPELINE_KEYS",
    "ParameterSpec",
    "PipelineConfig",
    "identify_bag",
    "identify_crossing",
    "parameter_specs",
    "rejected",
]
