r"""Beyond the paper: the strike in a canonical frame, using the rotational symmetry of the robot.

**Symmetry.** Turning joint 1 by :math:`\psi` and moving the base on its slides by the rotation
:math:`R_z(\psi)` about the tee's vertical axis rotates the whole robot about that axis. Gravity is
vertical, the base servos are isotropic in x and y and only the ball touches the robot, so every
strike is equivariant: the same command launches :math:`R_z(\psi)\, v` from :math:`R_z(\psi)\, p`
(checked to 1e-12 m/s in ``tests/test_canonical.py``). One dataset at the nominal pre-hit pose
therefore serves every launch azimuth: the paper's methods instead feed the world-frame
:math:`v_0` of a different pose into a map fitted at the nominal one.

**Forward model.** `ForwardModel` fits the launch :math:`v(\dot q)` and the separation point
:math:`p_{sep}(\dot q)` of the nominal pose as cubic polynomials in the standardised command, by
least squares on the clean strikes (robustly: strikes whose residual exceeds 5 sigma are dropped
and the fit repeated). The strike joints set the launch speed and elevation; the azimuth they
give is almost constant, and the yaw takes care of it.

**Inversion.** For a desired :math:`v_0` the command solves the two equations
:math:`\|v_{xy}(\dot q)\| = \|v_{0,xy}\|` and :math:`v_z(\dot q) = v_{0,z}` by Newton's method, and the
yaw is :math:`\psi = \operatorname{atan2}(v_{0,y}, v_{0,x}) - \operatorname{atan2}(v_y, v_x)`. The shot
is then re-solved from the predicted launch point :math:`R_z(\psi) p_{sep}` and the two steps
alternate until they agree (three rounds).
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from mjgolf.dataset import StrikeDataset
from mjgolf.errors import DatasetError

DEGREE = 3
OUTLIER_SIGMAS = 5.0
OUTLIER_FLOOR = 1e-3  # m/s, residuals below this are never outliers (well under the noise floor)


def Rz(psi: float) -> np.ndarray:
    c, s = np.cos(psi), np.sin(psi)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def rotate_config(q: np.ndarray, psi: float, pivot_xy: np.ndarray | None = None) -> np.ndarray:
    """The configuration rotated by `psi` about the vertical through `pivot_xy` (default the tee).

    qpos layout of `mjgolf.scene`: base_x, base_y, joint1 (about +z), ..., so the base position turns
    about the pivot and joint 1 gains psi.
    """
    q = np.asarray(q, float).copy()
    pivot = np.zeros(2) if pivot_xy is None else np.asarray(pivot_xy, float)
    q[0:2] = Rz(psi)[:2, :2] @ (q[0:2] - pivot) + pivot
    q[2] += psi
    return q


def _features(u: np.ndarray) -> np.ndarray:
    """Monomials of the standardised command u (N, 2) up to `DEGREE`."""
    cols = [np.ones(len(u))]
    for d in range(1, DEGREE + 1):
        for i in range(d + 1):
            cols.append(u[:, 0] ** (d - i) * u[:, 1] ** i)
    return np.stack(cols, axis=1)


@dataclass
class ForwardModel:
    """Launch velocity and separation point of the nominal pose as polynomials of the command."""

    mean: np.ndarray  # (2,) command standardisation
    scale: np.ndarray  # (2,)
    coef: np.ndarray  # (n_features, 6): columns v_ball (3), p_sep (3)
    rms: np.ndarray  # (6,) training residual RMS
    n: int

    @classmethod
    def fit(cls, qdot: np.ndarray, v_ball: np.ndarray, p_sep: np.ndarray) -> ForwardModel:
        qdot, y = np.asarray(qdot, float), np.concatenate([v_ball, p_sep], axis=1)
        keep = np.isfinite(y).all(axis=1)
        mean, scale = qdot[keep].mean(0), qdot[keep].std(0) + 1e-12
        x = _features((qdot - mean) / scale)
        for _ in range(5):
            coef, *_ = np.linalg.lstsq(x[keep], y[keep], rcond=None)
            res = np.where(np.isfinite(y), y - x @ coef, np.inf)
            sigma = np.sqrt(np.mean(res[keep] ** 2, axis=0))
            new = keep & (np.abs(res[:, :3]) <= np.maximum(OUTLIER_SIGMAS * sigma[:3], OUTLIER_FLOOR)).all(axis=1)
            if (new == keep).all():
                break
            keep = new
        return cls(mean, scale, coef, sigma, int(keep.sum()))

    @classmethod
    def from_dataset(cls, ds: StrikeDataset, mask: np.ndarray | None = None) -> ForwardModel:
        if "p_sep" not in ds.extras:
            raise DatasetError("the strike dataset lacks p_sep; collect it again with mjgolf.collect")
        m = ds.ok if mask is None else ds.ok & mask
        return cls.fit(ds.qdot[m], ds.v_ball[m], ds.extras["p_sep"][m])

    def predict(self, qdot: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(v_ball, p_sep) for commands qdot (N, 2) or (2,)."""
        q = np.atleast_2d(np.asarray(qdot, float))
        y = _features((q - self.mean) / self.scale) @ self.coef
        if np.ndim(qdot) == 1:
            return y[0, :3], y[0, 3:]
        return y[:, :3], y[:, 3:]

    def save(self, path: str | Path) -> None:
        d = {"kind": "forward_poly", "degree": DEGREE, "mean": self.mean.tolist(), "scale": self.scale.tolist(),
             "coef": self.coef.tolist(), "rms": self.rms.tolist(), "n": self.n}
        Path(path).write_text(json.dumps(d))

    @classmethod
    def load(cls, path: str | Path) -> ForwardModel:
        try:
            d = json.loads(Path(path).read_text())
            if d.get("kind") != "forward_poly" or d.get("degree") != DEGREE:
                raise ValueError("not a cubic forward model")
            return cls(np.array(d["mean"]), np.array(d["scale"]), np.array(d["coef"]), np.array(d["rms"]), d["n"])
        except (OSError, ValueError, KeyError, TypeError) as exc:
            raise DatasetError(f"corrupt forward model {path}: {exc}") from exc


