"""The expert system: each rule fires where it should and not elsewhere; rule files are
data that engineers add, disable and break; explanations name rules and facts."""

import textwrap

import pytest

from archimedes.expert import Evaluator, load_params
from archimedes.expert.docs import rules_page
from archimedes.expert.engine import bundled_rules_dir
from archimedes.expert.sequences import invert, item_order, move_earliest, move_latest
from archimedes.model import load_assembly
from archimedes.modeler import ManifoldModeler
from archimedes.relations import analyze

PINS = ["pin_1", "pin_2", "pin_3", "pin_4"]
COGS = ["cog_1", "cog_2", "cog_3", "cog_4"]
GOOD = ["base_disk", "top_disk", *PINS, "arbor", "weld:disk_weld", *COGS, "wheel", "washer"]
WELD_LAST = ["base_disk", "top_disk", *PINS, "arbor", *COGS, "wheel", "washer", "weld:disk_weld"]
NO_TABLE = ["support_surface_below_base"]   # as if a nest fixture took the table's place


@pytest.fixture(scope="module")
def wheel():
    asm = load_assembly("pattern_wheel")
    m = ManifoldModeler(asm)
    return asm, analyze(asm, m), m


def evaluator(ctx, **kw):
    asm, rel, m = ctx
    return Evaluator(asm, rel, m, **kw)


def kinds(evaluation):
    return [i["kind"] for s in evaluation.steps for i in s.infeasible]


def fired(evaluation, rule):
    return any(f.rule == rule and f.effects for s in evaluation.steps for f in s.firings)


# --- the pattern wheel's four infeasibilities, each on a naive order -------------------

def test_support_surface_on_the_naive_upright_order(wheel):
    ev = evaluator(wheel).evaluate(GOOD)
    assert not ev.feasible and ev.failure.item == "pin_1"
    assert kinds(ev) == ["support_surface"]
    assert ev.failure.reorders == [{"step": 2, "kind": "invert", "target": "", "cause": "pin_1 through the table", "up": ()}]


def test_toppling_when_a_pin_stands_alone(wheel):
    ev = evaluator(wheel).evaluate(["pin_1", "base_disk"])
    assert kinds(ev) == ["toppling"] and ev.failure.step == 0
    assert "height/diameter 2.93" in ev.failure.infeasible[0]["reason"] or \
        "height/diameter 2.94" in ev.failure.infeasible[0]["reason"]
    # later (another part may hold it), or the sequence inverted
    assert {(r["kind"], r["target"]) for r in ev.failure.reorders} == {("latest", "pin_1"), ("invert", "")}


def test_weld_alignment_shift_and_weld_before_pins(wheel):
    ev = evaluator(wheel).evaluate(["base_disk", "top_disk", "cog_1"])
    assert kinds(ev) == ["shift"]
    assert {r["target"] for r in ev.failure.reorders} == {*PINS, "arbor"}
    ev = evaluator(wheel).evaluate(["base_disk", "top_disk", "weld:disk_weld"])
    assert kinds(ev) == ["weld_before_pins"]


def test_weld_access_when_the_wheel_covers_the_spots(wheel):
    ev = evaluator(wheel, disabled=NO_TABLE).evaluate(WELD_LAST)
    assert kinds(ev) == ["weld_access"] and ev.failure.item == "weld:disk_weld"
    assert "wheel" in ev.failure.infeasible[0]["reason"]
    assert ev.failure.reorders[0]["kind"] == "earliest"


def test_the_good_order_gives_the_papers_operators(wheel):
    ev = evaluator(wheel, disabled=NO_TABLE).evaluate(GOOD)
    assert ev.feasible
    ops = [(o["kind"], o["parts"]) for o in ev.operators]
    assert ops == [("place", ("base_disk",)), ("place", ("top_disk",)),
                   ("multi-insert", tuple(PINS)), ("insert", ("arbor",)),
                   ("weld", ("base_disk", "top_disk")), ("multi-onsert", tuple(COGS)),
                   ("onsert", ("wheel",)), ("onsert", ("washer",))]
    assert ev.operators[2]["base"] == ("base_disk", "top_disk")
    assert ev.operators[2]["direction"] == (0.0, 0.0, -1.0)     # approach along -z, design frame
    assert ev.operators[4]["surfaces"][0] == (7.7782, 7.7782, 1.2)


