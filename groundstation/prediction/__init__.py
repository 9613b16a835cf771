"""UKF prediction of collision-relevant entities (paper "Uncertainty Modeling and Propagation").

- `ObstacleTracker`: one obstacle on filterpy's UnscentedKalmanFilter (runtime tracker, reference).
- `CvUkf` / `TrackState`: the same filter batched in torch over any leading dims (batch simulator).
- `roll_forward_shared_trajectory`: a neighbour's shared plan advanced by one UKF step per cycle of age.
"""

from groundstation.prediction.config import NeighbourPredictionConfig, TrackerConfig
from groundstation.prediction.neighbour import roll_forward_shared_trajectory
from groundstation.prediction.obstacle_tracker import ObstacleTracker
from groundstation.prediction.ukf import CvUkf, TrackState

__all__ = [
    "CvUkf",
    "NeighbourPredictionConfig",
    "ObstacleTracker",
    "TrackState",
    "TrackerConfig",
    "roll_forward_shared_trajectory",
]
