"""The study's answer: feasible trials, their Pareto front (fidelity score against workspace used)
and the chosen trial (the feasible one with the best training score)."""
from __future__ import annotations

import math


def feasible(trial) -> bool:
    """A complete trial with every hard constraint met (constraints all <= 0)."""
    from optuna.trial import TrialState
    cons = trial.constraints
    return (trial.state == TrialState.COMPLETE and bool(cons) and all(c <= 0 for c in cons.values())
            and trial.values is not None and all(math.isfinite(v) for v in trial.values))


def feasible_trials(study) -> list:
    """The feasible trials, in trial order."""
    return [t for t in study.get_trials(deepcopy=False) if feasible(t)]


def pareto_front(study) -> list:
    """The feasible trials no other feasible trial beats on both objectives (Optuna's best_trials
    of a constrained study), by score."""
    if not feasible_trials(study):
        return []
    return sorted((t for t in study.best_trials if feasible(t)), key=lambda t: (t.values[0], t.values[1], t.number))


def chosen_trial(study):
    """The feasible trial with the lowest training score (then the least workspace); None if none."""
    trials = feasible_trials(study)
    return min(trials, key=lambda t: (t.values[0], t.values[1], t.number)) if trials else None
