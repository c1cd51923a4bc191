"""Contact fidelity of the club-ball impact in MuJoCo, MJX and PyBullet (issue #7).

``python -m experiments.contact_fidelity [--quick] [--out DIR]`` writes ``report.md``, ``results.json``
(the raw numbers; NaN written as null) and PNG plots into its run folder (default
``runs/contact_fidelity-<timestamp>``).

* (a) `impact`: a free club head (the box of ``mjcf/club.xml``) hits the ball at rest, head on and
  2 cm off centre, against the rigid-body impulse law, over e, V, timestep and the sub-step phase.
* (b) `strike`: the whole-arm strike of `mjgolf.strike` in MuJoCo C and in PyBullet
  (`pybullet_scene`, a URDF generated from the compiled MuJoCo model): repeatability under 1e-6 rad
  perturbations, RANSAC outlier fractions, neighbour differences of launches.
* (c) MJX against MuJoCo C on (a) and (b); (d) steps/s and strikes/s.

PyBullet is optional (``pip install -e .[pybullet]``); without it the PyBullet parts are reported as
not installed and the MuJoCo parts still run.
"""
