"""The expert system: experta rules over relation facts (paper section IV).

Rule files live in ``rules/`` and in directories given with ``--rules``; the typed facts
in ``knowledge_base/facts.py``; the parameters in ``knowledge_base/*.yaml``.
"""

from .engine import BaseEngine, Firing, RuleSet, all_rules, build_engine, load_rule_sets
from .evaluate import Evaluation, Evaluator, StepResult, load_params

__all__ = ["BaseEngine", "Evaluation", "Evaluator", "Firing", "RuleSet", "StepResult",
           "all_rules", "build_engine", "load_params", "load_rule_sets"]
