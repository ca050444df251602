"""The core of squeal: the parametric second-order system, the Eq. 24 coupling and the eigen solve.

* :mod:`.system`: the second-order system M x'' + C x' + K x = 0 and its first-order forms;
* :mod:`.parametric`: M, C, K as affine operators (:mod:`squeal.affine`) in mu, Omega and named parameters;
* :mod:`.coupling`: the moving-load assembly of Eq. 24 from disc modes and a stationary model;
* :mod:`.eigen`: the complex eigen solve and the spectrum; :mod:`.subspace`: projection onto real modes;
* :mod:`.region`: all eigenvalues of a large sparse model in a frequency band times a growth-rate
  window (shift-invert Arnoldi with certified coverage); :mod:`.eigencount`: the independent
  argument-principle count of eigenvalues in a rectangle that checks it;
* :mod:`.participation`: energy shares of the components; :mod:`.ranking`: the FMU's ranked outputs
  computed by the library; :mod:`.friction_law`: the linearised velocity-dependent friction term;
* :mod:`.minimal`: the 2-DOF model of the verification ladder.

The core imports the disc and stationary layers and the base utilities, nothing above.
"""
