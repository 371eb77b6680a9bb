"""Warp kernels of warp-sph: the physics, one ``@wp.func`` per formula of docs/model.md.

Modules
-------
kernel_fn   Wendland C2 kernel value and gradient (docs/model.md#kernel)
eos         Tait equation of state and its inverse (docs/model.md#eos, seed eq. 1)
terms       one function per term of the continuity / momentum equations (docs/model.md#equations, seed eq. 2-6)
shifting    Sun 2019 particle shifting and Marrone free-surface detection (docs/model.md#shifting)
boundary    Adami 2012 dummy-wall extrapolation (docs/model.md#walls)
passes      fused neighbour-loop kernels, built per physics configuration with ``wp.static``
integrate   RK stage updates, device-side time step, blow-up checks (docs/model.md#time-integration)

Each module that defines kernels or functions sets its own Warp options (``wp.set_module_options``; the kernels
made by factories with ``module="unique"`` pass ``module_options``): forward only, no adjoints.  Importing the package
changes nothing in ``wp.config``.
"""
