"""The model layer: the configuration (:mod:`.config`: schema, loading, checks) and the brake model built
from it (:mod:`.build`: stationary model, static contact, reduction, disc modes, Eq. 24, projection); an
imported complete finite-element brake (:mod:`.fe_brake`: the ``[fe_brake]`` TOML, its matrix files read by
:mod:`.fe_matrices`)."""
