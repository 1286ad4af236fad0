"""Hostile Python input: dicts that contain themselves or nest without end, None, wrong types
and mutated scenario dicts end in a Python exception that names the argument or the key, never
a crash, a generated TOML line or a silently dropped value. The fuzz runs 60 cases in the
suite; longer: PHROD_FUZZ_CASES=5000 .venv/bin/python -m pytest crates/phrod-py/tests/test_edges.py
"""

from __future__ import annotations

import copy
import math
import os
import random

import numpy as np
import pytest

import phrod

CASES = int(os.environ.get("PHROD_FUZZ_CASES", "60"))


def scanner() -> dict:
    return {
        "rod": {"preset": "paper_fiber", "damping": {"first_mode_damping_ratio": 0.005}},
        "discretization": {"cells": 6},
        "time": {"duration_s": 0.002, "dt_s": 1e-5},
        "piezo": {"preset": "paper"},
        "voltage": {"x": {"kind": "sine", "amplitude": 5.0, "frequency_hz": 50.0}},
    }


def test_a_dict_that_contains_itself_or_nests_without_end_is_refused():
    d = scanner()
    d["rod"]["loop"] = d
    with pytest.raises(phrod.PhrodError, match="nested more than"):
        phrod.run(d)
    deep: dict = {}
    at = deep
    for _ in range(100_000):
        at["x"] = {}
        at = at["x"]
    with pytest.raises(phrod.PhrodError, match="nested more than"):
        phrod.run({"rod": deep})
    lst: list = []
    lst.append(lst)
    with pytest.raises(phrod.PhrodError, match="nested more than"):
        phrod.run({"rod": {"preset": "paper_fiber", "rest_shear": lst}})


def test_none_is_refused_by_key_not_dropped():
    d = scanner()
    d["rod"]["damping"] = None
    with pytest.raises(TypeError, match="rod.damping"):
        phrod.run(d)
    with pytest.raises(TypeError, match="rod.damping"):
        phrod.run(scanner(), set={"rod.damping": None})


def test_dict_errors_name_the_key_never_a_generated_line():
    d = scanner()
    d["rod"]["lenght_m"] = 0.03
    with pytest.raises(phrod.PhrodError) as e:
        phrod.run(d)
    assert "lenght_m" in str(e.value) and "line" not in str(e.value)
    with pytest.raises(phrod.PhrodError) as e:
        phrod.run(scanner(), set={"rod.lenght_m": 0.03})
    assert "lenght_m" in str(e.value) and "line" not in str(e.value)


def test_wrong_argument_types_name_the_argument():
    sim = phrod.Simulation.from_dict(scanner())
    with pytest.raises(TypeError, match="voltage must be 2 numbers"):
        sim.step(voltage="ten")
    with pytest.raises(TypeError, match="voltage must be 2 numbers, got 1"):
        sim.step(voltage=(1.0,))
    with pytest.raises(TypeError, match=r"tip_force\[1\] must be a number"):
        sim.step(tip_force=(0.0, "x", 0.0))
    sim.step(voltage=np.array([1.0, 2.0]))
    assert sim.steps == 1
    with pytest.raises(phrod.PhrodError, match="count must be a whole number >= 0"):
        phrod.modes({"rod": {"preset": "paper_fiber"}}, count=-1)
    with pytest.raises(FileNotFoundError):
        phrod.run("no/such/scenario.toml")


VALUES = [0, -1, 1e-300, 1e300, -1e300, math.nan, math.inf, "", "x", True, [], [1.0],
          [0.0] * 7, {}, 2**63, -(2**63), 0.5, None, (1, 2), b"x", object()]


def mutated(rng: random.Random) -> dict:
    d = copy.deepcopy(scanner())
    tables = [d] + [v for v in d.values() if isinstance(v, dict)]
    for _ in range(rng.randint(1, 3)):
        t = rng.choice(tables)
        key = rng.choice(list(t.keys()) + ["extra", "cells", "length_m"])
        t[key] = rng.choice(VALUES)
    return d


def test_mutated_scenario_dicts_raise_python_errors_or_run():
    rng = random.Random(7)
    for _ in range(CASES):
        d = mutated(rng)
        try:
            result = phrod.run(d)
        except (phrod.PhrodError, TypeError, FileNotFoundError, OverflowError) as e:
            text = str(e)
            assert "\n" not in text and "line " not in text, text
            for word in ["struct ", "enum ", "f64", "panicked", "Raw"]:
                assert word not in text, text
        else:
            assert result.status in ("completed", "failed", "interrupted"), result.status
