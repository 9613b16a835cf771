"""Mission files: the YAML schema, its validation and loading (docs/missions.md).

    from groundstation.mission import load_mission, MissionError
    mission = load_mission("mission_files/aero.yaml")
"""

from groundstation.mission.errors import MissionError
from groundstation.mission.loader import load_mission, load_mission_text
from groundstation.mission.schema import (Arena, Battery, Clock, ConvergedTrigger, Drivers, DynamicObstacle, Group,
                                          GroupPhase, KillEvent, Mission, Mocap, Obstacles, OperatorTrigger, Phase,
                                          Prediction, Radio, RadioLink, Robot, RobotType, StaticObstacle, Takeoff,
                                          TimeoutTrigger, Trigger, WaypointTrigger, WorkerPolicy)

__all__ = [
    "Arena", "Battery", "Clock", "ConvergedTrigger", "Drivers", "DynamicObstacle", "Group", "GroupPhase", "KillEvent",
    "Mission", "MissionError", "Mocap", "Obstacles", "OperatorTrigger", "Phase", "Prediction", "Radio", "RadioLink",
    "Robot", "RobotType", "StaticObstacle", "Takeoff", "TimeoutTrigger", "Trigger", "WaypointTrigger", "WorkerPolicy",
    "load_mission", "load_mission_text",
]
