"""The integrated system of the paper's Section II on a simulated HRP-2-like humanoid (MuJoCo).

- ``model/``: the humanoid's MuJoCo model files (see ``humanoid.py`` for the loader and names).
- ``motion``: offline motion generation (full-body IK + torque distribution optimisation).
- ``thermal``: first-order motor temperature model.
- ``control``: the real-time controller (hand impedance control, feed-forward balance).
"""
