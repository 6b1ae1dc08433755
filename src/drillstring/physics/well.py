"""Well path by minimum curvature, and soft-string (torque-and-drag) normal forces.

Minimum curvature (Sawaryn & Thorogood, SPE-84246-PA, 2005): between two survey stations the
path is a circular arc; with unit tangents t1, t2 (pointing down-hole) and dogleg
beta = angle(t1, t2), the tangent at the fraction f of the arc is
t(f) = (sin((1 - f) beta) t1 + sin(f beta) t2) / sin(beta) and the step in (north, east, TVD) is
Delta_s / 2 (t1 + t(f)) RF over the sub-arc, RF = (2 / beta') tan(beta' / 2).

Soft string (Johancsik, Friesen & Dawson, SPE-11380-PA, 1984; Aadnoy et al. 2010): the string
follows the well axis, has no bending stiffness and touches the wall along each element. The
force an element of length Delta_s, buoyed weight w per length and mean axial tension T exerts
on the wall is the vector

    F_n = T (t_lower - t_upper) + w Delta_s (g - (g . t_mean) t_mean),     g = (0, 0, 1),

whose magnitude is, for small doglegs, Johancsik's
|F_n| = sqrt((T Delta_phi sin(theta_bar))^2 + (T Delta_theta - w Delta_s sin(theta_bar))^2) with
Delta_theta = theta_lower - theta_upper. The tension is integrated up from the bit,
T_upper = T_lower + w Delta_TVD (a rotating string: axial drag neglected, docs/rigs.md), and the
element's mean tension is used (second order in the element length; Johancsik use the tension at
the lower end). The vector form needs no azimuth in vertical parts (kick-off points).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from drillstring.physics.rig_data import Survey


def tangent(inclination_deg: np.ndarray, azimuth_deg: np.ndarray) -> np.ndarray:
    """Unit tangents (north, east, down) from inclination and azimuth [deg]; shape (..., 3)."""
    th = np.radians(inclination_deg)
    ph = np.radians(azimuth_deg)
    return np.stack([np.sin(th) * np.cos(ph), np.sin(th) * np.sin(ph), np.cos(th)], axis=-1)


def _angle(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Angle between unit vectors, accurate for small angles."""
    angle: np.ndarray = 2.0 * np.arctan2(
        np.linalg.norm(a - b, axis=-1), np.linalg.norm(a + b, axis=-1)
    )
    return angle


def _ratio_factor(beta: np.ndarray) -> np.ndarray:
    """RF = (2 / beta) tan(beta / 2), 1 for beta -> 0."""
    small = beta < 1e-8
    safe = np.where(small, 1.0, beta)
    return np.where(small, 1.0 + beta**2 / 12.0, 2.0 / safe * np.tan(0.5 * safe))


@dataclass(frozen=True)
class WellPath:
    """Minimum-curvature interpolation of a survey."""

    survey: Survey

    @property
    def _tangents(self) -> np.ndarray:
        return tangent(self.survey.inclination, self.survey.azimuth)

    def tangent_at(self, md: np.ndarray) -> np.ndarray:
        """Unit tangent (north, east, down) at measured depths ``md`` [m]."""
        md = np.atleast_1d(np.asarray(md, dtype=float))
        s = self.survey.md
        t = self._tangents
        k = np.clip(np.searchsorted(s, md, side="right") - 1, 0, len(s) - 2)
        f = (md - s[k]) / (s[k + 1] - s[k])
        t1, t2 = t[k], t[k + 1]
        beta = _angle(t1, t2)[:, None]
        straight = beta < 1e-12
        sb = np.where(straight, 1.0, np.sin(beta))
        w1 = np.where(straight, 1.0 - f[:, None], np.sin((1.0 - f[:, None]) * beta) / sb)
        w2 = np.where(straight, f[:, None], np.sin(f[:, None] * beta) / sb)
        out = w1 * t1 + w2 * t2
        tangent: np.ndarray = out / np.linalg.norm(out, axis=-1, keepdims=True)
        return tangent

    def position_at(self, md: np.ndarray) -> np.ndarray:
        """(north, east, TVD) [m] at measured depths ``md``: the minimum-curvature step from the
        station above each point, along the station's arc."""
        md = np.atleast_1d(np.asarray(md, dtype=float))
        s = self.survey.md
        t = self._tangents
        ds = np.diff(s)
        beta = _angle(t[:-1], t[1:])
        steps = 0.5 * ds[:, None] * (t[:-1] + t[1:]) * _ratio_factor(beta)[:, None]
        stations = np.vstack([np.zeros(3), np.cumsum(steps, axis=0)])
        k = np.clip(np.searchsorted(s, md, side="right") - 1, 0, len(s) - 2)
        tp = self.tangent_at(md)
        sub = _angle(t[k], tp)
        position: np.ndarray = (
            stations[k] + 0.5 * (md - s[k])[:, None] * (t[k] + tp) * _ratio_factor(sub)[:, None]
        )
        return position

    def inclination_at(self, md: np.ndarray) -> np.ndarray:
        """Inclination [deg] at ``md``."""
        inclination: np.ndarray = np.degrees(
            np.arccos(np.clip(self.tangent_at(md)[:, 2], -1.0, 1.0))
        )
        return inclination


@dataclass(frozen=True)
class SoftString:
    """Soft-string state of a discretised string (one row per element, top to bottom)."""

    tension_top: np.ndarray  #: axial tension at the upper end of each element [N]
    tension_bottom: np.ndarray  #: at the lower end [N]
    normal_force: np.ndarray  #: |F_n| of each element [N]
    normal_vector: np.ndarray  #: F_n (north, east, down) [N], shape (n, 3)

    @property
    def hook_load(self) -> float:
        """Tension at the top of the string [N]."""
        return float(self.tension_top[0])


def soft_string(
    path: WellPath,
    md_top: np.ndarray,
    md_bottom: np.ndarray,
    w: np.ndarray,
    tension_bit: float,
    loads: np.ndarray | None = None,
) -> SoftString:
    """Tension and wall force of each element [md_top, md_bottom] with buoyed weight per length
    ``w`` [N/m], from the tension at the bit (``-WOB``, compression negative) upward; ``loads``
    [N] are axial weights of point bodies hanging at the lower end of each element."""
    t_up = path.tangent_at(md_top)
    t_low = path.tangent_at(md_bottom)
    tvd = path.position_at(md_bottom)[:, 2] - path.position_at(md_top)[:, 2]
    weight = w * tvd  # axial weight component of a rotating string (no drag), exact on arcs
    loads = np.zeros_like(weight) if loads is None else loads
    below = np.concatenate([np.cumsum(weight[::-1])[::-1][1:], [0.0]])
    tension_bottom = tension_bit + below + np.cumsum(loads[::-1])[::-1]
    tension_top = tension_bottom + weight
    mean = 0.5 * (tension_top + tension_bottom)
    t_mean = t_up + t_low
    t_mean /= np.linalg.norm(t_mean, axis=-1, keepdims=True)
    down = np.array([0.0, 0.0, 1.0])
    g_perp = down - t_mean[:, 2:3] * t_mean
    length = (md_bottom - md_top)[:, None]
    vector = mean[:, None] * (t_low - t_up) + (w[:, None] * length) * g_perp
    return SoftString(
        tension_top=tension_top,
        tension_bottom=tension_bottom,
        normal_force=np.linalg.norm(vector, axis=-1),
        normal_vector=vector,
    )
