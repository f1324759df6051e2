"""CLI choices come from the library's registries (issue 9, item 5)."""

import click
import numpy as np

from flexarm import cli as cli_mod
from flexarm.cli import main


def _choices(command: str, option: str) -> list[str]:
    cmd = cli_mod.cli.commands[command]
    (param,) = [p for p in cmd.params if option in p.opts]
    assert isinstance(param.type, click.Choice)
    return list(param.type.choices)


def test_choices_equal_the_registries():
    from flexarm.dynamics.protocol import MODELS
    from flexarm.optim import OPTIMIZERS
    from flexarm.planning.problems import OBJECTIVES
    from flexarm.profiles import PROFILES

    assert _choices("simulate", "--model") == sorted(MODELS) == ["large", "rigid", "small"]
    assert _choices("plan", "--model") == sorted(MODELS)
    assert _choices("simulate", "--profile") == list(PROFILES)
    assert _choices("plan", "--objective") == list(OBJECTIVES)
    assert _choices("compare", "--objective") == list(OBJECTIVES)
    assert _choices("plan", "--optimizer") == sorted(OPTIMIZERS)
    assert _choices("reproduce", "--optimizer") == sorted(OPTIMIZERS)
    # planning needs a design vector: the parameterless quintic is not offered to plan
    assert "quintic" in PROFILES and "quintic" not in _choices("plan", "--profile")


def test_a_registered_profile_is_offered_without_touching_the_cli(monkeypatch, tmp_path,
                                                                   capsys):
    from flexarm import profiles

    class Cosine(profiles.Quintic):
        """A rest-to-rest cubic q = q0 + d (3 z^2 - 2 z^3), given only by its pieces (the
        one method a family must provide besides its design vector): peak rate
        3 |d| / (2 T) at z = 1/2."""

        def pieces(self, X, q0, q1):
            B = self.validate(X).shape[0]
            q0 = np.asarray(q0, dtype=float)
            d = np.asarray(q1, dtype=float) - q0
            coef = np.zeros((B, q0.size, 1, 4))
            coef[..., 0, 0] = q0
            coef[..., 0, 2] = 3 * d
            coef[..., 0, 3] = -2 * d
            breaks = np.broadcast_to(np.array([0.0, 1.0]), (B, q0.size, 2)).copy()
            return profiles.PiecewisePoly(breaks, coef)

    monkeypatch.setitem(profiles.PROFILES, "cosine", Cosine)
    assert "cosine" in _choices("simulate", "--profile")
    out = tmp_path / "o"
    assert main(["simulate", "--preset", "paper-table3", "--profile", "cosine", "--samples",
                 "101", "--no-plots", "--quiet", "--out", str(out)]) == 0
    import json

    from flexarm.config import load_preset
    from flexarm.planning.problems import joint_endpoints

    sc = load_preset("paper-table3")
    q0, q1 = joint_endpoints(sc)
    res = json.loads((out / "result.json").read_text())
    np.testing.assert_allclose(res["peak_velocity"],
                               1.5 * np.abs(q1 - q0) / sc.task.duration, rtol=1e-12)
