import dataclasses

import pytest

from flexarm import config as cfg
from flexarm.arm import Limits, Link, ModelOptions, Payload, Task
from flexarm.errors import ConfigError


def test_presets_load_and_round_trip(tmp_path):
    for name in cfg.PRESETS:
        sc = cfg.load_preset(name)
        path = tmp_path / f"{name}.toml"
        path.write_text(cfg.dump_toml(sc))
        assert cfg.load_config(path) == sc


def test_table3_values(table3):
    arm = table3.arm
    assert [lk.length for lk in arm.links] == [0.4, 1.6]
    assert arm.masses.tolist() == pytest.approx([3.0, 12.0])
    assert arm.limits.torque == (230.0, 230.0)
    assert table3.task.elbow == 1 and table3.task.duration == 2.0


def test_table2_mass_matches_paper(table2):
    assert table2.arm.masses.tolist() == pytest.approx([3.0, 3.0], rel=1e-12)
    assert table2.arm.gravity == 0.0


def test_overrides_all_links_and_one_link():
    sc = cfg.load_preset("paper-table3", [("links.shear_modulus", 1.6e10),
                                          ("links.2.elements", 8), ("task.elbow", -1)])
    assert [lk.shear_modulus for lk in sc.arm.links] == [1.6e10, 1.6e10]
    assert [lk.elements for lk in sc.arm.links] == [4, 8]
    assert sc.task.elbow == -1


def test_parse_override_types():
    assert cfg.parse_override("task.elbow=-1") == ("task.elbow", -1)
    assert cfg.parse_override("task.start=[1.0, 0.5]") == ("task.start", [1.0, 0.5])
    assert cfg.parse_override("model.kind=large") == ("model.kind", "large")
    assert cfg.parse_override("model.rotary_inertia=true") == ("model.rotary_inertia", True)
    with pytest.raises(ConfigError):
        cfg.parse_override("novalue")


@pytest.mark.parametrize("key,value,match", [
    ("links.length", -1.0, r"links\.1\.length"),
    ("links.density", 0.0, r"links\.1\.density"),
    ("links.youngs_modulus", "a", r"links\.1\.youngs_modulus"),
    ("links.elements", 0, r"links\.1\.elements"),
    ("links.foo", 1, "unknown key"),
    ("payload.mass", -2.0, "payload.mass"),
    ("limits.torque", [230.0], "limits.torque"),
    ("limits.velocity", [1.0, 2.0, 3.0], "limits.velocity"),
    ("task.goal", [3.0, 3.0], "out of reach"),
    ("task.elbow", 0, "task.elbow"),
    ("task.duration", 0, "task.duration"),
    ("model.kind", "elastic", "model.kind"),
    ("model.time_step", 1.0, "model.time_step"),
    ("gravity", -9.81, "gravity"),
    ("nonsense", 1, "top-level"),
    ("task.start", 1.0, "task.start"),
])
def test_bad_values_name_the_key(key, value, match):
    with pytest.raises(ConfigError, match=match) as info:
        cfg.load_preset("paper-table3", [(key, value)])
    assert key.split(".")[-1] in str(info.value) or match in str(info.value)


def test_missing_required_and_bad_toml(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text("name = 'x'\n[[links]]\nlength = 1.0\n")
    with pytest.raises(ConfigError, match="is required"):
        cfg.load_config(bad)
    bad.write_text("this is = not [toml")
    with pytest.raises(ConfigError, match="not valid TOML"):
        cfg.load_config(bad)
    with pytest.raises(ConfigError, match="cannot be read"):
        cfg.load_config(tmp_path / "missing.toml")


def test_scalar_limits_broadcast(tmp_path):
    sc = cfg.load_preset("paper-table3", [("limits.torque", 200.0)])
    assert sc.arm.limits.torque == (200.0, 200.0)


def test_dataclasses_are_frozen():
    link = Link(1.0, 1e-3, 1000.0, 1e-8, 1e10, 1e9)
    with pytest.raises(dataclasses.FrozenInstanceError):
        link.length = 2.0  # type: ignore[misc]
    for obj in (Payload(), ModelOptions(), Task((1, 0), (0, 1)),
                Limits((1,), (1,), (1,))):
        assert dataclasses.is_dataclass(obj)


def test_position_limits_validated():
    with pytest.raises(ConfigError, match="lo < hi"):
        Limits((1, 1), (1, 1), (1, 1), position=((0, 1), (2, 1)))
    lim = Limits((1, 1), (1, 1), (1, 1), position=((-3, 3), (-2, 2)))
    assert lim.position == ((-3.0, 3.0), (-2.0, 2.0))


def test_dump_toml_round_trips_random_values(rng, tmp_path):
    """Random link properties over many decades and random printable/control names
    survive dump_toml -> load_config exactly (compared with tomllib independently)."""
    import dataclasses
    import tomllib

    base = cfg.load_preset("paper-table3")
    alphabet = [chr(c) for c in range(0, 0x80)] + list("ζτ✓€\u2028\ufeff")
    for _ in range(25):
        name = "".join(rng.choice(alphabet, size=int(rng.integers(0, 12))))
        links = tuple(dataclasses.replace(
            lk, density=float(10 ** rng.uniform(-3, 6)),
            youngs_modulus=float(10 ** rng.uniform(6, 14)),
            second_moment=float(10 ** rng.uniform(-14, -2)),
            elements=int(rng.integers(1, 9))) for lk in base.arm.links)
        sc = dataclasses.replace(base, arm=dataclasses.replace(base.arm, links=links, name=name,
                                                               gravity=float(rng.uniform(0, 20))))
        text = cfg.dump_toml(sc)
        assert tomllib.loads(text) == cfg.scenario_to_dict(sc)
        path = tmp_path / "c.toml"
        path.write_text(text, encoding="utf-8")
        assert cfg.load_config(path) == sc


def test_module_docstring_lists_every_config_key():
    """config.py's file layout names every field of every table (issue 22 part 7)."""
    import dataclasses
    import re

    from flexarm import config
    from flexarm.arm import Joints, Limits, Link, ModelOptions, Payload, Task

    doc = config.__doc__
    for table, cls in (("links", Link), ("payload", Payload), ("limits", Limits),
                       ("task", Task), ("model", ModelOptions), ("joints", Joints)):
        start = doc.index(f"[{table}]") if table != "links" else doc.index("[[links]]")
        block = re.split(r"\n    \[", doc[start + 2:], maxsplit=1)[0]
        listed = set(re.findall(r"[a-z_]+", block.split("(")[0] if table == "limits"
                                else block))
        missing = {f.name for f in dataclasses.fields(cls)} - listed
        assert not missing, (table, missing)