# --- each rule fires, and does not fire ------------------------------------------------

def test_toppling_ratio_fires_and_not(wheel):
    assert fired(evaluator(wheel).evaluate(["pin_1"]), "toppling_ratio")
    assert not fired(evaluator(wheel).evaluate(["base_disk"]), "toppling_ratio")


def test_toppling_by_centre_of_mass_is_selectable(wheel):
    strict = load_params({"toppling": {"method": "com", "min_tip_angle_deg": 25.0}})
    lenient = load_params({"toppling": {"method": "com", "min_tip_angle_deg": 10.0}})
    ev = evaluator(wheel, params=strict).evaluate(["pin_1"])       # tips at 18.8 degrees
    assert fired(ev, "toppling_center_of_mass") and not fired(ev, "toppling_ratio")
    assert not fired(evaluator(wheel, params=lenient).evaluate(["pin_1"]), "toppling_center_of_mass")
    assert not fired(evaluator(wheel, params=strict).evaluate(["base_disk"]), "toppling_center_of_mass")


def test_a_tall_free_column_topples_but_a_guided_one_stands():
    asm = load_assembly("tall_stack")
    m = ManifoldModeler(asm)
    ev = Evaluator(asm, analyze(asm, m), m)
    free = ev.evaluate(["base", "spacer_1", "spacer_2", "spacer_3"])
    assert kinds(free) == ["toppling"] and free.failure.item == "spacer_2"
    guided = ev.evaluate(["base", "rod", "spacer_1", "spacer_2", "spacer_3", "spacer_4",
                          "spacer_5", "spacer_6", "cap"])
    assert guided.feasible


def test_unsupported_fires_and_not(wheel):
    ev = evaluator(wheel, disabled=["toppling_ratio"]).evaluate(["pin_1", "base_disk"])
    assert kinds(ev) == ["unsupported"] and ev.failure.item == "base_disk"
    assert not fired(evaluator(wheel).evaluate(["base_disk", "top_disk"]), "toppling_unsupported")


def test_weld_rules_do_not_fire_on_the_right_order(wheel):
    ev = evaluator(wheel, disabled=NO_TABLE).evaluate(GOOD)
    for rule in ("weld_alignment_shift", "weld_alignment_pins_before_weld", "weld_access_blocked"):
        assert not fired(ev, rule)


def test_weld_access_depends_on_orientation(wheel):
    # upside down, the welder (held from above) cannot reach a weld that faces +z
    ev = evaluator(wheel, disabled=NO_TABLE + ["weld_alignment_pins_before_weld"]).evaluate(
        ["top_disk", "base_disk", "weld:disk_weld"], orientation="-z")
    assert kinds(ev) == ["weld_access"]


def test_support_surface_fires_and_not(wheel):
    ev = evaluator(wheel).evaluate(["base_disk", "top_disk"])
    assert ev.feasible and not fired(ev, "support_surface_below_base")


def test_no_entry_fires_and_not():
    asm = load_assembly("gearbox")
    m = ManifoldModeler(asm)
    ev = Evaluator(asm, analyze(asm, m), m)
    bad = ev.evaluate(["housing", "input_shaft"])             # it goes in sideways, from the back
    assert kinds(bad) == ["no_entry"]
    assert bad.failure.reorders[0]["kind"] == "invert"
    assert not fired(ev.evaluate(["housing"]), "operators_no_entry")


