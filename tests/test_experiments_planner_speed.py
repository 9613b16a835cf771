"""The benchmark's reference Algorithm 1 and the batched planner compute the same thing."""

from dataclasses import replace

import torch

from groundstation.experiments.planner_speed import SpeedSetting, make_scene, reference_cycle
from groundstation.planner import GrfMppi, PlanningContext, neighbour_entities
from groundstation.planner.sampler import sample_perturbations


def test_batched_planner_equals_the_straightforward_reference():
    setting = SpeedSetting("tiny", agents=5, samples=48, horizon=6, dt=0.1)
    scene = make_scene(setting, seed=2)
    # make ours compute exactly the reference's terms: exact Phi and attraction, every agent a neighbour
    cfg = scene.cfg.with_(sdf_grid_spacing=0.0, attraction=replace(scene.cfg.attraction, method="exact"),
                          max_neighbours=setting.agents, sensing_radius=100.0, temperature=0.5)
    pos = scene.context.occupants
    ctx = PlanningContext(pattern=scene.pattern, occupants=pos,
                          neighbours=neighbour_entities(pos, scene.plans, None, 100.0, setting.agents, cfg.agent_radius))
    planner = GrfMppi(cfg)
    noise = sample_perturbations(1, setting.agents, setting.samples, setting.horizon, planner.noise_std, planner.generator)
    ours = planner.optimise(scene.state, ctx, noise).controls[0]
    with torch.inference_mode():
        reference = reference_cycle(cfg, scene.state[0], scene.pattern, pos[0], scene.plans[0], noise[0])
    torch.testing.assert_close(ours, reference, rtol=1e-4, atol=1e-4)