@dataclass(frozen=True)
class CanonicalCommand:
    qdot: np.ndarray  # (2,) rad/s
    psi: float  # rad, yaw of the pre-hit pose relative to the nominal one
    v_pred: np.ndarray  # (3,) world launch predicted by the forward model
    p_sep: np.ndarray  # (3,) world launch point predicted
    residual: float  # m/s, |v_pred - v0|
    iterations: int


def invert(fm: ForwardModel, v0: np.ndarray, qdot_start: np.ndarray, tol: float = 1e-10,
           max_iter: int = 50) -> CanonicalCommand:
    """Command and yaw whose predicted launch is `v0` (Newton on speed-in-plane and vertical speed)."""
    v0 = np.asarray(v0, float)
    target = np.array([np.hypot(v0[0], v0[1]), v0[2]])
    q = np.asarray(qdot_start, float).copy()

    def g(qq: np.ndarray) -> np.ndarray:
        v, _ = fm.predict(qq)
        return np.array([np.hypot(v[0], v[1]), v[2]])

    iterations = 0
    for iterations in range(1, max_iter + 1):  # noqa: B007 - the count is returned
        r = g(q) - target
        if np.abs(r).max() < tol:
            break
        h = 1e-4
        J = np.stack([(g(q + h * e) - g(q - h * e)) / (2 * h) for e in np.eye(2)], axis=1)
        step = np.linalg.solve(J, -r)
        q = q + np.clip(step, -5.0, 5.0)
    v, p = fm.predict(q)
    psi = float(np.arctan2(v0[1], v0[0]) - np.arctan2(v[1], v[0]))
    R = Rz(psi)
    return CanonicalCommand(q, psi, R @ v, R @ p, float(np.linalg.norm(R @ v - v0)), iterations)