def test_evaluation_is_deterministic(wheel):
    a = evaluator(wheel, disabled=NO_TABLE).evaluate(GOOD).explain()
    b = evaluator(wheel, disabled=NO_TABLE).evaluate(GOOD).explain()
    assert a == b


def test_an_engine_used_again_judges_as_a_new_one(wheel):
    """The evaluator resets and reuses its engines (issue 21): a second evaluation, on
    the engine the first left, and step checks after it say exactly what fresh ones say."""
    ev = evaluator(wheel, disabled=NO_TABLE)
    first = ev.evaluate(WELD_LAST)
    assert len(ev._spare) == 1
    again = ev.evaluate(WELD_LAST)
    fresh = evaluator(wheel, disabled=NO_TABLE).evaluate(WELD_LAST)
    assert first.explain(facts=True) == again.explain(facts=True) == fresh.explain(facts=True)
    assert first.facts_declared == again.facts_declared
    checked = ev.check_step(GOOD[:6], GOOD[6])          # a prefix engine taken from the spares
    assert not ev._spare
    assert checked == evaluator(wheel, disabled=NO_TABLE).check_step(GOOD[:6], GOOD[6])
    ev.retire()
    assert len(ev._spare) == 1 and not ev._engines


@pytest.mark.parametrize("order", [GOOD, GOOD[:7] + COGS + ["weld:disk_weld", "wheel", "washer"]])
def test_the_search_judgement_of_a_sequence_is_its_evaluation(wheel, order):
    """A step engine's layers hold what judging each step concluded, as the evaluation
    leaves them (issue 21): the steps judged one after another, each on the layers of
    those before, say what evaluating the whole sequence says, fact for fact, with the
    pins and the cogs grouped into multi-operators; so the search's judgement of its
    best plan is that plan's evaluation."""
    ev = evaluator(wheel, disabled=NO_TABLE)
    steps = []
    for k, item in enumerate(order):
        ev.check_step(order[:k], "washer", "+z", [s.concluded for s in steps])   # a sibling judged between
        steps.append(ev.check_step(order[:k], item, "+z", [s.concluded for s in steps]))
    judged = ev.conclude(order, "+z", steps)
    evaluated = evaluator(wheel, disabled=NO_TABLE).evaluate(order)
    assert judged.feasible and evaluated.feasible
    assert judged.explain(facts=True) == evaluated.explain(facts=True)
    assert judged.operators == evaluated.operators
    assert [s.operator for s in judged.steps] == [s.operator for s in evaluated.steps]
    assert {"multi-insert", "multi-onsert"} <= {o["kind"] for o in judged.operators}


@pytest.mark.parametrize("back_to", [3, 4, 7])
def test_backing_up_past_a_grouped_step_gives_back_what_it_took(wheel, back_to):
    """The operators' grouping modifies the Operator of the pin placed before when the
    next identical pin's layer goes in. A step engine that backs up past that layer
    gives the earlier layer its Operator back (issue 21: without it, the search's
    judgement of the wheel's plan had three of its pins in no step): after judging the
    whole sequence, a step judged at a shorter prefix and the sequence judged again, the
    engine says what evaluating the sequence says, fact for fact."""
    ev = evaluator(wheel, disabled=NO_TABLE)
    steps = []
    for k, item in enumerate(GOOD):
        steps.append(ev.check_step(GOOD[:k], item, "+z", [s.concluded for s in steps]))
    ev.check_step(GOOD[:back_to], "wheel", "+z", [s.concluded for s in steps[:back_to]])
    judged = ev.conclude(GOOD, "+z", steps)
    evaluated = evaluator(wheel, disabled=NO_TABLE).evaluate(GOOD)
    assert judged.explain(facts=True) == evaluated.explain(facts=True)
    assert judged.operators == evaluated.operators
    assert [o["parts"] for o in judged.operators if o["kind"] == "multi-insert"] == [tuple(PINS)]


