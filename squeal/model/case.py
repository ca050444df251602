"""The case: a configuration with its nominal operating points and bands, stated in one place.

A configuration names a grid of operating points (``[analysis] friction_coefficient`` x
``disc_speeds``) and a band (``[analysis] band_hz``). Several steps need *one* point of that grid
(where the static contact is solved, where the projection basis is enriched, the FMU's start
values, the default of a sweep or a propensity study, the point the stiffnesses are tuned at).
:class:`Case` makes each of these choices once, by name; every consumer reads it from here
instead of indexing the configuration itself.
"""

from __future__ import annotations

from dataclasses import dataclass, field

__all__ = ["Case", "OperatingPoint", "as_case", "TUNE_BAND_HZ"]

#: Band (Hz) in which ``squeal tune`` counts the unstable modes: the squeal range of the paper's
#: brake around the Table IV bands, independent of ``[analysis] band_hz``.
TUNE_BAND_HZ = (500, 8000)


@dataclass(frozen=True)
class OperatingPoint:
    """A friction coefficient and a disc speed.

    Attributes
    ----------
    mu : float
        Friction coefficient (-).
    omega : float
        Disc speed (rad/s); its sign is the sense of rotation.
    """

    mu: float
    omega: float


@dataclass(frozen=True)
class Case:
    """A validated configuration with its nominal operating points and bands.

    Built once from a configuration (:meth:`from_config`) and passed to the model build, the
    studies, the FMU export and the commands. With ``mu_0`` the first ``[analysis]
    friction_coefficient`` and ``speeds`` the ``[analysis] disc_speeds`` in their given order:

    ========================  ======================================  =====================================
    attribute                 point                                   used by
    ========================  ======================================  =====================================
    ``contact_point``         (mu_0, ``speeds[0]``)                   static contact (``model.build``)
    ``projection_point``      (mu_0, ``speeds[-1]``)                  enrichment of the projection basis
                                                                      (``model.build``)
    ``fmu_start``             (mu_0, ``speeds[0]``)                   start values of the FMU's mu and
                                                                      Omega (``fmu.export``)
    ``nominal``               (mu_0, ``speeds[-1]``)                  the fixed mu and Omega of a
                                                                      propensity study and of a sweep
                                                                      (``studies.propensity``,
                                                                      ``squeal sweep``)
    ``tune_point``            (mu_0, the speed of smallest abs)       ``squeal tune`` (first such speed
                                                                      on a tie)
    ``observation_point``     (mu_0, ``speeds[0]``)                   a measurement row's conditions when
                                                                      it names none (``studies.gap``)
    ========================  ======================================  =====================================

    ``band_hz`` is ``[analysis] band_hz`` (Hz), the band of the analysis, sweep, verification
    and FMU outputs; ``tune_band_hz`` is :data:`TUNE_BAND_HZ`, the band ``squeal tune`` scores
    in. The values are taken from the configuration as they are (no conversion), so that every
    consumer computes with the numbers it did before the Case existed.

    The configuration itself is kept (``config``), not copied: treat it as read-only once the
    Case is built.
    """

    config: dict = field(repr=False, compare=False)
    contact_point: OperatingPoint
    projection_point: OperatingPoint
    fmu_start: OperatingPoint
    nominal: OperatingPoint
    tune_point: OperatingPoint
    observation_point: OperatingPoint
    band_hz: tuple
    tune_band_hz: tuple = TUNE_BAND_HZ

    @classmethod
    def from_config(cls, cfg: dict) -> "Case":
        """The Case of a validated configuration (:func:`squeal.model.config.load_config`)."""
        a = cfg["analysis"]
        mu0, speeds = a["friction_coefficient"][0], a["disc_speeds"]
        first, last = OperatingPoint(mu0, speeds[0]), OperatingPoint(mu0, speeds[-1])
        return cls(config=cfg, contact_point=first, projection_point=last, fmu_start=first, nominal=last,
                   tune_point=OperatingPoint(mu0, min(speeds, key=abs)), observation_point=first,
                   band_hz=tuple(a["band_hz"]))

    @property
    def operating_points(self) -> tuple:
        """Every configured point, disc speed outer and friction coefficient inner (the order of ``squeal analyze``)."""
        a = self.config["analysis"]
        return tuple(OperatingPoint(mu, omega) for omega in a["disc_speeds"] for mu in a["friction_coefficient"])


def as_case(cfg_or_case) -> Case:
    """*cfg_or_case* if it is a :class:`Case`, else the Case of that configuration."""
    return cfg_or_case if isinstance(cfg_or_case, Case) else Case.from_config(cfg_or_case)
