"""Output writers and readers (HDF5 snapshots; USD later)."""
from .hdf5 import atomic_write_json, read_snapshot, write_snapshot  # noqa: F401
