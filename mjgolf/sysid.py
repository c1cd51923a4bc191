"""System identification of the strike: inverse models from the launch velocity to the joint command.

The paper (Sec. III-C-3, IV-C) samples joint-velocity commands ``qdot = (qdot1, qdot2)`` (rad/s; qdot1 is
the last arm joint, qdot2 the second-last), records the ball's launch velocity ``v = (vx, vy, vz)`` (m/s,
world frame), and fits inverse models ``v -> qdot``:

* `RansacModel`: two linear models ``qdot_j = a_j . v + b_j`` (j = 1, 2), found with RANSAC, which also
  labels the bad strikes (club misses, glancing or double hits) as outliers.
* `MLPModel`: a 3 -> 8 -> 8 -> 2 MLP trained on the RANSAC inliers for 40,960 Adam iterations.

Both follow the `InverseModel` protocol (``name``, ``predict``, ``save``, ``load``); `load_model` loads
either by the kind stored in the file. `fit_models` fits both on a `StrikeDataset`, saves them and
reports held-out accuracy. `forward_linear` is the least-squares forward map ``qdot -> v`` on the inliers.

RANSAC details (what "inlier" means here)
-----------------------------------------
One RANSAC run fits both joints at once (a linear model ``qdot = [v, 1] B`` with B (4, 2), i.e. two
independent least-squares fits sharing their samples), so there is a single joint inlier mask. The
residual of strike i is the scaled max-norm

    rho_i = max_j |qdot_ij - a_j . v_i - b_j| / t_j,

and strike i is an inlier iff rho_i <= 1, i.e. both joint residuals lie within their thresholds t_j
(rad/s). Unless given explicitly, the thresholds come from a robust noise scale in two stages:

1. RANSAC with t_j = MAD(qdot_j) (scikit-learn's default threshold, per joint) gives a preliminary fit;
2. sigma_j = 1.4826 * MAD(r_j) over its inliers (a consistent estimate of the Gaussian std), and the final
   RANSAC uses t_j = k * sigma_j with k = ``threshold_sigmas`` (default 3, which keeps 99.7 % of Gaussian
   inlier noise per joint).

After RANSAC the model is refined: least squares on the consensus set, re-classification of all strikes
with that model, repeated until the mask is stable (`RansacModel._refine`); ``coef`` / ``intercept`` are
the final least-squares fit and ``inlier_mask_`` its inliers.

Each RANSAC run evaluates all ``max_trials`` = 10,000 hypotheses, as in the paper (no early stop):
``numpy.random.default_rng(seed)`` draws 10,000 minimal samples of 4 strikes, each is solved exactly
(``[v_s, 1] B = qdot_s``; samples whose 4 x 4 design has a condition number above 1e8, e.g. with a
repeated strike, are skipped), and every hypothesis is scored on all strikes in float32 (about 50 M
residual tests per run; ~0.3 s on 2 cores). The hypothesis with the most inliers wins (on
ties, the one with the smallest sum of squared scaled residuals over its inliers), and the run's model
is the least-squares fit on its consensus set; `RansacModel.n_trials` is the number of non-degenerate
hypotheses scored.
Strikes with a non-finite launch velocity (allowed for failed strikes in a `StrikeDataset`) are outliers.
"""

from __future__ import annotations

import contextlib
import json
import math
import os
import threading
import time
import zipfile
from collections.abc import Callable
from concurrent.futures import Future
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any, ClassVar, NamedTuple, Protocol, runtime_checkable

import numpy as np

from mjgolf.dataset import StrikeDataset
from mjgolf.errors import DatasetError, MjgolfError

FORMAT_VERSION = 1
MAD_TO_SIGMA = 1.4826  # 1 / Phi^-1(3/4): sigma = 1.4826 MAD for Gaussian data
DEFAULT_ITERATIONS = 40_960  # paper Sec. IV-C
MIN_SAMPLES = 4  # RANSAC minimal sample: 3 inputs + intercept
MAX_SAMPLE_COND = 1e8  # RANSAC skips minimal samples whose design is this ill-conditioned
SCORE_CHUNK = 250  # RANSAC hypotheses scored per matrix product


@runtime_checkable
class InverseModel(Protocol):
    """A fitted inverse strike model ``v (m/s) -> qdot (rad/s)``."""

    name: ClassVar[str]

    def predict(self, v: np.ndarray) -> np.ndarray:
        """Joint command (N, 2) for launch velocities (N, 3); a single (3,) vector gives (2,)."""
        ...

    def save(self, path: str | Path) -> Path: ...

    @classmethod
    def load(cls, path: str | Path) -> InverseModel: ...


# ----------------------------------------------------------------------------------------------- helpers


def _as_batch(x: np.ndarray, dim: int, what: str) -> tuple[np.ndarray, bool]:
    """Return ``x`` as a float (N, dim) array and whether it was a single (dim,) vector."""
    x = np.asarray(x, float)
    if x.shape == (dim,):
        return x[None, :], True
    if x.ndim != 2 or x.shape[1] != dim:
        raise ValueError(f"{what} must have shape ({dim},) or (N, {dim}), got {x.shape}")
    return x, False


