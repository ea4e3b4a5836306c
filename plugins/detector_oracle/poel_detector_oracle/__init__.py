"""The ``oracle`` detector: ground truth from the simulator, the reference for learned detectors."""

from .boxes import mask_box, segmentation_boxes
from .oracle import OracleDetector, ground_truth_positions

__all__ = ["OracleDetector", "ground_truth_positions", "mask_box", "segmentation_boxes"]
