"""Map-likes below the edge, as scipy's ``workers`` takes them, and ``--workers`` /
``--scheduler`` declared and parsed once (issue 22 part 5)."""

import ast
import multiprocessing as mp
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner

from flexarm.cli import cli
from flexarm.errors import ConfigError
from flexarm.executors import MapExecutor, get_executor, workers_label
from flexarm.optim import get_optimizer, minimize
from flexarm.optim.testfunctions import G06

SRC = Path(__file__).resolve().parents[1] / "src" / "flexarm"


def _same(a, b):
    np.testing.assert_array_equal(a.x, b.x)
    assert a.fun == b.fun and a.nfev == b.nfev
    np.testing.assert_array_equal(a.history_best, b.history_best)


def test_minimize_takes_any_map_like_and_gives_the_serial_bits():
    ref = minimize(G06(), get_optimizer("de"), 300, seed=5, workers=1)
    _same(ref, minimize(G06(), get_optimizer("de"), 300, seed=5, workers=map))
    ctx = mp.get_context("spawn")
    with ctx.Pool(2) as pool:
        res = minimize(G06(), get_optimizer("de"), 300, seed=5, workers=pool.map)
        _same(ref, res)
        # a Pool (an object with a map method) is taken too, and left open for its owner
        _same(ref, minimize(G06(), get_optimizer("de"), 300, seed=5, workers=pool))
        assert pool.map(abs, [-1, -2]) == [1, 2]
    with ProcessPoolExecutor(2, mp_context=ctx) as pool:
        _same(ref, minimize(G06(), get_optimizer("de"), 300, seed=5, workers=pool))


def test_map_executor_sizes_and_errors():
    ctx = mp.get_context("spawn")
    with ProcessPoolExecutor(3, mp_context=ctx) as pool:
        ex = get_executor(pool)
        assert isinstance(ex, MapExecutor) and ex.workers == 3
        seen = []
        assert ex.map(abs, [-1, 2, -3], on_result=lambda i, v: seen.append((i, v))) == [1, 2, 3]
        assert seen == [(0, 1), (1, 2), (2, 3)]
        assert "3 at once" in str(workers_label(pool))
    assert get_executor(map).workers == 1
    with pytest.raises(ConfigError, match="positive integer"):
        MapExecutor(map, workers=0)
    with pytest.raises(ConfigError, match="map-like"):
        MapExecutor(42)  # type: ignore[arg-type]
    with pytest.raises(ConfigError, match="not together"):
        get_executor(map, scheduler="tcp://127.0.0.1:8786")
    with pytest.raises(ConfigError, match="workers"):  # neither an int nor a map-like
        minimize(G06(), get_optimizer("de"), 30, seed=5, workers=2.5)

    def short(fn, items):  # a broken map-like: fewer results than tasks
        return [fn(i) for i in list(items)[:-1]]

    from flexarm.errors import FlexarmError

    with pytest.raises(FlexarmError, match="2 results for 3 tasks"):
        get_executor(short).map(abs, [1, 2, 3])


COMMANDS = (["plan"], ["compare"], ["reproduce"], ["sweep"], ["pareto"])


def test_workers_and_scheduler_have_one_declaration():
    """Every command that runs batches shows the same two options, from one declaration,
    and the CLI parses the pair in one place only."""
    helps = []
    for cmd in COMMANDS:
        out = CliRunner().invoke(cli, cmd + ["--help"], terminal_width=200).output
        lines = [ln.strip() for ln in out.splitlines()
                 if ln.strip().startswith(("--workers", "--scheduler"))]
        assert len(lines) == 2, (cmd, out)
        helps.append(lines)
    assert all(h == helps[0] for h in helps)
    callers = []
    for path in SRC.glob("cli*.py"):
        tree = ast.parse(path.read_text())
        for node in ast.walk(tree):
            if isinstance(node, ast.Call):
                name = getattr(node.func, "id", getattr(node.func, "attr", ""))
                if name in ("parse_executor", "executor_spec", "parse_workers"):
                    callers.append(path.name)
                if isinstance(node, ast.Call) and name == "option" and node.args and \
                        getattr(node.args[0], "value", None) in ("--workers", "--scheduler"):
                    callers.append(f"{path.name}:declares {node.args[0].value}")
    assert sorted(callers) == ["cli_choices.py", "cli_choices.py:declares --scheduler",
                               "cli_choices.py:declares --workers"], callers
