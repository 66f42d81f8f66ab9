from .hdf5 import RunWriter, read_snapshot, read_totals, write_xdmf

__all__ = ["RunWriter", "read_snapshot", "read_totals", "write_xdmf"]
