"""UKF prediction of collision-relevant entities (paper "Uncertainty Modeling and Propagation").

- `obstacle_tracker.ObstacleTracker`: one obstacle on filterpy's UnscentedKalmanFilter (runtime tracker,
  reference). Imported from its module, not here: filterpy pulls in scipy.stats (1.5 s at start-up), which
  only the tracker needs, and every process that loads a mission imports this package for its checks.
- `CvUkf` / `TrackState`: the same filter batched in torch over any leading dims (batch simulator).
- `roll_forward_shared_trajectory`: a neighbour's shared plan advanced by one UKF step per cycle of age.
"""

from groundstation.prediction.config import NeighbourPredictionConfig, TrackerConfig
from groundstation.prediction.neighbour import roll_forward_shared_trajectory
from groundstation.prediction.ukf import CvUkf, TrackState

__all__ = [
    "CvUkf",
    "NeighbourPredictionConfig",
    "TrackState",
    "TrackerConfig",
    "roll_forward_shared_trajectory",
]
