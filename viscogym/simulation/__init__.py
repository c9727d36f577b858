"""The simulation layer: scenes (validated TOML), the physical parameters they define, and the
batch of swimmers that the integrators advance. Everything above this layer (analysis,
environments, commands) talks to these names only, never to the kernels in :mod:`viscogym.physics`."""
from viscogym.simulation.scene import Scene, SceneError, load_scene, scene_path, shipped_scenes, validate_scene
from viscogym.simulation.swimmers import Samples, SimulationDiverged, SubdividedStepWarning, Swimmers

__all__ = ["Scene", "SceneError", "load_scene", "scene_path", "shipped_scenes", "validate_scene",
           "Samples", "SimulationDiverged", "SubdividedStepWarning", "Swimmers"]
