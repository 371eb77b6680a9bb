"""Output for people, above the core: iso-surfaces for drawing (marching cubes on the grid samples of
warp_sph.post.sampling), the USD stage writer (a sink the CLI attaches to a run), images, slices and charts, and the
``warp-sph post`` / ``render`` drivers.  The core never imports this package (tests/unit/test_architecture.py).

    from warp_sph.render import iso, usd, post
"""
