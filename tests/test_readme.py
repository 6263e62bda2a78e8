"""What a reader copies from the README works.

* Every ``python`` block runs as printed, as a script of its own in an empty folder (so no
  block leans on another's names), followed by the claims its ``<!-- check: ... -->``
  comments make (hidden in the rendered page, asserted here).
* The ``toml`` prior spec is read by symid's own reader.
* Every ``symid ...`` line of the ``bash`` blocks names a command that exists with options it
  has (the commands themselves need data files and minutes; the quick start runs in CI).
"""

from __future__ import annotations

import os
import re
import shlex
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

import click
import pytest
import typer

README = Path(__file__).resolve().parents[1] / "README.md"
FENCE = re.compile(r"^```(\w+)\n(.*?)^```\n((?:<!-- (?:check|setup): .*? -->\n)*)",
                   re.S | re.M)
CHECK = re.compile(r"<!-- check: (.*?) -->")
SETUP = re.compile(r"<!-- setup: (.*?) -->")


@dataclass(frozen=True)
class Block:
    language: str
    line: int
    code: str
    checks: tuple[str, ...]
    setup: tuple[str, ...] = ()


def blocks(text: str, language: str) -> list[Block]:
    """The fenced blocks of one language, with their first line and hidden checks."""
    found = []
    for m in FENCE.finditer(text):
        if m.group(1) == language:
            line = text.count("\n", 0, m.start()) + 1
            found.append(Block(language, line, m.group(2), tuple(CHECK.findall(m.group(3))),
                               tuple(SETUP.findall(m.group(3)))))
    return found


def test_blocks_are_found():
    text = ("a\n```python\nx = 1\n```\n<!-- check: x == 1 -->\n<!-- setup: log -->\n\n"
            "```bash\nls\n```\n")
    (py,) = blocks(text, "python")
    assert (py.line, py.code, py.checks, py.setup) == (2, "x = 1\n", ("x == 1",), ("log",))
    assert blocks(text, "bash")[0].checks == ()


TEXT = README.read_text(encoding="utf-8")
PYTHON = blocks(TEXT, "python")


PENDULUM_MCAP = """
import numpy as np
from mcap_ros2.writer import Writer
from rosbags.typesys import Stores, get_typestore

from symid.systems import make

store = get_typestore(Stores.ROS2_HUMBLE)
pendulum = make("pendulum")                      # 5 s: joint states, commands
data = pendulum.collect("random-5s", seed=0)
X, U = (np.concatenate(a) for a in (data.arrays(["alpha", "omega"]), data.arrays(["u"])))
T0 = 1_700_000_000 * 10**9
with open("run.mcap", "wb") as f:
    w = Writer(f)
    joints = w.register_msgdef("sensor_msgs/msg/JointState", store.generate_msgdef(
        "sensor_msgs/msg/JointState", 2)[0])
    cmd = w.register_msgdef("std_msgs/msg/Float64", store.generate_msgdef(
        "std_msgs/msg/Float64", 2)[0])
    for k, (x, u) in enumerate(zip(X, U[:, 0], strict=True)):
        ns = T0 + k * 50_000_000                     # Ts = 0.05 s
        stamp = {"sec": ns // 10**9, "nanosec": ns % 10**9}
        w.write_message("/cmd", cmd, {"data": float(u)}, log_time=ns, publish_time=ns)
        w.write_message("/joint_states", joints, {
            "header": {"stamp": stamp, "frame_id": "base"}, "name": ["joint"],
            "position": [float(x[0])], "velocity": [float(x[1])], "effort": []},
            log_time=ns + 1000, publish_time=ns + 1000)
    w.finish()
"""

SETUPS = {"pendulum-mcap": PENDULUM_MCAP}
"""Hidden set-ups a block names (``<!-- setup: NAME -->``): files the block reads."""


def _script(block: Block) -> str:
    asserts = "".join(f"assert {c}, {('README check failed: ' + c)!r}\n" for c in block.checks)
    return "".join(SETUPS[name] for name in block.setup) + block.code + asserts


def run_block(block: Block, folder: Path, where: str) -> None:
    """Run a block (its set-ups, its code, its checks) as a script in ``folder``."""
    script = folder / "snippet.py"
    script.write_text(_script(block), encoding="utf-8")
    env = {**os.environ, "MPLBACKEND": "Agg"}
    done = subprocess.run([sys.executable, str(script)], cwd=folder, env=env,
                          capture_output=True, text=True, timeout=900)
    assert done.returncode == 0, f"{where} failed:\n{done.stderr[-3000:]}"


@pytest.mark.parametrize("block", PYTHON, ids=[f"line{b.line}" for b in PYTHON])
def test_python_block_runs(block, tmp_path):
    run_block(block, tmp_path, f"README block at line {block.line}")


def test_links_to_files_of_the_repository_resolve():
    root = README.parent
    targets = re.findall(r"\]\(((?!https?:)[^)#]+)\)", TEXT)
    assert len(targets) >= 10
    missing = [t for t in targets if not (root / t).exists()]
    assert not missing, f"README links to missing files: {missing}"


def test_every_claim_is_checked():
    # the blocks whose comments promise a result carry a check of it
    promised = [b.line for b in PYTHON if ("print(" in b.code and "True" in b.code)
                and not b.checks]
    assert not promised, f"README blocks at lines {promised} promise a result but check none"


def test_prior_spec_block_reads():
    from symid.prior import parse_target_priors

    (spec,) = blocks(TEXT, "toml")
    priors, _ = parse_target_priors(spec.code, "README.md", ["x", "y", "phi"],
                                    ["x", "y", "phi", "vf", "va"])
    bound = {target: len(pk.constraints) for target, pk in priors.items()}
    assert bound == {"x": 1, "y": 0, "phi": 0}


def _commands() -> click.Group:
    from symid.cli import app

    return typer.main.get_command(app)


def _symid_lines() -> list[tuple[int, list[str]]]:
    lines = []
    for block in blocks(TEXT, "bash"):
        for k, raw in enumerate(block.code.splitlines()):
            words = shlex.split(raw, comments=True)
            for part in " ".join(words).split(" && "):
                argv = part.split()
                if argv[:1] == ["symid"]:
                    lines.append((block.line + 1 + k, argv[1:]))
    return lines


SYMID_LINES = _symid_lines()


def test_bash_blocks_have_symid_lines():
    assert len(SYMID_LINES) >= 20


@pytest.mark.parametrize("line,argv", SYMID_LINES, ids=[f"line{n}" for n, _ in SYMID_LINES])
def test_symid_line_names_real_options(line, argv):
    group = _commands()
    options = {o for p in group.params for o in (*p.opts, *p.secondary_opts)}
    if argv and not argv[0].startswith("-"):
        command = group.commands.get(argv[0])
        assert command is not None, f"README line {line}: no command {argv[0]!r}"
        options |= {o for p in command.params for o in (*p.opts, *p.secondary_opts)}
        argv = argv[1:]
    unknown = [a.split("=")[0] for a in argv
               if a.startswith("--") and a.split("=")[0] not in options]
    assert not unknown, f"README line {line}: unknown option(s) {unknown}"
