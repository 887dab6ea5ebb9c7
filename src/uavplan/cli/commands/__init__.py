"""The ``uavplan`` commands, one module per family; :mod:`uavplan.cli.main` gathers them into
one group and turns errors into exit codes. Each command parses its options and calls the
library: what it computes, writes or prints lives in the library modules."""
