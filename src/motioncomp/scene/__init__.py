"""Scenes around the FR3: obstacles and a table in the base frame, their file format and CLI strings, the MuJoCo
model with them added, and the differentiable geometry (torch kinematics, arm spheres, signed distances)
that the constraint costs use."""

from motioncomp.scene.files import load_scene, save_scene, scene_from_dict, scene_to_dict
from motioncomp.scene.mjmodel import check_start, obstacle_contacts, scene_model
from motioncomp.scene.parse import parse_goal, parse_obstacle, scene_from_args
from motioncomp.scene.shapes import Box, Capsule, Scene, Sphere

__all__ = ["Box", "Capsule", "Scene", "Sphere", "check_start", "load_scene", "obstacle_contacts", "parse_goal",
           "parse_obstacle", "save_scene", "scene_from_args", "scene_from_dict", "scene_model", "scene_to_dict"]