def facts(engine):
    """The facts an engine holds, each by its fields, in order: not by the ids."""
    return sorted(repr(sorted((k, v) for k, v in f.as_dict().items() if k != "__factid__"))
                  for f in engine.facts.values())


@pytest.mark.parametrize("back_to", [3, 4, 5])
def test_backing_up_inside_a_group_declares_no_earlier_layer_again(wheel, back_to):
    """Backing up one pin inside the multi-insert of the wheel's pins (issue 21: a
    search that backtracked inside a group of 50 side pins declared all 50 layers
    again): the engine holds the facts a fresh engine given the shorter prefix holds,
    without running the rules on any layer of it again, and judges the next step as
    that engine does."""
    ev = evaluator(wheel, disabled=NO_TABLE)
    steps = []
    for k, item in enumerate(GOOD[:back_to + 2]):
        steps.append(ev.check_step(GOOD[:k], item, "+z", [s.concluded for s in steps]))
    prefixed = ev._prefix_engine("+z")
    before = list(prefixed.lost)          # what each layer's run took from the layers before
    # the last layer declared (a pin) took the Operator of the pin before it
    assert [owner for owner, _, _ in before[back_to]] == [back_to - 1]
    layers = [s.concluded for s in steps[:back_to]]
    runs = []
    run = prefixed._watched_run
    prefixed._watched_run = lambda: runs.append(1) or run()
    prefixed.engine.reset = lambda: runs.append("reset")
    engine = prefixed.set_prefix(GOOD[:back_to], layers)
    del prefixed._watched_run, prefixed.engine.reset
    assert runs == [] and prefixed.lost == before[:back_to]     # no layer kept was run again
    fresh = evaluator(wheel, disabled=NO_TABLE)
    fresh_engine = fresh._prefix_engine("+z").set_prefix(GOOD[:back_to], layers)
    assert facts(engine) == facts(fresh_engine)
    judged = ev.check_step(GOOD[:back_to], GOOD[back_to], "+z", layers)
    assert judged == fresh.check_step(GOOD[:back_to], GOOD[back_to], "+z", layers)


def in_order(engine):
    """The facts an engine holds, each by its fields, in the order of their ids."""
    return [repr(sorted((k, v) for k, v in f.as_dict().items() if k != "__factid__"))
            for _, f in sorted(engine.facts.items())]


def test_going_on_down_the_path_keeps_what_the_step_concluded(wheel):
    """A search that takes the step it has just judged (issue 21) keeps the facts that
    step concluded where they are, and declares only its Placed fact after them: the
    engine then holds what a fresh engine given the longer prefix holds, fact for fact
    and in the same order, and judges the next step as that engine does."""
    ev = evaluator(wheel, disabled=NO_TABLE)
    prefixed = ev._prefix_engine("+z")
    taken = []
    take = prefixed._take_judged
    prefixed._take_judged = lambda: taken.append(1) or take()
    steps = []
    for k, item in enumerate(GOOD):
        judged = ev.check_step(GOOD[:k], item, "+z", [s.concluded for s in steps])
        layers = [s.concluded for s in steps]
        fresh = evaluator(wheel, disabled=NO_TABLE)
        assert judged == fresh.check_step(GOOD[:k], item, "+z", layers), item
        assert in_order(prefixed.engine) == in_order(fresh._prefix_engine("+z").engine), item
        steps.append(judged)
    assert len(taken) == len(GOOD) - 1
    assert ev.conclude(GOOD, "+z", steps).operators == evaluator(wheel, disabled=NO_TABLE).evaluate(GOOD).operators


FORGETFUL = """
from archimedes.expert import RuleSet
from archimedes.experta_compat import AS, MATCH, TEST, Rule
from archimedes.knowledge_base.facts import Chosen, State


class Forgetful(RuleSet):
    @Rule(State(step=MATCH.s), AS.c << Chosen(step=MATCH.t), TEST(lambda s, t: t == s - 1))
    def forgetful_step_before(self, c):
        \"\"\"A step forgets that the step before it chose an operator.\"\"\"
        self.retract(c)
"""


