"""The model layer: blocks with their own state layouts, composed into the loop.

* :mod:`.friction`: the Stribeck curve (2.2) and the friction laws (smooth
  (3.1), non-smooth (4.1), switch (4.50)) and compensation rules (4.2), (4.52);
* :mod:`.plant`: the link with friction under a held torque, ``[x1, x2]``;
* :mod:`.controller`: PD on ``y`` and ``xh`` plus compensation scaled by ``r``;
* :mod:`.observer`: the reduced-order velocity observer, ``[xh]``;
* :mod:`.loop`: the closed loop composed from them, ``[x1, x2, xh]`` or the
  error coordinates ``[x1, x2, e]`` / ``[x1, x2, log|e|]``;
* :mod:`.kernels`: the contract the integrators call,
  ``rhs(t, y, p, model, u, out)``, over every model above (and
  :mod:`.testset`, models from outside the thesis).
"""
