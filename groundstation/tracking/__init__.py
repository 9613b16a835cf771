"""Motion capture -> what planners see: drone state estimates and obstacle tracks (pure code, no bus).

catalog          what the mission says is in the room: drones (name, group, radius), obstacles (names, radii)
drone_estimator  one drone's constant-velocity Kalman filter (filterpy) with tracking-loss detection
tracker          every frame -> DroneState, ObstacleTracks (all, and per group), tracking-loss events
docs/runtime.md ("gs tracker") describes the outputs and when they are published.
"""

from groundstation.tracking.catalog import DroneInfo, ObstacleInfo, RoomCatalog
from groundstation.tracking.drone_estimator import DroneEstimator, EstimatorConfig
from groundstation.tracking.tracker import Tracker, TrackerOutput, TrackingConfig

__all__ = ["DroneEstimator", "DroneInfo", "EstimatorConfig", "ObstacleInfo", "RoomCatalog", "Tracker",
           "TrackerOutput", "TrackingConfig"]
