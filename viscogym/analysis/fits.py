"""Passive measurements from recorded samples: beat averages, rotation rate, speed, amplitude,
rotational friction. Angles in radians, times in tau, lengths in L."""
from __future__ import annotations

import numpy as np

from viscogym.physics.friction import drag_forces


def beat_average(values: np.ndarray, samples_per_beat: int) -> np.ndarray:
    """Average (..., S) samples over each beat -> (..., S // samples_per_beat)."""
    nb = values.shape[-1] // samples_per_beat
    v = values[..., : nb * samples_per_beat]
    return v.reshape(*v.shape[:-1], nb, samples_per_beat).mean(axis=-1)


def linear_slope(y: np.ndarray, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Least-squares slope and value at mean(x) of y (..., K) against x (K,)."""
    xm = x - x.mean()
    slope = (y * xm).sum(axis=-1) / (xm * xm).sum()
    return slope, y.mean(axis=-1)


def rotation_rate(theta_beats: np.ndarray, transient: int, t0: float = 0.0):
    """Omega (1/tau) fitted to beat-averaged theta after ``transient`` beats, and theta at mid-window."""
    tb = t0 + np.arange(theta_beats.shape[-1]) + 0.5
    return linear_slope(theta_beats[..., transient:], tb[transient:])


def beat_end_values(values: np.ndarray, samples_per_beat: int) -> np.ndarray:
    """The sample at the end of each beat (same beat phase every beat): (..., S, d) -> (..., nb, d)."""
    return values[..., samples_per_beat - 1 :: samples_per_beat, :]


def swimming_speed(com: np.ndarray, samples_per_beat: int, transient: int) -> np.ndarray:
    """Mean centre-of-mass displacement per beat (L / tau) over the beats after the transient."""
    return speed_from_beat_ends(beat_end_values(com, samples_per_beat), transient)


def speed_from_beat_ends(ends: np.ndarray, transient: int) -> np.ndarray:
    """Mean displacement per beat (L / tau) of the beat-end centres of mass (..., beats, 2) after
    the transient."""
    step = np.linalg.norm(np.diff(ends[..., transient:, :], axis=-2), axis=-1)
    return step.mean(axis=-1)


def beat_amplitude(shapes: np.ndarray) -> np.ndarray:
    """Half the peak-to-peak lateral bead excursion over one beat, in the swimming frame (L).

    shapes (S, B, N, 2) over one beat; the frame is the centre of mass of each snapshot with its
    axis along the beat-averaged polarity.
    """
    com = shapes.mean(axis=2, keepdims=True)
    pol = shapes[:, :, 0, :] - shapes[:, :, -1, :]
    axis = pol.mean(axis=0)
    axis /= np.linalg.norm(axis, axis=-1, keepdims=True)
    normal = np.stack([-axis[:, 1], axis[:, 0]], axis=-1)
    lateral = np.einsum("sbnd,bd->sbn", shapes - com, normal)
    return 0.5 * (lateral.max(axis=(0, 2)) - lateral.min(axis=(0, 2)))


def rotational_friction(chain, pos: np.ndarray, eta: np.ndarray, omega: float = 1.0) -> float:
    """xi_R = T / Omega of a rigid rotation at rate omega about the centre of mass of pos (N, 2).

    The torque is that of the RFT drag on the velocities Omega x (r_i - r_c); units xi_perp L^3.
    """
    rc = pos.mean(axis=0)
    rel = pos - rc
    vel = omega * np.stack([-rel[:, 1], rel[:, 0]], axis=-1)
    f = np.empty_like(pos)
    drag_forces(chain, np.ascontiguousarray(pos), vel, np.ascontiguousarray(eta, dtype=float), f)
    torque = np.sum(rel[:, 0] * f[:, 1] - rel[:, 1] * f[:, 0])
    return -torque / omega
