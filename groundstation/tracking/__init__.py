"""Motion capture -> what planners see: drone state estimates and obstacle tracks (pure code, no bus).

catalog          what the mission says is in the room: drones (name, group, radius), obstacles (names, radii)
drone_estimator  one drone's constant-velocity Kalman filter (filterpy) with tracking-loss detection
tracker          every frame -> DroneState, ObstacleTracks (all, and per group), tracking-loss events
docs/runtime.md ("gs tracker") describes the outputs and when they are published.

Only the catalog is imported here: the sim reads it too, and the filters' modules import filterpy, which pulls
in scipy.stats (1.5 s at start-up); import drone_estimator and tracker from their modules.
"""

from groundstation.tracking.catalog import DroneInfo, ObstacleInfo, RoomCatalog

__all__ = ["DroneInfo", "ObstacleInfo", "RoomCatalog"]
