"""fricobs: friction-compensated motion control experiments, reproducible from YAML."""

__version__ = "0.1.0"