def _check_xy(v: np.ndarray, qdot: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    v, _ = _as_batch(v, 3, "v")
    qdot, _ = _as_batch(qdot, 2, "qdot")
    if len(v) != len(qdot):
        raise ValueError(f"v and qdot have different lengths ({len(v)} != {len(qdot)})")
    return v, qdot


def _atomic_write(path: Path, write: Callable[[Any], None], mode: str) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(path.name + f".tmp{os.getpid()}")
    with open(tmp, mode) as f:
        write(f)
    tmp.replace(path)
    return path


def _read_model_file(path: str | Path) -> tuple[str, dict[str, Any]]:
    """Read a model file (JSON or npz) into (kind, fields); raise `DatasetError` if unreadable."""
    path = Path(path)
    if not path.is_file():
        raise DatasetError(f"no sysid model at {path}")
    try:
        if zipfile.is_zipfile(path):
            with np.load(path, allow_pickle=False) as z:
                fields = {k: z[k] for k in z.files}
            kind = str(fields.get("kind", ""))
        else:
            fields = json.loads(path.read_text())
            if not isinstance(fields, dict):
                raise ValueError("top level is not a JSON object")
            kind = str(fields.get("kind", ""))
    except (OSError, ValueError, EOFError, zipfile.BadZipFile, UnicodeDecodeError) as exc:
        raise DatasetError(f"corrupt sysid model {path}: {type(exc).__name__}: {exc}") from exc
    if not kind:
        raise DatasetError(f"corrupt sysid model {path}: no 'kind' field")
    try:
        version = int(np.asarray(fields.get("format_version", -1)))
    except (TypeError, ValueError) as exc:
        raise DatasetError(f"corrupt sysid model {path}: bad format_version ({exc})") from exc
    if version != FORMAT_VERSION:
        raise DatasetError(f"sysid model {path} has format version {version}, expected {FORMAT_VERSION}")
    return kind, fields


def _array(fields: dict[str, Any], key: str, shape: tuple[int | None, ...], path: Path) -> np.ndarray:
    """Field ``key`` as a finite float array of ``shape`` (None = any length); else `DatasetError`."""
    if key not in fields:
        raise DatasetError(f"corrupt sysid model {path}: missing {key!r}")
    try:
        a = np.asarray(fields[key], dtype=float)
    except (TypeError, ValueError) as exc:
        raise DatasetError(f"corrupt sysid model {path}: {key!r} is not numeric ({exc})") from exc
    ok = a.ndim == len(shape) and all(s is None or s == n for s, n in zip(shape, a.shape, strict=True))
    if not ok:
        raise DatasetError(f"corrupt sysid model {path}: {key!r} has shape {a.shape}, expected {shape}")
    if not np.isfinite(a).all():
        raise DatasetError(f"corrupt sysid model {path}: {key!r} has non-finite values")
    return a


# ---------------------------------------------------------------------------------------------- RANSAC


def _scaled_max_residual(y_true: np.ndarray, y_pred: np.ndarray, scale: np.ndarray) -> np.ndarray:
    """rho_i = max_j |y_ij - yhat_ij| / t_j (RANSAC loss; inlier iff rho_i <= 1)."""
    return np.max(np.abs(y_true - y_pred) / scale, axis=1)


def _mad(x: np.ndarray, axis: int = 0) -> np.ndarray:
    return np.median(np.abs(x - np.median(x, axis=axis)), axis=axis)


@dataclass
class RansacModel:
    """RANSAC linear inverse model ``qdot = A v + b`` (A: (2, 3) rad/s per m/s, b: (2,) rad/s).

    Hyperparameters are constructor arguments; `fit` fills ``coef``, ``intercept``, ``threshold`` (t_j,
    rad/s, the inlier thresholds of the module docstring), ``n_trials``, ``inlier_fraction`` and the
    training-data ``inlier_mask_`` (not saved).
    """

    name: ClassVar[str] = "ransac"

    seed: int = 0
    max_trials: int = 10_000
    threshold_sigmas: float = 3.0
    residual_threshold: tuple[float, float] | None = None  # rad/s per joint; None = k sigma (2 stages)
    coef: np.ndarray | None = None
    intercept: np.ndarray | None = None
    threshold: np.ndarray | None = None
    n_trials: int = 0
    n_train: int = 0
    inlier_fraction: float = math.nan
    inlier_mask_: np.ndarray | None = field(default=None, repr=False)

    def _consensus(self, v: np.ndarray, qdot: np.ndarray, t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """One RANSAC run with thresholds t (2,): (least-squares B (4, 2) on the best hypothesis' consensus
        set, that consensus set (N,) bool)."""
        n = len(v)
        design = np.column_stack([v, np.ones(n)])
        rng = np.random.default_rng(self.seed)
        idx = rng.integers(0, n, size=(self.max_trials, MIN_SAMPLES))
        xs = design[idx]  # (T, 4, 4)
        keep = np.linalg.cond(xs) < MAX_SAMPLE_COND  # also drops samples that repeat a strike
        if not keep.any():
            raise DatasetError("RANSAC: every minimal sample is degenerate (the launch velocities are collinear)")
        sol = np.linalg.solve(xs[keep], qdot[idx[keep]])  # (T', 4, 2)
        w = (sol / t).astype(np.float32)  # scaled: inlier iff |[v, 1] w_j - qdot_j / t_j| <= 1 for both j
        x_t, qf = np.ascontiguousarray(design.T, np.float32), (qdot / t).astype(np.float32)
        counts = np.empty(len(w), np.int64)
        for s in range(0, len(w), SCORE_CHUNK):
            r = [np.abs(w[s : s + SCORE_CHUNK, :, j] @ x_t - qf[:, j]) for j in range(2)]  # (chunk, N) each
            counts[s : s + SCORE_CHUNK] = np.count_nonzero(np.maximum(*r) <= 1.0, axis=1)
        self.n_trials = len(w)
        best_rss, best_mask = np.inf, np.zeros(n, bool)
        for k in np.flatnonzero(counts == counts.max()):  # ties: the smallest squared scaled residual
            rho = _scaled_max_residual(qdot, design @ sol[k], t)
            mask = rho <= 1.0
            rss = float(np.sum(rho[mask] ** 2))
            if rss < best_rss:
                best_rss, best_mask = rss, mask
        lsq, *_ = np.linalg.lstsq(design[best_mask], qdot[best_mask], rcond=None)  # refit on the consensus set
        return lsq, best_mask

    def fit(self, v: np.ndarray, qdot: np.ndarray) -> np.ndarray:
        """Fit on all strikes (bad strikes become outliers); return the (N,) bool inlier mask.

        Rows with non-finite ``v`` are excluded and count as outliers.
        """
        v, qdot = _check_xy(v, qdot)
        finite = np.isfinite(v).all(axis=1) & np.isfinite(qdot).all(axis=1)
        vf, qf = v[finite], qdot[finite]
        if len(vf) < 10:
            raise DatasetError(f"RANSAC needs at least 10 strikes with a finite launch velocity, got {len(vf)}")
        floor = 1e-9 + 1e-9 * np.abs(qf).max(axis=0)
        if self.residual_threshold is not None:
            t = np.asarray(self.residual_threshold, float)
            if t.shape != (2,) or not (t > 0).all():
                raise ValueError(f"residual_threshold must be two positive numbers (rad/s), got {t}")
        else:
            b1, in1 = self._consensus(vf, qf, np.maximum(_mad(qf), floor))  # stage 1: t_j = MAD(qdot_j)
            res = (qf - np.column_stack([vf, np.ones(len(vf))]) @ b1)[in1]
            t = np.maximum(self.threshold_sigmas * MAD_TO_SIGMA * _mad(res), floor)  # stage 2: t_j = k sigma_j
        _, in2 = self._consensus(vf, qf, t)
        self.threshold = t
        inl = self._refine(vf, qf, in2)
        mask = np.zeros(len(v), bool)
        mask[np.flatnonzero(finite)[inl]] = True
        self.inlier_mask_ = mask
        self.n_train = len(v)
        self.inlier_fraction = float(mask.mean())
        return mask

    def _refine(self, v: np.ndarray, qdot: np.ndarray, inl: np.ndarray, max_rounds: int = 20) -> np.ndarray:
        """Least-squares refit on the consensus set, re-classify with the refit model, repeat until stable.

        The consensus set is that of the best *minimal-sample* model, whose 4-point
        fit is noisy; with a tight k-sigma threshold that drops a few percent of the true inliers.
        Re-classifying with the least-squares model fixes that (a local optimisation step, as in
        LO-RANSAC). Sets ``coef`` / ``intercept``; returns the final mask.
        """
        design = np.column_stack([v, np.ones(len(v))])
        for _ in range(max_rounds):
            sol, *_ = np.linalg.lstsq(design[inl], qdot[inl], rcond=None)
            new = _scaled_max_residual(qdot, design @ sol, self.threshold) <= 1.0  # type: ignore[arg-type]
            if new.sum() < 4 or np.array_equal(new, inl):
                break
            inl = new
        else:
            sol, *_ = np.linalg.lstsq(design[inl], qdot[inl], rcond=None)
        self.coef, self.intercept = sol[:3].T.copy(), sol[3].copy()
        return inl

    def _require_fit(self) -> tuple[np.ndarray, np.ndarray]:
        if self.coef is None or self.intercept is None:
            raise RuntimeError("RansacModel is not fitted")
        return self.coef, self.intercept

    def predict(self, v: np.ndarray) -> np.ndarray:
        """qdot = A v + b: (N, 3) -> (N, 2) rad/s, or (3,) -> (2,)."""
        coef, intercept = self._require_fit()
        x, single = _as_batch(v, 3, "v")
        y = x @ coef.T + intercept
        return y[0] if single else y

    def residual(self, v: np.ndarray, qdot: np.ndarray) -> np.ndarray:
        """Scaled residual rho (N,) of the module docstring for observed strikes (rho <= 1: inlier)."""
        coef, intercept = self._require_fit()
        v, qdot = _check_xy(v, qdot)
        with np.errstate(invalid="ignore"):
            rho = _scaled_max_residual(qdot, v @ coef.T + intercept, np.asarray(self.threshold))
        return np.where(np.isfinite(rho), rho, np.inf)

    def inliers(self, v: np.ndarray, qdot: np.ndarray) -> np.ndarray:
        """Classify observed strikes with the fitted model and thresholds: (N,) bool, True = inlier."""
        return self.residual(v, qdot) <= 1.0

    def save(self, path: str | Path) -> Path:
        """Write a JSON file (floats are written with full precision, so a reload predicts identically)."""
        coef, intercept = self._require_fit()
        doc = {
            "kind": self.name,
            "format_version": FORMAT_VERSION,
            "coef": coef.tolist(),
            "intercept": intercept.tolist(),
            "threshold": np.asarray(self.threshold).tolist(),
            "seed": self.seed,
            "max_trials": self.max_trials,
            "threshold_sigmas": self.threshold_sigmas,
            "n_trials": self.n_trials,
            "n_train": self.n_train,
            "inlier_fraction": self.inlier_fraction,
        }
        text = json.dumps(doc, indent=2)
        return _atomic_write(Path(path), lambda f: f.write(text), "w")

    @classmethod
    def load(cls, path: str | Path) -> RansacModel:
        """Load a file written by `save`; raise `DatasetError` if it is corrupt or not a RANSAC model."""
        path = Path(path)
        kind, d = _read_model_file(path)
        if kind != cls.name:
            raise DatasetError(f"sysid model {path} is a {kind!r} model, not {cls.name!r}")
        try:
            return cls(
                seed=int(d.get("seed", 0)),
                max_trials=int(d.get("max_trials", 10_000)),
                threshold_sigmas=float(d.get("threshold_sigmas", 3.0)),
                coef=_array(d, "coef", (2, 3), path),
                intercept=_array(d, "intercept", (2,), path),
                threshold=_array(d, "threshold", (2,), path),
                n_trials=int(d.get("n_trials", 0)),
                n_train=int(d.get("n_train", 0)),
                inlier_fraction=float(d.get("inlier_fraction", math.nan)),
            )
        except (TypeError, ValueError) as exc:
            raise DatasetError(f"corrupt sysid model {path}: {exc}") from exc


# ------------------------------------------------------------------------------------------------- MLP


def _glorot(key: Any, n_in: int, n_out: int) -> Any:
    import jax

    lim = math.sqrt(6.0 / (n_in + n_out))
    return jax.random.uniform(key, (n_in, n_out), minval=-lim, maxval=lim)


def _mlp_forward(params: list[tuple[Any, Any]], x: Any, tanh: Callable[[Any], Any]) -> Any:
    """h_0 = x; h_{l+1} = tanh(h_l W_l + b_l) for hidden layers; output h_L W_L + b_L (linear)."""
    for w, b in params[:-1]:
        x = tanh(x @ w + b)
    w, b = params[-1]
    return x @ w + b


class _TrainerKey(NamedTuple):
    n_pad: int  # rows of the (zero-padded) training set
    batch: int | None  # minibatch size; None = full batch
    iterations: int
    hidden: tuple[int, ...]
    lr: float
    lr_final_ratio: float


_TRAINERS: dict[_TrainerKey, Future] = {}
_TRAINERS_LOCK = threading.Lock()
_IMPORT_LOCK = threading.Lock()


def _trainer(key: _TrainerKey) -> Callable[..., Any]:
    """The compiled trainer for `key`, compiled once per process (thread-safe: a caller that finds it
    being compiled by another thread waits for that compilation)."""
    with _TRAINERS_LOCK:
        fut, owner = _TRAINERS.get(key), False
        if fut is None:
            fut, owner = Future(), True
            _TRAINERS[key] = fut
    if owner:
        try:
            fut.set_result(_compile_trainer(key))
        except BaseException as exc:
            with _TRAINERS_LOCK:
                del _TRAINERS[key]
            fut.set_exception(exc)
    return fut.result()


def _compile_trainer(key: _TrainerKey) -> Callable[..., Any]:
    """``train(seed, x, y, w, draws) -> (params, history, L_initial, L_final)``, ahead-of-time compiled.

    x (n_pad, 3), y (n_pad, 2) standardised float32 with zero rows past the data, w (n_pad,) 1 for data
    rows and 0 for padding (the full-batch losses are w-weighted means), draws (iterations, batch) int32
    row indices into the data (None for full batch). The Glorot weights come from
    ``jax.random.PRNGKey(seed)`` inside the compiled program.
    """
    with _IMPORT_LOCK:  # a warm-up thread may be importing them (a concurrent import can see half a module)
        import jax
        import jax.numpy as jnp
        import optax

    sizes = (3, *key.hidden, 2)
    opt = optax.adam(optax.cosine_decay_schedule(key.lr, key.iterations, alpha=key.lr_final_ratio))

    def loss_fn(p: Any, xb: Any, yb: Any, wb: Any = None) -> Any:
        r = jnp.sum((_mlp_forward(p, xb, jnp.tanh) - yb) ** 2, axis=1)
        return 0.5 * (jnp.mean(r) if wb is None else jnp.sum(wb * r) / jnp.sum(wb))

    def train(seed: Any, x: Any, y: Any, w: Any, draws: Any) -> tuple[Any, Any, Any, Any]:
        keys = jax.random.split(jax.random.PRNGKey(seed), len(sizes) - 1)
        p0 = [(_glorot(k, a, b), jnp.zeros(b)) for k, a, b in zip(keys, sizes[:-1], sizes[1:], strict=True)]

        def step(carry: Any, idx: Any) -> tuple[Any, Any]:
            p, s = carry
            loss, g = jax.value_and_grad(loss_fn)(p, *((x, y, w) if idx is None else (x[idx], y[idx])))
            upd, s = opt.update(g, s, p)
            return (optax.apply_updates(p, upd), s), loss

        (p1, _), hist = jax.lax.scan(step, (p0, opt.init(p0)), draws, length=key.iterations)
        return p1, hist, loss_fn(p0, x, y, w), loss_fn(p1, x, y, w)

    f32, sds = jnp.float32, jax.ShapeDtypeStruct
    draws = None if key.batch is None else sds((key.iterations, key.batch), jnp.int32)
    args = (sds((), jnp.uint32), sds((key.n_pad, 3), f32), sds((key.n_pad, 2), f32), sds((key.n_pad,), f32), draws)
    return jax.jit(train).lower(*args).compile()


@dataclass
class MLPModel:
    """MLP inverse model 3 -> 8 -> 8 -> 2 (tanh hidden units, linear output), in standardised units.

    With x = (v - mu_v) / s_v and the network f, the prediction is qdot = mu_q + s_q * f(x), where mu, s
    are the mean and std of the training inputs / targets. Training minimises the mean squared error in
    standardised units, L = (1 / 2B) sum_{i in batch} ||f(x_i) - (qdot_i - mu_q) / s_q||^2, with Adam
    (learning rate ``lr`` decayed by a cosine schedule to ``lr * lr_final_ratio``) for ``iterations``
    steps on minibatches of ``batch_size`` strikes drawn uniformly with replacement (``None`` or a
    batch larger than the data = full batch), all inside one ``jax.jit``-compiled ``jax.lax.scan``.
    Minibatches because a full-batch step on ~4k strikes costs ~0.15-0.4 ms on CPU (40,960 steps: 6-16 s);
    256 draws x 40,960 steps is still ~2,700 passes over 4k strikes. ``jax.random.PRNGKey(seed)`` seeds
    the Glorot-uniform weights (biases zero); the batch indices are drawn up front on the host with
    ``numpy.random.default_rng(seed)`` and scanned over (drawing them inside the scan with
    ``jax.random`` doubled the training time on CPU). The program is compiled ahead of time for a
    zero-padded training set of ``pad_to`` rows (`_compile_trainer`; the padding carries zero weight and
    is never drawn, so the result equals unpadded training), once per process and shape: `warm_up`
    compiles it before the data exist, which `mjgolf.collect` does on a spare thread while it strikes.
    Compilation takes ~1 s and the 40,960 steps ~1.1 s on the 2-core VM. Training runs in float32; the
    trained weights are stored as float64 numpy arrays and `predict` runs in numpy (no JAX needed after
    training).
    """

    name: ClassVar[str] = "mlp"

    seed: int = 0
    iterations: int = DEFAULT_ITERATIONS
    hidden: tuple[int, ...] = (8, 8)
    batch_size: int | None = 256
    lr: float = 1e-2
    lr_final_ratio: float = 1e-2
    pad_to: int | None = None  # pad the training set to this many rows (one compiled trainer for any n <= pad_to)
    weights: list[np.ndarray] = field(default_factory=list, repr=False)  # W_0, W_1, ... (n_in, n_out)
    biases: list[np.ndarray] = field(default_factory=list, repr=False)
    x_mean: np.ndarray | None = None
    x_std: np.ndarray | None = None
    y_mean: np.ndarray | None = None
    y_std: np.ndarray | None = None
    initial_loss: float = math.nan  # full-batch L before training
    final_loss: float = math.nan  # full-batch L after training
    n_train: int = 0

    def fit(self, v: np.ndarray, qdot: np.ndarray) -> np.ndarray:
        """Train on (v, qdot) (normally the RANSAC inliers); return the loss history (iterations,).

        ``history[i]`` is the minibatch loss L before update i (``history[0]``: at the initial weights);
        the full-batch losses before and after are ``initial_loss`` and ``final_loss``.
        """
        v, qdot = _check_xy(v, qdot)
        if not (np.isfinite(v).all() and np.isfinite(qdot).all()):
            raise ValueError("MLP training data must be finite")
        if len(v) < 2:
            raise DatasetError(f"MLP needs at least 2 training strikes, got {len(v)}")
        if self.iterations < 1:
            raise ValueError(f"iterations must be >= 1, got {self.iterations}")
        self.x_mean, self.y_mean = v.mean(0), qdot.mean(0)
        self.x_std = np.where(v.std(0) > 1e-12, v.std(0), 1.0)
        self.y_std = np.where(qdot.std(0) > 1e-12, qdot.std(0), 1.0)
        n = len(v)
        n_pad = max(self.pad_to or n, n)
        x, y, w = np.zeros((n_pad, 3), np.float32), np.zeros((n_pad, 2), np.float32), np.zeros(n_pad, np.float32)
        x[:n], y[:n], w[:n] = (v - self.x_mean) / self.x_std, (qdot - self.y_mean) / self.y_std, 1.0
        key = self._trainer_key(n_pad, n)
        draws = None  # full batch: the scan has no per-step input
        if key.batch is not None:
            draws = np.random.default_rng(self.seed).integers(0, n, size=(self.iterations, key.batch), dtype=np.int32)
        params, hist, initial, final = _trainer(key)(np.uint32(self.seed), x, y, w, draws)
        self.weights = [np.asarray(w, float) for w, _ in params]
        self.biases = [np.asarray(b, float) for _, b in params]
        self.initial_loss, self.final_loss = float(initial), float(final)
        self.n_train = len(v)
        return np.asarray(hist, float)

    def _trainer_key(self, n_pad: int, n: int) -> _TrainerKey:
        batch = None if self.batch_size is None or self.batch_size >= n else int(self.batch_size)
        return _TrainerKey(n_pad, batch, self.iterations, tuple(self.hidden), self.lr, self.lr_final_ratio)

    def warm_up(self, n_pad: int) -> None:
        """Compile the trainer that `fit` uses for up to `n_pad` minibatch-trained strikes with
        ``pad_to = n_pad`` (e.g. in a background thread while the strikes are collected). A failure
        here is left for `fit` to raise."""
        with contextlib.suppress(Exception):
            _trainer(self._trainer_key(n_pad, n_pad))

    def predict(self, v: np.ndarray) -> np.ndarray:
        """qdot = mu_q + s_q f((v - mu_v) / s_v): (N, 3) -> (N, 2) rad/s, or (3,) -> (2,)."""
        if not self.weights or self.x_mean is None or self.x_std is None or self.y_mean is None:
            raise RuntimeError("MLPModel is not fitted")
        x, single = _as_batch(v, 3, "v")
        f = _mlp_forward(list(zip(self.weights, self.biases, strict=True)), (x - self.x_mean) / self.x_std, np.tanh)
        y = self.y_mean + self.y_std * f
        return y[0] if single else y

    def save(self, path: str | Path) -> Path:
        """Write an npz file: W_l, b_l (float64), the standardisation and scalar metadata."""
        if not self.weights:
            raise RuntimeError("MLPModel is not fitted")
        arrays: dict[str, Any] = {
            "kind": np.array(self.name),
            "format_version": np.array(FORMAT_VERSION),
            "activation": np.array("tanh"),
            "n_layers": np.array(len(self.weights)),
            "x_mean": self.x_mean,
            "x_std": self.x_std,
            "y_mean": self.y_mean,
            "y_std": self.y_std,
            "seed": np.array(self.seed),
            "iterations": np.array(self.iterations),
            "batch_size": np.array(-1 if self.batch_size is None else self.batch_size),
            "lr": np.array(self.lr),
            "lr_final_ratio": np.array(self.lr_final_ratio),
            "initial_loss": np.array(self.initial_loss),
            "final_loss": np.array(self.final_loss),
            "n_train": np.array(self.n_train),
        }
        for i, (w, b) in enumerate(zip(self.weights, self.biases, strict=True)):
            arrays[f"W{i}"], arrays[f"b{i}"] = w, b
        return _atomic_write(Path(path), lambda f: np.savez(f, **arrays), "wb")

    @classmethod
    def load(cls, path: str | Path) -> MLPModel:
        """Load a file written by `save`; raise `DatasetError` if it is corrupt or not an MLP model."""
        path = Path(path)
        kind, d = _read_model_file(path)
        if kind != cls.name:
            raise DatasetError(f"sysid model {path} is a {kind!r} model, not {cls.name!r}")
        try:
            if str(d.get("activation", "")) != "tanh":
                raise DatasetError(f"sysid model {path} has activation {d.get('activation')!r}, expected 'tanh'")
            n_layers = int(d["n_layers"])
            if not 1 <= n_layers <= 16:
                raise DatasetError(f"corrupt sysid model {path}: n_layers = {n_layers}")
            weights, biases, n_in = [], [], 3
            for i in range(n_layers):
                w = _array(d, f"W{i}", (n_in, None), path)
                n_in = w.shape[1]
                weights.append(w)
                biases.append(_array(d, f"b{i}", (n_in,), path))
            if n_in != 2:
                raise DatasetError(f"corrupt sysid model {path}: the last layer has {n_in} outputs, not 2")
            batch_size = int(d.get("batch_size", -1))
            return cls(
                seed=int(d.get("seed", 0)),
                iterations=int(d.get("iterations", DEFAULT_ITERATIONS)),
                batch_size=None if batch_size < 1 else batch_size,
                hidden=tuple(w.shape[1] for w in weights[:-1]),
                lr=float(d.get("lr", 1e-2)),
                lr_final_ratio=float(d.get("lr_final_ratio", 1e-2)),
                weights=weights,
                biases=biases,
                x_mean=_array(d, "x_mean", (3,), path),
                x_std=_array(d, "x_std", (3,), path),
                y_mean=_array(d, "y_mean", (2,), path),
                y_std=_array(d, "y_std", (2,), path),
                initial_loss=float(d.get("initial_loss", math.nan)),
                final_loss=float(d.get("final_loss", math.nan)),
                n_train=int(d.get("n_train", 0)),
            )
        except (KeyError, TypeError, ValueError) as exc:
            if isinstance(exc, DatasetError):
                raise
            raise DatasetError(f"corrupt sysid model {path}: {type(exc).__name__}: {exc}") from exc


MODEL_KINDS: dict[str, type[RansacModel] | type[MLPModel]] = {RansacModel.name: RansacModel, MLPModel.name: MLPModel}


def load_model(path: str | Path) -> RansacModel | MLPModel:
    """Load a saved inverse model of any kind (dispatch on the file's ``kind``)."""
    kind, _ = _read_model_file(path)
    if kind not in MODEL_KINDS:
        raise DatasetError(f"sysid model {path} has unknown kind {kind!r}; known: {sorted(MODEL_KINDS)}")
    return MODEL_KINDS[kind].load(path)


# ------------------------------------------------------------------------------------- forward model


@dataclass
class ForwardLinear:
    """Least-squares forward map v = A qdot + c (A: (3, 2) m/s per rad/s, c: (3,) m/s).

    ``rms`` (3,) is the residual RMS (m/s) per component on the ``n`` strikes it was fitted on.
    """

    A: np.ndarray
    c: np.ndarray
    rms: np.ndarray
    n: int

    def predict(self, qdot: np.ndarray) -> np.ndarray:
        """Launch velocity (N, 3) m/s for commands (N, 2) rad/s, or (2,) -> (3,)."""
        x, single = _as_batch(qdot, 2, "qdot")
        y = x @ self.A.T + self.c
        return y[0] if single else y

    def to_dict(self) -> dict[str, Any]:
        return {"A": self.A.tolist(), "c": self.c.tolist(), "rms": self.rms.tolist(), "n": self.n}


def forward_linear(ds: StrikeDataset, inliers: np.ndarray | None = None, seed: int = 0) -> ForwardLinear:
    """Fit v = A qdot + c by least squares, min sum_i ||v_i - A qdot_i - c||^2, on the ok inlier strikes.

    ``inliers`` (N,) bool defaults to the mask of a `RansacModel` (seeded ``seed``) fitted on ``ds``.
    """
    if inliers is None:
        inliers = RansacModel(seed=seed).fit(ds.v_ball, ds.qdot)
    sel = np.asarray(inliers, bool) & ds.ok & np.isfinite(ds.v_ball).all(axis=1)
    if sel.sum() < 3:
        raise DatasetError(f"forward_linear needs at least 3 ok inlier strikes, got {int(sel.sum())}")
    design = np.column_stack([ds.qdot[sel], np.ones(sel.sum())])
    sol, *_ = np.linalg.lstsq(design, ds.v_ball[sel], rcond=None)
    A, c = sol[:2].T, sol[2]
    rms = np.sqrt(np.mean((design @ sol - ds.v_ball[sel]) ** 2, axis=0))
    return ForwardLinear(A=A, c=c, rms=rms, n=int(sel.sum()))


# ------------------------------------------------------------------------------------------ fit both


@dataclass
class HeldOutError:
    """Error e = qdot_pred - qdot_true (rad/s) on ``n`` held-out strikes.

    ``rms`` / ``median`` are per joint (qdot1, qdot2): sqrt(mean e_j^2) and median |e_j|; ``rms_norm`` and
    ``median_norm`` use the Euclidean norm ||e||. NaN when n = 0.
    """

    n: int
    rms: tuple[float, float]
    median: tuple[float, float]
    rms_norm: float
    median_norm: float

    @classmethod
    def of(cls, pred: np.ndarray, true: np.ndarray) -> HeldOutError:
        if len(true) == 0:
            return cls(0, (math.nan, math.nan), (math.nan, math.nan), math.nan, math.nan)
        e = pred - true
        norm = np.linalg.norm(e, axis=1)
        rms = np.sqrt(np.mean(e**2, axis=0))
        med = np.median(np.abs(e), axis=0)
        return cls(
            n=len(e),
            rms=(float(rms[0]), float(rms[1])),
            median=(float(med[0]), float(med[1])),
            rms_norm=float(np.sqrt(np.mean(norm**2))),
            median_norm=float(np.median(norm)),
        )


@dataclass
class SysidReport:
    """Result of `fit_models`.

    ``heldout[name]`` is the error on all held-out ok strikes; ``heldout_inliers[name]`` on those held-out
    ok strikes that the fitted RANSAC thresholds classify as inliers (the strikes a model can hope to
    reproduce). Times are wall-clock seconds and include the first import of JAX in the process
    and XLA compilation (about 1-3 s each on a 2-core CPU).
    """

    ransac_path: Path
    mlp_path: Path
    report_path: Path
    n_strikes: int
    n_fit: int  # strikes given to RANSAC (all strikes except the held-out ok ones)
    n_holdout: int
    n_inliers: int
    inlier_fraction: float  # n_inliers / n_fit
    inlier_fraction_ok: float  # fraction of the ok strikes in the fit set that are inliers
    n_mlp_train: int  # ok inliers
    ransac_trials: int
    threshold: tuple[float, float]  # rad/s, t_1 and t_2
    ransac_fit_s: float
    mlp_fit_s: float
    mlp_iterations: int
    mlp_loss_initial: float
    mlp_loss_final: float
    heldout: dict[str, HeldOutError]
    heldout_inliers: dict[str, HeldOutError]
    forward: ForwardLinear
    seed: int

    def to_dict(self) -> dict[str, Any]:
        d = {k: v for k, v in self.__dict__.items() if k not in ("heldout", "heldout_inliers", "forward")}
        d.update({k: str(getattr(self, k)) for k in ("ransac_path", "mlp_path", "report_path")})
        d["heldout"] = {k: asdict(v) for k, v in self.heldout.items()}
        d["heldout_inliers"] = {k: asdict(v) for k, v in self.heldout_inliers.items()}
        d["forward"] = self.forward.to_dict()
        d["fit_code"] = fit_fingerprint()
        return d

    def summary(self) -> str:
        """A few human-readable lines."""
        lines = [
            f"sysid: {self.n_strikes} strikes, fit on {self.n_fit}, held out {self.n_holdout} ok strikes",
            f"  RANSAC: {self.n_inliers} inliers ({100 * self.inlier_fraction:.1f}% of the fit strikes, "
            f"{100 * self.inlier_fraction_ok:.1f}% of the ok ones), thresholds {self.threshold[0]:.3g}, "
            f"{self.threshold[1]:.3g} rad/s, {self.ransac_trials} trials, {self.ransac_fit_s:.2f} s",
            f"  MLP: {self.mlp_iterations} iterations on {self.n_mlp_train} ok inliers, loss "
            f"{self.mlp_loss_initial:.3g} -> {self.mlp_loss_final:.3g}, {self.mlp_fit_s:.2f} s",
        ]
        for label, table in (("held-out ok", self.heldout), ("held-out ok inliers", self.heldout_inliers)):
            for name, e in table.items():
                lines.append(
                    f"  {name:6s} {label} (n={e.n}): RMS {e.rms[0]:.3g}, {e.rms[1]:.3g} rad/s; "
                    f"median |e| {e.median[0]:.3g}, {e.median[1]:.3g} rad/s"
                )
        return "\n".join(lines)


def fit_fingerprint() -> str:
    """Short hash of this module's source: ``sysid_report.json`` records it, so that a cached fit made by
    other fitting code is refitted (`mjgolf.pipeline.sysid_folder`)."""
    from mjgolf.strike import file_hash

    return file_hash(__file__)


def _fit_mlp_model(n_strikes: int, seed: int = 0, iterations: int = DEFAULT_ITERATIONS) -> MLPModel:
    """The MLP that `fit_models` trains for a dataset of `n_strikes` strikes (padded to that many rows)."""
    return MLPModel(seed=seed, iterations=iterations, pad_to=n_strikes)


def warm_up_fit(n_strikes: int, iterations: int = DEFAULT_ITERATIONS) -> None:
    """Compile the MLP trainer that `fit_models` will use on a dataset of `n_strikes` strikes
    (`MLPModel.warm_up`), e.g. on a spare thread while the strikes are collected."""
    _fit_mlp_model(n_strikes, iterations=iterations).warm_up(n_strikes)


def split_holdout(ds: StrikeDataset, holdout: float, seed: int) -> tuple[np.ndarray, np.ndarray]:
    """Seeded split: ``round(holdout * n_ok)`` random ok strikes are held out; return (fit_idx, hold_idx)."""
    if not 0.0 <= holdout < 1.0:
        raise ValueError(f"holdout must lie in [0, 1), got {holdout}")
    ok_idx = np.flatnonzero(ds.ok)
    rng = np.random.default_rng(seed)
    hold = np.sort(rng.permutation(ok_idx)[: int(round(holdout * len(ok_idx)))])
    fit = np.setdiff1d(np.arange(len(ds)), hold)
    return fit, hold


def fit_models(
    ds: StrikeDataset,
    out_dir: str | Path,
    seed: int = 0,
    holdout: float = 0.2,
    iterations: int = DEFAULT_ITERATIONS,
) -> SysidReport:
    """Fit `RansacModel` and `MLPModel`, save them in ``out_dir`` and evaluate them on held-out strikes.

    The ok strikes are split (seeded) into ``1 - holdout`` / ``holdout``. RANSAC is fitted on all strikes
    except the held-out ones (failed strikes included: RANSAC labels them outliers); the MLP is trained on
    the ok RANSAC inliers. The saved models are these (fitted without the held-out strikes), so the
    reported accuracy is theirs. Writes ``ransac.json``, ``mlp.npz`` and ``sysid_report.json``.
    """
    out = Path(out_dir)
    fit_idx, hold_idx = split_holdout(ds, holdout, seed)
    v, q, ok = ds.v_ball[fit_idx], ds.qdot[fit_idx], ds.ok[fit_idx]

    t0 = time.perf_counter()
    ransac = RansacModel(seed=seed)
    mask = ransac.fit(v, q)
    t_ransac = time.perf_counter() - t0

    train = mask & ok
    t0 = time.perf_counter()
    mlp = _fit_mlp_model(len(ds), seed, iterations)
    mlp.fit(v[train], q[train])
    t_mlp = time.perf_counter() - t0

    vh, qh = ds.v_ball[hold_idx], ds.qdot[hold_idx]
    hold_in = ransac.inliers(vh, qh) if len(hold_idx) else np.zeros(0, bool)
    models: dict[str, RansacModel | MLPModel] = {"ransac": ransac, "mlp": mlp}
    heldout = {k: HeldOutError.of(m.predict(vh), qh) for k, m in models.items()}
    heldout_in = {k: HeldOutError.of(m.predict(vh[hold_in]), qh[hold_in]) for k, m in models.items()}
    fit_mask = np.zeros(len(ds), bool)
    fit_mask[fit_idx[mask]] = True

    report = SysidReport(
        ransac_path=ransac.save(out / "ransac.json"),
        mlp_path=mlp.save(out / "mlp.npz"),
        report_path=out / "sysid_report.json",
        n_strikes=len(ds),
        n_fit=len(fit_idx),
        n_holdout=len(hold_idx),
        n_inliers=int(mask.sum()),
        inlier_fraction=ransac.inlier_fraction,
        inlier_fraction_ok=float(train.sum() / max(ok.sum(), 1)),
        n_mlp_train=int(train.sum()),
        ransac_trials=ransac.n_trials,
        threshold=(float(ransac.threshold[0]), float(ransac.threshold[1])),  # type: ignore[index]
        ransac_fit_s=t_ransac,
        mlp_fit_s=t_mlp,
        mlp_iterations=iterations,
        mlp_loss_initial=mlp.initial_loss,
        mlp_loss_final=mlp.final_loss,
        heldout=heldout,
        heldout_inliers=heldout_in,
        forward=forward_linear(ds, fit_mask),
        seed=seed,
    )
    text = json.dumps(report.to_dict(), indent=2)
    _atomic_write(report.report_path, lambda f: f.write(text), "w")
    return report


def main(argv: list[str] | None = None) -> int:
    """``python -m mjgolf.sysid DATASET_DIR [--out DIR] [--seed S] [--iterations N]``: refit and report."""
    import argparse
    import sys

    ap = argparse.ArgumentParser(prog="python -m mjgolf.sysid", description="Fit the inverse strike models.")
    ap.add_argument("dataset", help="strike dataset folder (StrikeDataset.save)")
    ap.add_argument("--out", default=None, help="output folder (default: the dataset folder)")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--iterations", type=int, default=DEFAULT_ITERATIONS, help="MLP training iterations")
    ap.add_argument("--holdout", type=float, default=0.2, help="fraction of the ok strikes held out")
    args = ap.parse_args(argv)
    try:
        ds = StrikeDataset.load(args.dataset)
        report = fit_models(ds, args.out or args.dataset, args.seed, args.holdout, args.iterations)
    except MjgolfError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    print(report.summary())
    print(f"wrote {report.ransac_path}, {report.mlp_path}, {report.report_path}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