def test_a_step_whose_rules_retract_an_earlier_steps_fact_leaves_that_step_to_be_declared_again(
        wheel, tmp_path):
    """A rule judging a step may retract a fact of an earlier step's layer: the step
    says so (the search then evaluates its plan afresh), and the next step judged after
    that prefix finds the layer as a fresh engine would."""
    (tmp_path / "forgetful.py").write_text(FORGETFUL)
    ev = evaluator(wheel, disabled=NO_TABLE, rule_dirs=[tmp_path])
    first = ev.check_step([], GOOD[0])
    second = ev.check_step(GOOD[:1], GOOD[1], "+z", [first.concluded])
    assert second.disturbs and not first.disturbs
    assert any(f.rule == "forgetful_step_before" for f in second.firings)
    again = ev.check_step(GOOD[:1], GOOD[1], "+z", [first.concluded])
    fresh = evaluator(wheel, disabled=NO_TABLE, rule_dirs=[tmp_path]).check_step(GOOD[:1], GOOD[1], "+z",
                                                                                 [first.concluded])
    assert again == fresh == second


FORGETS_FURTHER = FORGETFUL.replace("t == s - 1", "t == s - 2").replace(
    "forgetful_step_before", "forgetful_two_steps_before").replace("the step before it", "the step two before it")


@pytest.mark.parametrize("rules", [FORGETFUL, FORGETS_FURTHER])
def test_backing_up_past_steps_that_took_earlier_facts_judges_as_a_fresh_engine(wheel, tmp_path, rules):
    """Each step's rules retract a fact of the layer before it, or of the one before
    that: an engine backing up over those steps (it gives the last layer kept its fact
    back, or declares the layers after the one it came from again) judges every later
    step as a fresh engine does."""
    (tmp_path / "forgets.py").write_text(rules)
    ev = evaluator(wheel, disabled=NO_TABLE, rule_dirs=[tmp_path])
    steps = []
    for k, item in enumerate(GOOD[:7]):
        steps.append(ev.check_step(GOOD[:k], item, "+z", [s.concluded for s in steps]))
    for back_to in (6, 5, 4, 2):                # one step back at a time, then two
        layers = [s.concluded for s in steps[:back_to]]
        judged = ev.check_step(GOOD[:back_to], GOOD[back_to], "+z", layers)
        fresh = evaluator(wheel, disabled=NO_TABLE, rule_dirs=[tmp_path])
        assert judged == fresh.check_step(GOOD[:back_to], GOOD[back_to], "+z", layers), back_to
        assert facts(ev._prefix_engine("+z").engine) == facts(fresh._prefix_engine("+z").engine), back_to
        assert judged.disturbs


def test_retractions_matched_together_judge_as_one_at_a_time(wheel, monkeypatch):
    """A prefix engine backs up by retracting the facts past the common prefix and
    leaves their matching to the next declaration (issue 21): every step judged while
    backtracking over the wheel's orders says what it says with each retraction matched
    as it is made."""
    from archimedes.expert.engine import BaseEngine

    orders = [WELD_LAST, GOOD, ["base_disk", "top_disk", "pin_1", "arbor", "pin_2"], GOOD[:3] + COGS, GOOD]

    def judge():
        ev = evaluator(wheel, disabled=NO_TABLE)
        return [(ev.check_step(order[:k], order[k]), ev.check_step(order[:k], "washer"))
                for order in orders for k in range(1, len(order))]

    together = judge()
    monkeypatch.setattr(BaseEngine, "retract_all", lambda self, ids: [self.retract(fid) for fid in ids])
    assert judge() == together
    assert any(not step.feasible for pair in together for step in pair)


