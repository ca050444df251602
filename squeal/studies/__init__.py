"""Studies on a built model, one module or package each: :mod:`.analyze` (the paper comparison of
``squeal analyze``), :mod:`.sweep`, :mod:`.tuning` (disc fit to measured frequencies),
:mod:`.brake_tuning`, :mod:`.discs` (disc-model comparison), :mod:`.propensity` and :mod:`.gap`
(the sim-to-real gap diagnosis). Nothing here imports the bench, the CLI, ``fmu`` or ``transient``."""
