"""inertial-gym: the vehicles of L. Jaulin's *Mobile robotics: Inertial* (2024) in MuJoCo.

Subpackages: ``inertial_gym.models`` (book equations and MJCF), ``inertial_gym.controllers``
(chapter 5 baselines), ``inertial_gym.envs`` (Gymnasium environments; importing it registers them).
"""

__version__ = "0.1.0"
