"""Warp kernels of warp-sph: the physics, one ``@wp.func`` per formula of docs/model.md.

Modules
-------
Formulas (one ``@wp.func`` per term)
  kernel_fn     Wendland C2 kernel value and gradient (docs/model.md#kernel)
  eos           Tait equation of state and its inverse (docs/model.md#eos, eq. 1), and the eos pass
  terms         one function per term of the continuity / momentum equations (docs/model.md#equations, eq. 2-6)
  shifting      Sun 2019 particle shifting and Marrone free-surface detection (docs/model.md#shifting)

The passes of an RK stage (docs/model.md#stage): one module each, with its pair functions, its kernel factory over
the one neighbour loop and its launcher
  neighbours    the neighbour loop, written once (hash grid or Verlet list), and the Verlet-list upkeep
  pass_config   PassConfig: the compile-time switches the kernel factories specialise on (``wp.static``)
  fields        the typed structs the launchers take: Particles, Gradients
  walls         Adami 2012 dummy-wall extrapolation (docs/model.md#walls)
  gradients     M_i, L_i, lambda_i, normals, <grad rho>^L, ||D||, raw du*
  free_surface  Marrone 2010 detection
  vicinity      the shift pass: vicinity class and the treatment of du near surface, walls and interfaces
  rhs           d rho/dt and du/dt
  passes        the kernel set of one configuration (build_passes)
  diagnostics   G, vorticity, Q and ||D|| for the output

Beside them
  integrate     RK stage updates, device-side time step, blow-up checks (docs/model.md#time-integration)
  open_boundary inlet/outlet buffers (docs/open-boundaries.md)
  reorder       memory order by grid cell (docs/performance.md)
  post, ftle    sampling onto grids, finite-time Lyapunov exponents (output)

Each module that defines kernels or functions sets its own Warp options (``wp.set_module_options``; the kernels
made by factories with ``module="unique"`` pass ``module_options``): forward only, no adjoints.  Importing the package
changes nothing in ``wp.config``.
"""
