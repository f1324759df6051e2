"""The README's promises: exactly two setup commands, the second is what CI runs, and
the main job's flexarm command line is valid and runs (at a reduced budget)."""

import re
import shlex
from pathlib import Path

from flexarm.cli import main

ROOT = Path(__file__).parent.parent


def _commands():
    text = (ROOT / "README.md").read_text()
    section = text.split("## The two commands", 1)[1].split("\n## ", 1)[0]
    blocks = re.findall(r"```bash\n(.*?)```", section, flags=re.S)
    cmds = []
    for block in blocks:
        cmds += [ln for ln in block.splitlines() if ln.strip() and not ln.startswith("#")]
    return cmds


def test_exactly_two_commands_and_ci_runs_the_second():
    cmds = _commands()
    assert len(cmds) == 2
    ci = (ROOT / ".ci" / "run").read_text()
    assert cmds[1] in ci
    for cmd in cmds:
        assert cmd.startswith("python3.11 -m venv .venv && .venv/bin/pip install -e ")


def test_main_job_command_runs(tmp_path):
    main_job = _commands()[0].split("&&")[-1].strip()
    argv = shlex.split(main_job)
    assert argv[0] == ".venv/bin/flexarm"
    argv = argv[1:]
    out = argv.index("--out")
    argv[out + 1] = str(tmp_path / "main-job")
    if argv[0] == "reproduce":
        # exactly what tests/test_reproduce.py runs end to end (no need to run it twice;
        # with -m slow at this budget, by default at its reduced budgets)
        from test_reproduce import quick_args

        assert argv + ["--quiet"] == quick_args(argv[out + 1])
        return
    if argv[0] == "plan":
        argv += ["--budget", "40"]
    assert main(argv + ["--quiet"]) == 0
    assert (tmp_path / "main-job").is_dir()


def test_python_snippets_run():
    """Every ```python block of the README runs as written."""
    text = (ROOT / "README.md").read_text()
    blocks = re.findall(r"```python\n(.*?)```", text, flags=re.S)
    assert len(blocks) >= 3
    for block in blocks:
        exec(compile(block, "README.md", "exec"), {})