def test_explanations_name_the_rule_and_its_facts(wheel):
    text = "\n".join(evaluator(wheel).evaluate(GOOD).explain())
    assert "support_surface_below_base: A part cannot be placed through the support surface" in text
    assert "because pin_1 would reach 0.8 mm below the support surface" in text
    facts = "\n".join(evaluator(wheel).evaluate(GOOD).explain(facts=True))
    assert "because BelowSupport(step=2, part='pin_1', depth=0.8)" in facts


def test_facts_grow_with_relations_not_pairs(wheel):
    asm, rel, m = wheel
    ev = evaluator(wheel, disabled=NO_TABLE).evaluate(GOOD)
    n = len(asm.parts)
    assert ev.facts_declared < 12 * (len(GOOD) + rel.contacts.number_of_edges()) < n * n * len(GOOD)


# --- reordering ------------------------------------------------------------------------

def test_reorderings_respect_the_precedence(wheel):
    asm, rel, _ = wheel
    order = item_order(asm, rel)
    seq = ["base_disk", "top_disk", "cog_1", *PINS]
    moved = move_earliest(seq, "pin_1", order)
    assert moved.index("pin_1") == 0                 # nothing is required before a pin
    late = move_latest(GOOD, "pin_1", order)
    assert late.index("pin_1") < late.index("wheel") and late.index("pin_1") > late.index("cog_4")
    inv = invert(GOOD, order)
    assert inv[0] == "washer" and inv.index("weld:disk_weld") > inv.index("base_disk")


# --- rules are files -------------------------------------------------------------------

LOOSE_PIN_RULE = '''
from archimedes.expert import RuleSet
from archimedes.experta_compat import MATCH, TEST, Rule
from archimedes.knowledge_base.facts import Infeasible, Part, State


class LoosePins(RuleSet):
    @Rule(State(step=MATCH.s, kind="part", new=MATCH.p, loose=MATCH.loose),
          Part(name=MATCH.p, category="pin"),
          TEST(lambda loose: len(loose) >= 2), salience=20)
    def loose_pins_limit(self, s, p, loose):
        """No more than two loose pins may stand in unwelded disks."""
        self.record(Infeasible(step=s, kind="loose_pins", part=p,
                               reason=f"{len(loose)} pins are already loose"))
'''


def test_a_rule_added_and_one_disabled_through_files_alone(tmp_path, run_cli):
    rules = tmp_path / "my_rules"
    rules.mkdir()
    (rules / "loose_pins.py").write_text(LOOSE_PIN_RULE)
    config = tmp_path / "config.yaml"
    config.write_text("disabled_rules: [support_surface_below_base]\n")
    order = ",".join(GOOD)
    code, out, _ = run_cli("evaluate", "pattern_wheel", "--order", order)
    assert code == 1 and "support_surface" in out                    # as shipped
    code, out, _ = run_cli("evaluate", "pattern_wheel", "--order", order, "--config", config)
    assert code == 0 and "feasible" in out and "multi-insert pin_1" in out
    code, out, _ = run_cli("evaluate", "pattern_wheel", "--order", order, "--config", config,
                           "--rules", rules)
    assert code == 1 and "INFEASIBLE (loose_pins): 2 pins are already loose" in out
    assert "infeasible at step 4 (pin_3)" in out
    code, out, _ = run_cli("rules", "--rules", rules, "--config", config)
    assert "loose_pins_limit" in out and "support_surface_below_base" in out and "disabled" in out


def test_a_rule_file_is_imported_once_until_it_is_edited(wheel, tmp_path):
    """A rule file is imported once a process while it holds the same bytes (issue 21:
    each plan imported every rule file again), and again as soon as it is edited: a
    notebook that changes a rule's limit (to a number of the same length, written at
    once) re-plans with the new rule."""
    from archimedes.expert.engine import load_rule_sets

    (tmp_path / "loose_pins.py").write_text(LOOSE_PIN_RULE)
    first, again = load_rule_sets([tmp_path]), load_rule_sets([tmp_path])
    assert [c for c in first] == [c for c in again]
    order = GOOD[:6]
    limited = evaluator(wheel, disabled=NO_TABLE, rule_dirs=[tmp_path]).evaluate(order)
    assert [i["kind"] for s in limited.steps for i in s.infeasible] == ["loose_pins"]
    (tmp_path / "loose_pins.py").write_text(LOOSE_PIN_RULE.replace("len(loose) >= 2", "len(loose) >= 9"))
    edited = load_rule_sets([tmp_path])
    assert edited[-1] is not first[-1]
    assert evaluator(wheel, disabled=NO_TABLE, rule_dirs=[tmp_path]).evaluate(order).feasible


