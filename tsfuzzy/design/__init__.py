"""Design files and the pipeline they describe."""

from .pipeline import DesignResult, run_design, run_design_file
from .spec import DesignSpec, load_design

__all__ = ["DesignSpec", "load_design", "DesignResult", "run_design", "run_design_file"]
