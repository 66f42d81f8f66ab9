from .hdf5 import RunWriter, complete_snapshots, read_snapshot, read_totals, write_xdmf

__all__ = ["RunWriter", "complete_snapshots", "read_snapshot", "read_totals", "write_xdmf"]