def test_a_broken_rule_file_names_the_file_and_line(tmp_path, run_cli):
    bad = tmp_path / "bad"
    bad.mkdir()
    (bad / "oops.py").write_text("from archimedes.expert import RuleSet\n\nclass X(RuleSet)\n    pass\n")
    code, _, err = run_cli("rules", "--rules", bad)
    assert code == 2 and "oops.py:3" in err and "syntax error" in err and "Traceback" not in err
    (bad / "oops.py").write_text("import math\nx = math.nope\n")
    code, _, err = run_cli("rules", "--rules", bad)
    assert code == 2 and "oops.py:2" in err and "AttributeError" in err


def test_a_rule_name_used_twice_is_refused(tmp_path, run_cli):
    d = tmp_path / "dup"
    d.mkdir()
    (d / "again.py").write_text(textwrap.dedent('''
        from archimedes.expert import RuleSet
        from archimedes.experta_compat import Rule
        from archimedes.knowledge_base.facts import State

        class Again(RuleSet):
            @Rule(State())
            def toppling_ratio(self):
                """Would hide the bundled rule."""
    '''))
    code, _, err = run_cli("rules", "--rules", d)
    assert code == 2 and "rule 'toppling_ratio' is defined twice" in err


def test_disabling_an_unknown_rule_suggests_the_name(tmp_path, run_cli):
    config = tmp_path / "c.yaml"
    config.write_text("disabled_rules: [toppling_ration]\n")
    code, _, err = run_cli("rules", "--config", config)
    assert code == 2 and "did you mean 'toppling_ratio'" in err


def test_every_rule_has_a_docstring_and_a_module_prefix():
    from archimedes.expert.engine import all_rules

    for module, name, rule in all_rules():
        assert rule._wrapped.__doc__ and rule._wrapped.__doc__.strip(), name
        prefix = module[:-3].split("_")[0]
        assert name.startswith(prefix), (module, name)


def test_the_rules_page_is_current():
    page = (bundled_rules_dir() / "RULES.md").read_text()
    assert page == rules_page(), "regenerate with: archimedes rules --doc rules/RULES.md"


def test_reorder_rules_stay_silent_on_a_feasible_order(wheel):
    ev = evaluator(wheel, disabled=NO_TABLE).evaluate(GOOD)
    assert ev.feasible and not any(s.reorders for s in ev.steps)
    assert not any(f.rule.startswith("reorder") for s in ev.steps for f in s.firings)


def test_a_long_list_of_names_is_written_as_its_first_ones_and_a_count():
    """The parts placed by a late step of a large model are named by the first 19 and a
    count, in the sentence and in the fact as declared (a plan would otherwise grow with
    the square of its parts); a list of 20 is written whole."""
    from archimedes.expert.engine import describe
    from archimedes.knowledge_base.facts import State

    def state(n):
        return State(step=n, placed=tuple(f"disk_{i}" for i in range(n)), new="pin", kind="part",
                     orientation="upright")

    long, short = state(30), state(20)
    assert long.sentence().endswith("onto " + ", ".join(f"disk_{i}" for i in range(19)) + " and 11 others")
    assert "placed=(" + ", ".join(f"'disk_{i}'" for i in range(19)) + ", ... 11 more)" in describe(long)
    assert short.sentence().endswith("disk_18 and disk_19") and "'disk_19')" in describe(short)
