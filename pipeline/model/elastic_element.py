"""The nonlinear series elastic element (NSEE): geometry and torque laws.

Paper Sec. II-B and the start of Sec. III. Two bars of lengths R and r turn
about a common axis O and are coupled by n tension springs of rate k_s that
rest at length R - r, so the element has zero stiffness at zero deflection
and stiffens as it deflects.

Every closed form here takes a namespace ``xp`` (numpy by default). Passing
``sympy`` evaluates the very same code symbolically, which is how the tests
prove that these formulas equal the ones derived in ``derivations/``.

The exact law is compiled too (``compiled_torque``, ``compiled_stiffness``,
numba, operation for operation as ``NSEE.torque`` and ``NSEE.stiffness``), on
the constants ``law_constants`` packs: the integrators' and the balances'
inner loops call it.

Shared parameters
-----------------
Every law of ``NSEE`` takes:

theta : array_like
    Deflection [rad].
xp : module, optional
    The namespace its closed form is evaluated in (numpy; sympy for the
    proofs of tests/test_nsee.py).

and returns an array (or expression) of the shape of ``theta``.
"""

import math
from collections.abc import Callable
from dataclasses import dataclass
from functools import cached_property, lru_cache

import numpy as np
from numba import njit

# Samples of k_ns over (0, pi] used to bracket the first stiffness zero.
_PEAK_SEARCH_POINTS = 2048
# Samples of k_ns over [0, peak] for its largest value (max_stiffness).
_STIFFNESS_SAMPLES = 4097


@dataclass(frozen=True)
class TorqueLaw:
    """A static, odd torque law tau(theta) with its tangent stiffness.

    Attributes
    ----------
    name : str
        ``"exact"`` (eq. tns) or ``"maclaurin"`` (eq. mac).
    torque : callable
        theta [rad] -> tau [N m], vectorised.
    stiffness : callable
        theta [rad] -> d tau / d theta [N m/rad], vectorised, closed form.
    theta_max : float
        Upper end [rad] of the range on which the law is strictly
        increasing and physically meaningful; inversions stay inside it.
    """

    name: str  # "exact" or "maclaurin"
    torque: Callable
    stiffness: Callable
    theta_max: float  # [rad]


