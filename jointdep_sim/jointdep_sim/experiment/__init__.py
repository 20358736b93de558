"""The paper's simulation experiment (Sec. IV-B/C, Fig. 5) as a resumable, parallel batch run."""

from jointdep_sim.experiment.configuration import STRATEGIES, Configuration, parse_configurations
from jointdep_sim.experiment.errors import ExperimentError
from jointdep_sim.experiment.runner import RunResult, run_experiment

__all__ = ['STRATEGIES', 'Configuration', 'ExperimentError', 'RunResult', 'parse_configurations', 'run_experiment']