@dataclass(frozen=True)
class NSEE:
    """Geometry and spring data of the NSEE, in SI units.

    Attributes
    ----------
    n_springs : int
        Number of tension springs n.
    k_s : float
        Rate of each spring [N/m].
    R, r : float
        Bar lengths [m], R > r > 0.
    """

    n_springs: int
    k_s: float
    R: float
    r: float

    @property
    def alpha(self):
        """alpha = 2 (R - r)^2 / (R r) [rad^2], defined above eq. (mac)."""
        return 2 * (self.R - self.r) ** 2 / (self.R * self.r)

    @property
    def beta(self):
        """beta = R r [m^2], defined above eq. (mac)."""
        return self.R * self.r

    @property
    def torque_scale(self):
        """n k_s beta [N m]: the large-deflection limit of N_tau(A)."""
        return self.n_springs * self.k_s * self.beta

    def spring_length(self, theta, xp=np):
        """Spring length l_s(theta) [m]. Implements eq. (ls).

        Written as l_s^2 = (R - r)^2 + 4 R r sin^2(theta/2), which equals
        R^2 + r^2 - 2 R r cos(theta) and keeps l_s - (R - r) accurate for
        small theta.

        Returns
        -------
        ndarray
            l_s [m].
        """
        R, r = self.R, self.r
        return xp.sqrt((R - r) ** 2 + 4 * R * r * xp.sin(theta / 2) ** 2)

    def stretch(self, theta, xp=np):
        """Spring extension l_s(theta) - (R - r) [m] beyond its rest length.

        As (l_s^2 - (R - r)^2) / (l_s + R - r): no cancellation at small
        theta, where both terms tend to R - r.

        Returns
        -------
        ndarray
            [m].
        """
        R, r = self.R, self.r
        return 4 * R * r * xp.sin(theta / 2) ** 2 / (self.spring_length(theta, xp) + R - r)

    def spring_force(self, theta, xp=np):
        """Tension F_s(theta) [N] of each spring. Implements eq. (Fs).

        Returns
        -------
        ndarray
            F_s [N], per spring.
        """
        return self.k_s * self.stretch(theta, xp)

    def potential_energy(self, theta, xp=np):
        """Elastic energy V(theta) = n k_s (l_s - (R - r))^2 / 2 [J] of the springs.

        Its derivative is eq. (tns) (tests/test_nsee.py proves it): the
        torque is conservative, and V sets the undamped free response
        (pipeline.solvers.free_response).

        Returns
        -------
        ndarray
            V [J].
        """
        return 0.5 * self.n_springs * self.k_s * self.stretch(theta, xp) ** 2

    def torque(self, theta, xp=np):
        """Exact output torque tau_ns(theta) [N m]. Implements eq. (tns).

        n springs, each pulling with F_s on the moment arm R r sin(theta)/l_s:
        tau = n k_s (R r)^2 4 sin^2(theta/2) sin(theta) / (l_s (l_s + R - r)),
        with l_s - (R - r) in the cancellation-free form of spring_force;
        fused so that the integrator's inner loop evaluates l_s once.

        Returns
        -------
        ndarray
            tau_ns [N m].
        """
        R, r = self.R, self.r
        s2 = xp.sin(theta / 2) ** 2
        l_s = xp.sqrt((R - r) ** 2 + 4 * R * r * s2)
        return (4 * self.n_springs * self.k_s * (R * r) ** 2) * s2 * xp.sin(theta) / (l_s * (l_s + (R - r)))

    def stiffness(self, theta, xp=np):
        """Exact tangent stiffness k_ns(theta) [N m/rad]. Implements eq. (kns).

        With tau = n k_s R r sin(theta) (1 - d/l_s), d = R - r and
        dl_s/dtheta = R r sin(theta)/l_s:
        k_ns = n k_s R r [cos(theta) (l_s - d)/l_s + d R r sin^2(theta)/l_s^3].

        Returns
        -------
        ndarray
            k_ns [N m/rad].
        """
        R, r = self.R, self.r
        s2 = 4 * R * r * xp.sin(theta / 2) ** 2
        l_s = xp.sqrt((R - r) ** 2 + s2)  # eq. (ls), once: the stretch below reuses it
        stretch = s2 / (l_s + R - r)  # l_s - (R - r), as in stretch
        return self.torque_scale * (xp.cos(theta) * stretch / l_s + (R - r) * R * r * xp.sin(theta) ** 2 / l_s**3)

    def torque_maclaurin(self, theta, xp=np):
        """Approximate torque n k_s beta theta^3/(alpha + theta^2) [N m].

        Implements eq. (mac).

        Returns
        -------
        ndarray
            tau [N m] of eq. (mac).
        """
        return self.torque_scale * theta**3 / (self.alpha + theta**2)

    def stiffness_maclaurin(self, theta, xp=np):
        """Tangent stiffness of eq. (mac) [N m/rad], as used in eq. (nr).

        d/dtheta [theta^3/(alpha + theta^2)] = theta^2 (3 alpha + theta^2)
        / (alpha + theta^2)^2.

        Returns
        -------
        ndarray
            d tau / d theta [N m/rad] of eq. (mac).
        """
        a = self.alpha
        return self.torque_scale * theta**2 * (3 * a + theta**2) / (a + theta**2) ** 2

    @cached_property
    def peak_deflection(self):
        """Deflection [rad] at which the exact torque peaks (k_ns = 0).

        Beyond it the element softens and a static torque has no unique
        deflection; it bounds the physical range of every inversion.

        Returns
        -------
        float
            The first zero of k_ns in (0, pi].
        """
        theta = np.linspace(0, np.pi, _PEAK_SEARCH_POINTS + 1)[1:]
        k = self.stiffness(theta)
        j = int(np.argmax(k <= 0))  # k_ns(pi) < 0 always, so a sign change exists
        if j == 0:
            return float(theta[0])
        # bisection to the last bit (numpy only: no solver import in every stage)
        lo, hi = float(theta[j - 1]), float(theta[j])
        while True:
            mid = 0.5 * (lo + hi)
            if mid in (lo, hi):
                return mid
            if self.stiffness(mid) > 0:
                lo = mid
            else:
                hi = mid

    @cached_property
    def max_stiffness(self):
        """Largest tangent stiffness k_ns [N m/rad] on [0, peak_deflection].

        Sampled on _STIFFNESS_SAMPLES points: it sets the fastest natural
        frequency sqrt(k_max / J) that the integrators' step rule and the
        build budget use.
        """
        theta = np.linspace(0.0, self.peak_deflection, _STIFFNESS_SAMPLES)
        return float(np.max(self.stiffness(theta)))

    @property
    def max_static_torque(self):
        """Largest static torque [N m] the element can hold (at the peak)."""
        return float(self.torque(self.peak_deflection))

    def law(self, name):
        """The torque law ``"exact"`` (eq. tns) or ``"maclaurin"`` (eq. mac).

        Both share the exact law's physical range [0, peak_deflection]:
        the Maclaurin law only approximates the exact one, and deflections
        past the exact torque peak are not reachable statically.

        Parameters
        ----------
        name : {"exact", "maclaurin"}

        Returns
        -------
        TorqueLaw
            Its torque and stiffness, named, on [0, peak_deflection].
        """
        laws = {
            "exact": (self.torque, self.stiffness),
            "maclaurin": (self.torque_maclaurin, self.stiffness_maclaurin),
        }
        if name not in laws:
            raise ValueError(f"unknown torque law {name!r}; expected one of {sorted(laws)}")
        torque, stiffness = laws[name]
        return TorqueLaw(name, torque, stiffness, self.peak_deflection)


def law_constants(nsee):
    """The NSEE's constants as the compiled laws take them.

    Parameters
    ----------
    nsee : pipeline.model.elastic_element.NSEE

    Returns
    -------
    ndarray, shape (6,)
        (4 n k_s (R r)^2, (R - r)^2, 4 R r, R - r, n k_s R r, (R - r) R r),
        SI, each formed as pipeline.model.elastic_element forms it.
    """
    R, r = nsee.R, nsee.r
    return np.array(
        [
            4 * nsee.n_springs * nsee.k_s * (R * r) ** 2,
            (R - r) ** 2,
            4 * R * r,
            R - r,
            nsee.torque_scale,
            (R - r) * R * r,
        ]
    )


@njit(cache=True, inline="always")
def compiled_torque(theta, law):
    """Eq. (tns) compiled: NSEE.torque at one deflection, operation for operation.

    Parameters
    ----------
    theta : float
        Deflection [rad].
    law : ndarray, shape (6,)
        ``law_constants`` of the NSEE.

    Returns
    -------
    float
        The torque [N m].
    """
    s = math.sin(theta / 2)
    s2 = s * s
    l_s = math.sqrt(law[1] + law[2] * s2)
    return law[0] * s2 * math.sin(theta) / (l_s * (l_s + law[3]))


@njit(cache=True, inline="always")
def compiled_stiffness(theta, law):
    """Eq. (kns) compiled: NSEE.stiffness at one deflection, operation for operation.

    Parameters
    ----------
    theta : float
        Deflection [rad].
    law : ndarray, shape (6,)
        ``law_constants`` of the NSEE.

    Returns
    -------
    float
        The stiffness [N m/rad].
    """
    s = math.sin(theta / 2)
    s2 = law[2] * (s * s)
    l_s = math.sqrt(law[1] + s2)
    stretch = s2 / (l_s + law[3])
    sn = math.sin(theta)
    return law[4] * (math.cos(theta) * stretch / l_s + law[5] * (sn * sn) / math.pow(l_s, 3.0))


def compiled_law(nsee):
    """pipeline.model.elastic_element.law_constants of an NSEE, the loops' law; None for any other law (numpy's path).

    Parameters
    ----------
    nsee : pipeline.model.elastic_element.NSEE, or any object with the NSEE's laws

    Returns
    -------
    ndarray, shape (6,), or None
    """
    return _law_constants(nsee) if isinstance(nsee, NSEE) else None


@lru_cache(maxsize=64)
def _law_constants(nsee):
    return law_constants(nsee)
